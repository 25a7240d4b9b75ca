"""End-to-end timings of the command line (issue 6, "Targets"): ``contactroll simulate`` of a
scenario (simulation, files, summary, report with every figure) and ``contactroll report`` of
the result, each in a fresh process as a user runs them.

The core's own wall time (``stats.wall_time_s`` in summary.json) is subtracted to give the
part outside the simulation. Wall and CPU time (user + sys of the child) are both printed: on a
machine shared with other work the CPU time is the steadier figure.

    .venv/bin/python benchmarks/end_to_end.py                       # both scenarios, 3 runs
    .venv/bin/python benchmarks/end_to_end.py paper-winder --runs 5
    .venv/bin/python benchmarks/end_to_end.py paper-winder-full --phases   # CPU per phase
    .venv/bin/python benchmarks/end_to_end.py --vs-baseline --runs 3       # issue 6's ratio

``--vs-baseline`` measures, side by side and alternated, ``contactroll.simulate`` of the default
scenario in process (run and summary, as ``benchmarks/run.py``'s "end to end") per physical
second against the ``solve_ivp`` baseline at equal accuracy (``run.py``'s window) per physical
second: the ratio of issue 6's target (≥ 1000×). The same figure ``make bench`` gives, without
its six minutes of other measurements.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "contactroll"]


def timed(args: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds (user + sys) of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def measure(scenario: str, runs: int) -> dict:
    """Best of ``runs`` for simulate (end to end, and outside the core) and report."""
    work = Path(tempfile.mkdtemp(prefix="contactroll-e2e-"))
    out = work / "run"
    rows = []
    try:
        for _ in range(runs):
            shutil.rmtree(out, ignore_errors=True)
            wall, cpu = timed([*CLI, "simulate", scenario, "--out", str(out), "-q"])
            core = json.loads((out / "summary.json").read_text())["stats"]["wall_time_s"]
            rwall, rcpu = timed([*CLI, "report", str(out)])
            rows.append((wall, cpu, core, rwall, rcpu))
        size = {p.name: p.stat().st_size for p in out.iterdir()}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    best = min(rows)
    return {
        "scenario": scenario,
        "runs": runs,
        "simulate_wall_s": best[0],
        "simulate_cpu_s": best[1],
        "core_wall_s": best[2],
        "outside_core_wall_s": best[0] - best[2],
        "outside_core_cpu_s": best[1] - best[2],
        "report_wall_s": min(r[3] for r in rows),
        "report_cpu_s": min(r[4] for r in rows),
        "files_bytes": size,
        "load_average": os.getloadavg(),
    }


def phases(scenario: str) -> dict[str, float]:
    """CPU seconds of each phase of ``simulate`` in this process (imports included where
    they happen), as the command runs them."""

    def cpu() -> float:
        u = resource.getrusage(resource.RUSAGE_SELF)
        return u.ru_utime + u.ru_stime

    out: dict[str, float] = {}
    c = cpu()

    def mark(name: str) -> None:
        nonlocal c
        now = cpu()
        out[name] = now - c
        c = now

    import contactroll.cli as cli

    mark("import contactroll")
    from contactroll.scenario import load_scenario
    from contactroll.simulate import simulate

    result = simulate(load_scenario(cli.resolve_scenario(scenario)))
    mark("simulate (core, summary, damping loop)")
    out["of which the core (wall)"] = result.stats["wall_time_s"]
    work = Path(tempfile.mkdtemp(prefix="contactroll-e2e-"))
    try:
        result.save(work / "run")
        mark("files (parquet, summary.json)")
        from contactroll.report import figures, state, winding, write_report  # noqa: F401

        mark("import the report (matplotlib)")
        write_report(result, work / "run")
        mark("report (every figure, in this process)")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


def vs_baseline(runs: int) -> dict:
    """In-process ``contactroll.simulate`` of ``paper-winder`` and the equal-accuracy
    ``solve_ivp`` baseline (benchmarks/run.py), alternated ``runs`` times; best of each, per
    physical second, with the CPU time (this process) of each best run."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from baseline_scipy import Baseline
    from run import BASELINES, SCENARIO, window_config

    import contactroll

    def clocks() -> tuple[float, float]:
        u = resource.getrusage(resource.RUSAGE_SELF)
        return time.perf_counter(), u.ru_utime + u.ru_stime

    scenario = contactroll.load_scenario(SCENARIO)
    cfg = scenario.to_core_config()["time"]
    span = cfg["end"] - cfg["start"]
    window = 2.0
    method, rtol, _ = BASELINES[0]
    contactroll.simulate(scenario)  # imports and first-call costs out of the timing
    sims, bases, cores = [], [], []
    for _ in range(runs):
        for _ in range(5):
            w0, c0 = clocks()
            result = contactroll.simulate(scenario)
            w1, c1 = clocks()
            sims.append((w1 - w0, c1 - c0))
            cores.append(result.stats["wall_time_s"])
        b = Baseline(window_config(window), method=method, rtol=rtol)
        w0, c0 = clocks()
        b.run()
        w1, c1 = clocks()
        bases.append((w1 - w0, c1 - c0))
    sim, base = min(sims), min(bases)
    return {
        "simulate_wall_s": sim[0],
        "simulate_cpu_s": sim[1],
        "simulate_span_s": span,
        "core_wall_s_best": min(cores),
        "baseline": f"solve_ivp {method} rtol {rtol:g}, restarted per sample",
        "baseline_wall_s": base[0],
        "baseline_cpu_s": base[1],
        "baseline_span_s": window,
        "ratio_wall": (base[0] / window) / (sim[0] / span),
        "ratio_cpu": (base[1] / window) / (sim[1] / span),
        "load_average": os.getloadavg(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["paper-winder", "paper-winder-full"])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--phases", action="store_true", help="CPU time per phase, in process")
    ap.add_argument(
        "--vs-baseline", action="store_true", help="in-process simulate vs the solve_ivp baseline"
    )
    args = ap.parse_args()
    if args.vs_baseline:
        m = vs_baseline(args.runs)
        print(
            f"simulate paper-winder {m['simulate_wall_s'] * 1e3:.1f} ms wall / "
            f"{m['simulate_cpu_s'] * 1e3:.1f} ms CPU for {m['simulate_span_s']:g} s (core "
            f"{m['core_wall_s_best'] * 1e3:.1f} ms); baseline {m['baseline_wall_s']:.2f} s wall / "
            f"{m['baseline_cpu_s']:.2f} s CPU for {m['baseline_span_s']:g} s; per physical "
            f"second {m['ratio_wall']:.0f}x (wall), {m['ratio_cpu']:.0f}x (CPU); "
            f"load {m['load_average'][0]:.1f}"
        )
        print(json.dumps(m))
        return
    if args.phases:
        for sc in args.scenarios:
            for name, sec in phases(sc).items():
                print(f"{sc}: {name:40s} {sec:6.2f} s")
        return
    for sc in args.scenarios:
        m = measure(sc, args.runs)
        print(
            f"{sc}: simulate {m['simulate_wall_s']:.2f} s wall / {m['simulate_cpu_s']:.2f} s CPU "
            f"(core {m['core_wall_s']:.2f} s, outside it {m['outside_core_wall_s']:.2f} s wall / "
            f"{m['outside_core_cpu_s']:.2f} s CPU); report {m['report_wall_s']:.2f} s wall / "
            f"{m['report_cpu_s']:.2f} s CPU; load {m['load_average'][0]:.1f}"
        )
        print(json.dumps(m))


if __name__ == "__main__":
    main()
