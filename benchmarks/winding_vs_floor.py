"""The two-hour winding of the paper winder (`stepper = "auto"`) and the hand-written C RK4
floor, in turn, so both see the same machine state (docs/benchmarks.md, issue 6).

    .venv/bin/python benchmarks/winding_vs_floor.py [--rounds 3] [--threads 2]

Prints each round's wall times and the best of each; the ratio is the floor's time over the
core's on one thread (above 1: the core is faster per sample). With ``--threads N`` (N > 1)
each round also runs the core split in time over N threads (``time.threads``, docs/design.md
"Split runs") and prints its time, its joins and the largest state difference at them.
"""

import argparse
import json
import os
import time

from run import build_floor, run_floor, winding_config

from contactroll import _core


def run_core(config: dict) -> tuple[float, dict]:
    """Wall time (s) of one core run and its stats."""
    started = time.perf_counter()
    out = _core.Simulator(json.dumps(config)).run()
    return time.perf_counter() - started, out["stats"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1, help="also run split over N threads")
    args = ap.parse_args()
    exe = build_floor()
    config = winding_config(7200.0, 800, stepper="auto")
    split_config = json.loads(json.dumps(config))
    split_config["time"]["threads"] = args.threads
    core, split, floor = [], [], []
    for r in range(args.rounds):
        core.append(run_core(config)[0])
        line = f"round {r + 1}: core {core[-1]:.2f} s"
        if args.threads > 1:
            wall, stats = run_core(split_config)
            split.append(wall)
            line += (
                f", {stats['threads']} threads {wall:.2f} s (joins {stats['joins']} s, "
                f"difference {stats['join_difference']:.1e}, refused {stats['joins_refused']})"
            )
        floor.append(run_floor(exe, config, f"round-{r}")["wall_s"])
        print(f"{line}, C floor {floor[-1]:.2f} s (load {os.getloadavg()[0]:.1f})", flush=True)
    samples = round(7200.0 * 8000)
    best = (
        f"best: core {min(core):.2f} s ({1e9 * min(core) / samples:.0f} ns/sample), "
        f"C floor {min(floor):.2f} s; floor/core {min(floor) / min(core):.2f}x"
    )
    if split:
        best += f"; {args.threads} threads {min(split):.2f} s ({min(core) / min(split):.2f}x)"
    print(best)


if __name__ == "__main__":
    main()
