"""End-to-end timings of the command line (issue 6, "Targets"): ``contactroll simulate`` of a
scenario (simulation, files, summary, report with every figure) and ``contactroll report`` of
the result, each in a fresh process as a user runs them.

The core's own wall time (``stats.wall_time_s`` in summary.json) is subtracted to give the
part outside the simulation. Wall and CPU time (user + sys of the child) are both printed: on a
machine shared with other work the CPU time is the steadier figure.

    .venv/bin/python benchmarks/end_to_end.py                       # both scenarios, 3 runs
    .venv/bin/python benchmarks/end_to_end.py paper-winder --runs 5
    .venv/bin/python benchmarks/end_to_end.py paper-winder-full --phases   # CPU per phase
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
        from contactroll.report import write_report

        mark("import the report (matplotlib)")
        write_report(result, work / "run")
        mark("report (every figure)")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["paper-winder", "paper-winder-full"])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--phases", action="store_true", help="CPU time per phase, in process")
    args = ap.parse_args()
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
