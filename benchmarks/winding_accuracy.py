"""The two-hour winding's error against a converged reference (RK4, 16 substeps by default).
The automatic stepper on one thread and split over two (`time.threads`), and RK4 with four
substeps, each over the whole run and over its bouncing and contact phases (docs/benchmarks.md).

    .venv/bin/python benchmarks/winding_accuracy.py          # about 2 minutes
    .venv/bin/python benchmarks/winding_accuracy.py --reference-substeps 64   # about 8 minutes

With a finer reference than the default 16 substeps, RK4 at 16 substeps is measured too: how
far the default reference itself is from the finer one.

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
    ap.add_argument(
        "--reference-substeps",
        type=int,
        default=R.WINDING_REFERENCE_SUBSTEPS,
        help="RK4 substeps per sample of the reference (default %(default)s)",
    )
    args = ap.parse_args()
    if args.reference_substeps < 1:
        ap.error(f"--reference-substeps: {args.reference_substeps} is not ≥ 1")
    every = 800
    fine = args.reference_substeps
    reference = R.run_child(R.winding_config(7200.0, every, fine), "accuracy_ref", True)
    print(f"reference: {reference['core_wall_s']:.1f} s, {reference['bounce_events']} bounces")
    out: dict = {"reference_substeps": fine, "record_every": every}
    runs = [("auto", 1, "auto", 4), ("auto_2_threads", 2, "auto", 4), ("rk4_4", 1, "rk4", 4)]
    if fine > R.WINDING_REFERENCE_SUBSTEPS:
        default = R.WINDING_REFERENCE_SUBSTEPS
        runs.append((f"rk4_{default}", 1, "rk4", default))
    for label, threads, stepper, substeps in runs:
        c = R.winding_config(7200.0, every, substeps, stepper=stepper)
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
