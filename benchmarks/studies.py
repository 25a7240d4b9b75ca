"""Benchmarks of the study runner (docs/benchmarks.md, "Studies").

    python benchmarks/studies.py [--cases 1000] [--overhead-cases 200] [--repeat 3] [--out FILE]

(a) cases per second for a lumped sweep of ``--cases`` cases (the paper winder's Table-1
set-up over a 4 s window, 3500–3504 s, 8 kHz controller: sine amplitude × frequency × B_L on
a grid; the metrics bouncing, bouncing_fraction, largest_gap, nip_force_variation,
amplitudes) on 2 local worker processes, through ``contactroll.study.run_study`` exactly as
``contactroll study`` runs it; (b) the runner's per-case overhead against calling the core
directly (the faster of ``_core.Simulator(json).run()`` in a plain loop and one
``_core.run_many`` over the same, pre-built configs) on one process, in CPU time (robust
against other work on the machine); (c) the scaling from 1 to 2 worker processes; (d) what
the two costly metrics
(dominant_frequencies: a spectrum; margins: the sampled damping loop) add per case.

Timings are wall-clock on this machine, shared with other work: nothing here is a pass/fail
test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

from contactroll import _core  # noqa: E402
from contactroll.study import load_study, run_study  # noqa: E402
from contactroll.study.cases import study_cases  # noqa: E402

CHEAP = ["bouncing", "bouncing_fraction", "largest_gap", "nip_force_variation", "amplitudes"]


def study_file(folder: Path, cases: int, metrics: list[str]) -> Path:
    """A grid of about ``cases`` cases over amplitude × frequency × B_L (a cube root each)."""
    n = max(2, round(cases ** (1 / 3)))
    scenario = folder / "winder-4s.toml"
    text = (ROOT / "scenarios" / "paper-winder.toml").read_text()
    scenario.write_text(text.replace("end = 3506.0", "end = 3504.0", 1))
    path = folder / f"sweep-{cases}.toml"
    path.write_text(
        f'scenario = "{scenario}"\nmetrics = {json.dumps(metrics)}\n'
        f'[[parameter]]\nname = "excitation[0].amplitude"\nfrom = "500 N"\nto = "8 kN"\n'
        f'steps = {n}\nspacing = "log"\n'
        f'[[parameter]]\nname = "excitation[0].frequency"\nfrom = "6 Hz"\nto = "16 Hz"\n'
        f"steps = {n}\n"
        f'[[parameter]]\nname = "drive.damping_constant"\nfrom = "2500 N*s/m"\n'
        f'to = "3e5 N*s/m"\nsteps = {max(2, cases // (n * n))}\nspacing = "log"\n'
    )
    return path


def timed_study(path: Path, workers: int, folder: Path, clock=time.perf_counter):
    """(time, cases) of a fresh run of the study; ``clock`` is wall time, or this process's
    CPU time (``time.process_time``) for one worker, which runs in this process."""
    import shutil

    shutil.rmtree(folder, ignore_errors=True)
    spec = load_study(path)
    started = clock()
    summary = run_study(spec, folder, workers=workers, progress=False)
    return clock() - started, summary["cases"]


def direct(path: Path, clock=time.perf_counter) -> tuple[float, int]:
    """The core alone on the same cases: configs built first, then Simulator(json).run()."""
    spec = load_study(path)
    configs = [
        json.dumps(spec.scenario.with_changes(c).to_core_config(), allow_nan=False)
        for c in study_cases(spec)
    ]
    _core.Simulator(configs[0]).run()  # warm up (first allocations)
    started = clock()
    for c in configs:
        _core.Simulator(c).run()
    one_by_one = clock() - started
    started = clock()
    _core.run_many([_core.Simulator(c) for c in configs])
    return min(one_by_one, clock() - started), len(configs)


def best(repeat: int, fun, *args, **kwargs):
    """The fastest of ``repeat`` runs (the others lost time to other work on the machine)."""
    return min((fun(*args, **kwargs) for _ in range(repeat)), key=lambda r: r[0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--overhead-cases", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the fastest counts")
    ap.add_argument("--out", type=Path, default=HERE / "studies.json")
    args = ap.parse_args()
    out: dict = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        out["load_average_before"] = os.getloadavg()
        sweep = study_file(tmp, args.cases, CHEAP)
        wall2, n = best(args.repeat, timed_study, sweep, 2, tmp / "sweep-2")
        out["sweep"] = {"cases": n, "workers": 2, "wall_s": wall2, "cases_per_s": n / wall2}
        print(f"(a) {n} cases on 2 workers: {wall2:.1f} s, {n / wall2:.1f} cases/s", flush=True)

        # Per case: the slope between a study of N/2 and one of N cases (the start-up of the
        # runner, pandas and the table cancel out), against the core's own slope.
        cpu = time.process_time
        half = study_file(tmp, args.overhead_cases // 2, CHEAP)
        half = half.rename(half.with_name("half.toml"))
        small = study_file(tmp, args.overhead_cases, CHEAP)
        core_half, m_half = best(args.repeat, direct, half, clock=cpu)
        core_s, m = best(args.repeat, direct, small, clock=cpu)
        run_half, _ = best(args.repeat, timed_study, half, 1, tmp / "o-half", clock=cpu)
        runner_s, _ = best(args.repeat, timed_study, small, 1, tmp / "o-full", clock=cpu)
        core_case = (core_s - core_half) / (m - m_half)
        runner_case = (runner_s - run_half) / (m - m_half)
        out["overhead"] = {
            "cases": [m_half, m],
            "clock": "CPU time of this process (one worker runs here)",
            "core_direct_s": [core_half, core_s],
            "runner_1_worker_s": [run_half, runner_s],
            "core_per_case_ms": 1e3 * core_case,
            "runner_per_case_ms": 1e3 * runner_case,
            "per_case_overhead": runner_case / core_case - 1.0,
            "runner_start_up_s": run_half - m_half * runner_case,
        }
        print(
            f"(b) CPU per case: core directly {1e3 * core_case:.2f} ms, runner on 1 worker "
            f"{1e3 * runner_case:.2f} ms: per-case overhead "
            f"{100 * (runner_case / core_case - 1):.1f} % (start-up "
            f"{run_half - m_half * runner_case:.2f} s once); {m_half} and {m} cases",
            flush=True,
        )
        wall1, n1 = best(args.repeat, timed_study, sweep, 1, tmp / "sweep-1")
        out["scaling"] = {
            "cases": n1,
            "wall_1_s": wall1,
            "wall_2_s": wall2,
            "speedup": wall1 / wall2,
        }
        print(f"(c) 1 → 2 workers: {wall1:.1f} s → {wall2:.1f} s, {wall1 / wall2:.2f}×", flush=True)
        costly = {}
        for metric in ("dominant_frequencies", "margins"):
            path = study_file(tmp, args.overhead_cases, CHEAP + [metric])
            path = path.rename(path.with_name(f"{metric}.toml"))
            cpu_s, _ = best(args.repeat, timed_study, path, 1, tmp / f"m-{metric}", clock=cpu)
            costly[metric] = (cpu_s - runner_s) / m
            print(f"(d) {metric}: +{1e3 * costly[metric]:.1f} ms CPU per case", flush=True)
        out["costly_metrics_cpu_s_per_case"] = costly
        out["load_average_after"] = os.getloadavg()
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    print(f"written: {args.out}")


if __name__ == "__main__":
    sys.exit(main())
