"""The two-hour winding's error against a converged reference (RK4, 16 substeps per sample):
the automatic stepper on one thread and split over two (`time.threads`), and RK4 with four
substeps, each over the whole run and over its bouncing and contact phases (docs/benchmarks.md).

    .venv/bin/python benchmarks/winding_accuracy.py          # about 2 minutes

Each run is its own process (`run.py`'s `run_child`); errors are max |x − x_ref| over the
peak-to-peak of x_ref within the phase, x = x_cw, delta, recorded every 800 samples.
"""

import argparse
import json
from pathlib import Path

import run as R


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("winding_accuracy.json"))
    args = ap.parse_args()
    every = 800
    reference = R.run_child(
        R.winding_config(7200.0, every, R.WINDING_REFERENCE_SUBSTEPS), "accuracy_ref", True
    )
    print(f"reference: {reference['core_wall_s']:.1f} s, {reference['bounce_events']} bounces")
    out: dict = {"reference_substeps": R.WINDING_REFERENCE_SUBSTEPS, "record_every": every}
    for label, threads, stepper in [
        ("auto", 1, "auto"),
        ("auto_2_threads", 2, "auto"),
        ("rk4_4", 1, "rk4"),
    ]:
        c = R.winding_config(7200.0, every, 4, stepper=stepper)
        c["time"]["threads"] = threads
        run = R.run_child(c, f"accuracy_{label}", True)
        out[label] = {
            "core_wall_s": run["core_wall_s"],
            "bounce_events": run["bounce_events"],
            "error": R.phase_errors(run, reference),
        }
        print(label, json.dumps(out[label]))
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
