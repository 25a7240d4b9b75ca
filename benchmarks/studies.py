"""Benchmarks of the study runner (docs/benchmarks.md, "Studies").

    python benchmarks/studies.py [--cases 1000] [--overhead-cases 1000] [--metric-cases 200]
                                 [--repeat 3] [--out FILE]

(a) cases per second for a lumped sweep of ``--cases`` cases (the paper winder's Table-1
set-up over a 4 s window, 3500–3504 s, 8 kHz controller: sine amplitude × frequency × B_L on
a grid; the metrics bouncing, bouncing_fraction, largest_gap, nip_force_variation,
amplitudes) on 2 local worker processes, through ``contactroll.study.run_study`` exactly as
``contactroll study`` runs it; (b) the runner's per-case overhead against calling the core
directly on the same cases with the same number of processes (``_core.run_measured`` asking
for nothing back over configs built beforehand; on 2 processes on each half), in CPU time
of this process and its workers (robust against other work on the machine), the runs
taking turns; also the runner with
every case compiled the full way (``patch=False``); (c) the scaling from 1 to 2 worker
processes, wall and CPU time; (d) what the two costly metrics (dominant_frequencies: a
spectrum; margins: the sampled damping loop) add per case.

Each figure is the fastest of ``--repeat`` runs. The machine is shared with other work:
nothing here is a pass/fail test.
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


def timed_study(
    path: Path, workers: int, folder: Path, clock=time.perf_counter, patch: bool = True
):
    """(time, cases) of a fresh run of the study; ``clock`` is wall time, or CPU time
    (:func:`cpu_with_workers`, or ``time.process_time`` for one worker, which runs in this
    process); ``patch=False`` builds every case the full way."""
    import shutil

    shutil.rmtree(folder, ignore_errors=True)
    spec = load_study(path)
    started = clock()
    summary = run_study(spec, folder, workers=workers, progress=False, patch=patch)
    return clock() - started, summary["cases"]


def cpu_with_workers() -> float:
    """CPU time of this process and of its finished child processes (a pool's workers count
    once the pool has shut down, as ``run_study``'s does), s."""
    import resource

    child = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + child.ru_utime + child.ru_stime


def _measured(configs: list[str]) -> None:
    _core.run_measured(configs, [], [])


def direct(path: Path, clock=time.perf_counter, processes: int = 1) -> tuple[float, int]:
    """The core alone on the same cases, configs built first: ``_core.run_measured`` asking
    for nothing back (the core's own work and the least handed to Python: faster than
    ``Simulator(json).run()``, which builds the plant twice and copies every column); with
    ``processes`` > 1 on that many processes, the cases split evenly."""
    from concurrent.futures import ProcessPoolExecutor

    spec = load_study(path)
    configs = [
        json.dumps(spec.scenario.with_changes(c).to_core_config(), allow_nan=False)
        for c in study_cases(spec)
    ]
    _measured(configs[:1])  # warm up (first allocations)
    started = clock()
    if processes > 1:
        with ProcessPoolExecutor(processes) as pool:
            list(pool.map(_measured, [configs[k::processes] for k in range(processes)]))
    else:
        _measured(configs)
    return clock() - started, len(configs)


def runner_split(path: Path, folder: Path) -> tuple[float, float, int]:
    """(CPU of the whole in-process run, CPU inside its calls into the core, cases): what
    the runner itself costs beside the core, from one run (robust against load, which
    inflates both alike)."""
    inside = 0.0
    real = _core.run_measured

    def timed(*args):
        nonlocal inside
        started = time.process_time()
        try:
            return real(*args)
        finally:
            inside += time.process_time() - started

    _core.run_measured = timed
    try:
        total, n = timed_study(path, 1, folder, clock=time.process_time)
    finally:
        _core.run_measured = real
    return total, inside, n


def best(repeat: int, fun, *args, **kwargs):
    """The fastest of ``repeat`` runs (the others lost time to other work on the machine)."""
    return min((fun(*args, **kwargs) for _ in range(repeat)), key=lambda r: r[0])


def interleaved(rounds: int, runs: dict) -> dict[str, float]:
    """The fastest of ``rounds`` of each run (name → function giving ``(time, cases)``), the
    runs taking turns within a round so that each sees the machine's load alike."""
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            times[name].append(run()[0])
    return {name: min(t) for name, t in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--overhead-cases", type=int, default=1000)
    ap.add_argument("--metric-cases", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the fastest counts")
    ap.add_argument("--out", type=Path, default=HERE / "studies.json")
    args = ap.parse_args()
    out: dict = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    cpu = time.process_time
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        out["load_average_before"] = os.getloadavg()
        sweep = study_file(tmp, args.cases, CHEAP)
        wall2, n = best(args.repeat, timed_study, sweep, 2, tmp / "sweep-2")
        out["sweep"] = {"cases": n, "workers": 2, "wall_s": wall2, "cases_per_s": n / wall2}
        print(f"(a) {n} cases on 2 workers: {wall2:.1f} s, {n / wall2:.1f} cases/s", flush=True)

        # Per case: the same cases through the runner and straight into the core, on 1 and
        # on 2 processes, in CPU time (this process and its finished workers): other work
        # on the machine does not inflate it as it does wall time. The runner's whole run
        # counts (its start-up, the plan, the table), so this is an upper bound.
        small = study_file(tmp, args.overhead_cases, CHEAP)
        m = len(study_cases(load_study(small)))
        both = cpu_with_workers
        t = interleaved(
            args.repeat,
            {
                "core_1_process": lambda: direct(small, clock=cpu),
                "runner_1_worker": lambda: timed_study(small, 1, tmp / "o1", clock=cpu),
                "runner_1_worker_full_path": lambda: timed_study(
                    small, 1, tmp / "f1", clock=cpu, patch=False
                ),
                "core_2_processes": lambda: direct(small, clock=both, processes=2),
                "runner_2_workers": lambda: timed_study(small, 2, tmp / "o2", clock=both),
            },
        )
        ms = {k: 1e3 * v / m for k, v in t.items()}
        out["overhead"] = {
            "cases": m,
            "clock": "CPU time of this process and its (finished) worker processes",
            "cpu_s": t,
            "cpu_per_case_ms": ms,
            "per_case_overhead_1_process": t["runner_1_worker"] / t["core_1_process"] - 1,
            "per_case_overhead_full_path": t["runner_1_worker_full_path"] / t["core_1_process"] - 1,
            "per_case_overhead_2_processes": t["runner_2_workers"] / t["core_2_processes"] - 1,
        }
        splits = [runner_split(small, tmp / "split") for _ in range(args.repeat)]
        own = min((total - inside) / inside for total, inside, _ in splits)
        out["overhead"]["runner_beside_the_core"] = {
            "runs": [
                {"cpu_s": total, "in_core_s": inside, "cases": n} for total, inside, n in splits
            ],
            "share": own,
            "per_case_ms": min(1e3 * (total - inside) / n for total, inside, n in splits),
        }
        print(
            f"(b) CPU per case, {m} cases: 1 process: core directly "
            f"{ms['core_1_process']:.2f} ms, runner {ms['runner_1_worker']:.2f} ms "
            f"({100 * out['overhead']['per_case_overhead_1_process']:+.1f} %; each case "
            f"compiled the full way {ms['runner_1_worker_full_path']:.2f} ms, "
            f"{100 * out['overhead']['per_case_overhead_full_path']:+.1f} %); 2 processes: "
            f"core {ms['core_2_processes']:.2f} ms, runner {ms['runner_2_workers']:.2f} ms "
            f"({100 * out['overhead']['per_case_overhead_2_processes']:+.1f} %); the runner "
            f"beside its calls into the core: "
            f"{out['overhead']['runner_beside_the_core']['per_case_ms']:.2f} ms a case, "
            f"{100 * own:.1f} % of them",
            flush=True,
        )
        load = os.getloadavg()
        wall1, n1 = best(args.repeat, timed_study, sweep, 1, tmp / "sweep-1")
        wall2b, _ = best(args.repeat, timed_study, sweep, 2, tmp / "sweep-2")
        cpu1, _ = best(1, timed_study, sweep, 1, tmp / "sweep-1", clock=cpu)
        cpu2, _ = best(1, timed_study, sweep, 2, tmp / "sweep-2", clock=cpu_with_workers)
        wall2 = min(wall2, wall2b)
        out["scaling"] = {
            "cases": n1,
            "load_average": load,
            "wall_1_s": wall1,
            "wall_2_s": wall2,
            "speedup": wall1 / wall2,
            "cpu_1_worker_s": cpu1,
            "cpu_2_workers_s": cpu2,
        }
        print(
            f"(c) 1 → 2 workers: {wall1:.1f} s → {wall2:.1f} s, {wall1 / wall2:.2f}× "
            f"(load {load[0]:.1f}); CPU {cpu1:.1f} s on 1, {cpu2:.1f} s on 2 workers",
            flush=True,
        )
        few = study_file(tmp, args.metric_cases, CHEAP)
        few = few.rename(few.with_name("few.toml"))
        k = len(study_cases(load_study(few)))
        runs = {"cheap": lambda: timed_study(few, 1, tmp / "m-cheap", clock=cpu)}
        for metric in ("dominant_frequencies", "margins"):
            path = study_file(tmp, args.metric_cases, CHEAP + [metric])
            path = path.rename(path.with_name(f"{metric}.toml"))
            runs[metric] = lambda p=path, mt=metric: timed_study(p, 1, tmp / f"m-{mt}", clock=cpu)
        t = interleaved(args.repeat, runs)
        costly = {metric: (t[metric] - t["cheap"]) / k for metric in runs if metric != "cheap"}
        for metric, extra in costly.items():
            print(f"(d) {metric}: +{1e3 * extra:.1f} ms CPU per case ({k} cases)", flush=True)
        out["costly_metrics_cpu_s_per_case"] = costly
        out["load_average_after"] = os.getloadavg()
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    print(f"written: {args.out}")


if __name__ == "__main__":
    sys.exit(main())
