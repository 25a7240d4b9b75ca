"""Cost per controller sample of the conventional drives against the linear drive
(issue 12 target: a conventional drive at most 2x the linear drive's time per sample).

    .venv/bin/python benchmarks/drives.py [--span 20] [--repeat 5] [--out benchmarks/drives.json]
    .venv/bin/python benchmarks/drives.py --span 1 --write-configs /tmp/drives   # core configs

The second form writes each case's core config (``<i>.json``) for a run outside Python, e.g.
instructions per sample, which a loaded machine does not change (docs/benchmarks.md):
``valgrind --tool=callgrind target/release/examples/run_config /tmp/drives/2.json``.

The cases are the shipped comparison's (scenarios/compare-drives, the paper winder with the
film stack and 1000 N at 10 Hz), run for ``--span`` seconds recording every 800th sample; each
is run ``--repeat`` times in this process and the fastest run counts (the machine is shared:
the minimum is the least disturbed). The linear drive is measured with its automatic stepper
(exact while in contact) and with RK4 at the same 4 substeps the conventional drives take.
Wall-clock of the core's run only (``Simulator.run``); nothing here is a pass/fail test.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
STUDY = ROOT / "scenarios" / "compare-drives"
CASES = [
    ("linear, auto", "a1k-linear-BL5000", {}),
    ("linear, RK4", "a1k-linear-BL5000", {"time.stepper": "rk4"}),
    ("pneumatic", "a1k-pneu-0.00mm", {}),
    ("pneumatic, 0.5 mm play in the roll bearing", "a1k-pneu-roll_bearing-0.50mm", {}),
    ("hydraulic", "a1k-hydr-0.00mm", {}),
    ("spindle + spring package", "a1k-spin-0.00mm", {}),
    ("spindle, 0.5 mm nut play", "a1k-spin-spindle_nut-0.50mm", {}),
]


def core_config(case: str, changes: dict, span: float) -> str:
    """The core config (JSON) of a case run for ``span`` seconds, recording every 800th."""
    from contactroll import load_scenario

    sc = load_scenario(STUDY / f"{case}.toml")
    end = sc.time.start + span
    sc = sc.with_changes(
        {
            **changes,
            "time.end": end,
            "time.analysis_window": [sc.time.start, end],
            "record.every": 800,
        }
    )
    return json.dumps(sc.to_core_config(), allow_nan=False)


def ns_per_sample(case: str, changes: dict, span: float, repeat: int) -> tuple[float, int]:
    """Fastest of ``repeat`` runs (ns per sample) and the samples stepped exactly."""
    from contactroll import _core

    config = core_config(case, changes, span)
    best, exact = float("inf"), 0
    for _ in range(repeat):
        sim = _core.Simulator(config)
        started = time.perf_counter()
        out = sim.run()
        wall = time.perf_counter() - started
        n = out["stats"]["n_samples"]
        best = min(best, wall / n * 1e9)
        exact = out["stats"]["exact_samples"]
    return best, exact


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--span", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", type=Path, default=HERE / "drives.json")
    ap.add_argument("--write-configs", type=Path, help="only write the cases' core configs")
    args = ap.parse_args()
    if args.write_configs:
        args.write_configs.mkdir(parents=True, exist_ok=True)
        for i, (label, case, changes) in enumerate(CASES):
            (args.write_configs / f"{i}.json").write_text(core_config(case, changes, args.span))
            print(f"{args.write_configs / f'{i}.json'}: {label}")
        return
    load0 = os.getloadavg()
    rows = []
    for label, case, changes in CASES:
        ns, exact = ns_per_sample(case, changes, args.span, args.repeat)
        rows.append(
            {
                "case": label,
                "scenario": case,
                **changes,
                "ns_per_sample": ns,
                "exact_samples": exact,
            }
        )
    auto = rows[0]["ns_per_sample"]
    rk4 = rows[1]["ns_per_sample"]
    for r in rows:
        r["vs_linear_auto"] = r["ns_per_sample"] / auto
        r["vs_linear_rk4"] = r["ns_per_sample"] / rk4
    res = {
        "span_s": args.span,
        "repeat": args.repeat,
        "loadavg_at_start": load0,
        "loadavg_at_end": os.getloadavg(),
        "cases": rows,
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    args.out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"{'case':45s} {'ns/sample':>10s} {'x linear auto':>14s} {'x linear RK4':>13s}")
    for r in rows:
        print(
            f"{r['case']:45s} {r['ns_per_sample']:10.0f} {r['vs_linear_auto']:14.2f} "
            f"{r['vs_linear_rk4']:13.2f}"
        )
    print(f"load average {load0[0]:.1f} at start, {res['loadavg_at_end'][0]:.1f} at end")


if __name__ == "__main__":
    main()
