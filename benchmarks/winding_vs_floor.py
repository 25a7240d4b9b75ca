"""The two-hour winding of the paper winder (`stepper = "auto"`) and the hand-written C RK4
floor, in turn, so both see the same machine state (docs/benchmarks.md, issue 6).

    .venv/bin/python benchmarks/winding_vs_floor.py [--rounds 3]

Prints each round's wall times and the best of each; the ratio is the floor's time over the
core's (above 1: the core is faster per sample).
"""

import argparse
import json
import os
import time

from run import build_floor, run_floor, winding_config

from contactroll import _core


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    exe = build_floor()
    config = winding_config(7200.0, 800, stepper="auto")
    core, floor = [], []
    for r in range(args.rounds):
        started = time.perf_counter()
        _core.Simulator(json.dumps(config)).run()
        core.append(time.perf_counter() - started)
        floor.append(run_floor(exe, config, f"round-{r}")["wall_s"])
        print(
            f"round {r + 1}: core {core[-1]:.2f} s, C floor {floor[-1]:.2f} s "
            f"(load {os.getloadavg()[0]:.1f})",
            flush=True,
        )
    samples = round(7200.0 * 8000)
    print(
        f"best: core {min(core):.2f} s ({1e9 * min(core) / samples:.0f} ns/sample), "
        f"C floor {min(floor):.2f} s; floor/core {min(floor) / min(core):.2f}x"
    )


if __name__ == "__main__":
    main()
