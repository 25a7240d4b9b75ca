"""Benchmarks of the native core, measured side by side in one run (docs/benchmarks.md).

    python benchmarks/run.py [--quick] [--out benchmarks/results.json]

(a) the scipy ``solve_ivp`` baseline (benchmarks/baseline_scipy.py) on a short window of the
paper winder, (b) the core on the same window (the automatic stepper and RK4 with the default
4 substeps), all checked against a reference run of the core with 256 RK4 substeps per sample
("equal accuracy"), (c) the core over a full two-hour winding (0 → 7200 s, 8 kHz controller,
1000 N 10 Hz sine on the contact roll throughout, recording every 800 samples) with the
automatic stepper, with RK4 at 4 substeps and at 1, each against a converged RK4 reference
(16 substeps) of the same winding, (d) ns per controller sample against a hand-written C RK4
floor (benchmarks/c_floor/floor.c, built here with gcc -O3), (e) peak memory (ru_maxrss) of
the two-hour run next to shorter runs recording as many or fewer rows, (f) the default
scenario end to end (``contactroll.simulate``: run and summary) per physical second against
the baseline. ``--quick`` shortens every span by 10× (a smoke run; its figures are not the
reported ones).

Timings are wall-clock on one core; nothing here is a pass/fail test.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import contactroll  # noqa: E402
from contactroll import _core  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper-winder.toml"
REFERENCE_SUBSTEPS = 256
#: RK4 substeps of the converged reference of the two-hour winding (checked against twice as
#: many on a tenth of it).
WINDING_REFERENCE_SUBSTEPS = 16
#: solve_ivp settings: the one at equal accuracy (error ≤ the core's, checked below) and the
#: cheapest one a user might pick (rtol 1e-6; the restart every 125 µs bounds the step anyway).
BASELINES = [("RK45", 1e-10, "equal accuracy"), ("RK45", 1e-6, "loose")]


def paper_config() -> dict:
    return contactroll.load_scenario(SCENARIO).to_core_config()


def window_config(span: float) -> dict:
    """The paper winder from 3500 s (force step 0 → 3 kN, 30 ms ramp), the 1000 N 10 Hz sine
    started at mid-window (3502 s in the scenario) so the window holds both; every sample
    recorded."""
    c = paper_config()
    t0 = c["time"]["start"]
    c["time"]["end"] = t0 + span
    c["time"]["analysis_window"] = [t0, t0 + span]
    c["excitation"][0]["start"] = t0 + span / 2
    c["record"] = {"every": 1, "windows": []}
    return c


def winding_config(
    end: float, every: int, substeps: int | None = None, stepper: str = "rk4"
) -> dict:
    """The whole winding from the empty core: 3 kN set at t = 0 (ramp from 0), the 1000 N
    10 Hz sine on the contact roll all the time, recording every ``every`` samples."""
    c = paper_config()
    c["time"].update(start=0.0, end=end, analysis_window=[0.0, end], stepper=stepper)
    if substeps is not None:
        c["time"]["substeps"] = substeps
    c["record"] = {"every": every, "windows": []}
    c["excitation"][0]["start"] = 0.0
    c["schedule"] = [{"time": 0.0, "force_set": 3000.0}]
    return c


def with_substeps(c: dict, n: int, stepper: str = "rk4") -> dict:
    c = json.loads(json.dumps(c))
    c["time"]["substeps"] = n
    c["time"]["stepper"] = stepper
    return c


def run_core(c: dict) -> tuple[dict, float]:
    sim = _core.Simulator(json.dumps(c, allow_nan=False))
    started = time.perf_counter()
    out = sim.run()
    return out, time.perf_counter() - started


def rel_error(columns: dict, ref: dict, rows: slice = slice(None)) -> dict:
    """max |x − x_ref| / peak-to-peak(x_ref) for x_cw and delta, over the rows given."""
    return {
        k: float(
            np.max(np.abs(np.asarray(columns[k])[rows] - np.asarray(ref[k])[rows]))
            / np.ptp(np.asarray(ref[k])[rows])
        )
        for k in ("x_cw", "delta")
    }


# --- C floor ----------------------------------------------------------------------------------
def build_floor() -> Path:
    exe = HERE / "c_floor" / "floor"
    src = HERE / "c_floor" / "floor.c"
    subprocess.run(["gcc", "-O3", "-o", str(exe), str(src), "-lm"], check=True)
    return exe


def floor_params(c: dict) -> str:
    """The config as the ``key value`` lines of floor.c (one schedule entry, one sine)."""
    tm, w, p, d = c["time"], c["winding"], c["plant"], c["drive"]
    (sched,) = c["schedule"]
    (sine,) = c["excitation"]
    assert sine["kind"] == "sine" and sine["target"] != "surface"
    values = {
        "t0": tm["start"],
        "t_end": tm["end"],
        "T": tm["sample_time"],
        "record_every": c["record"]["every"],
        "core_radius": w["core_radius"],
        "growth": w["film_thickness"] * w["speed"] / math.pi,
        "mass_per_r2": w["film_density"] * w["width"] * math.pi,
        "m_w0": p["mill_roll_mass"],
        "m_cw": p["contact_roll_mass"],
        "m_s": p["slider_mass"],
        "m_p": p["frame_mass"],
        "c_w": p["mill_roll_stiffness"],
        "b_w": p["mill_roll_damping"],
        "c_s": p["slider_stiffness"],
        "b_s": p["slider_damping"],
        "c_p": p["frame_stiffness"],
        "b_p": p["frame_damping"],
        "count": d["count"],
        "omega_cl": 2 * math.pi * d["current_loop_bandwidth"],
        "force_set0": d["force_set"],
        "force_set": sched["force_set"],
        "schedule_time": sched["time"],
        "force_ramp": d["force_ramp"],
        "damping_constant": d["damping_constant"],
        "encoder_resolution": d["encoder_resolution"],
        "speed_filter_tau": d["speed_filter_time_constant"],
        "suppression_tau": d["suppression_time_constant"],
        "peak_force": d["peak_force"],
        "continuous_force": d["continuous_force"],
        "thermal_tau": d["thermal_time_constant"],
        "standstill_derating": d["standstill_derating"],
        "standstill_speed": d["standstill_speed"],
        "computation_delay": float(d["computation_delay"]),
        "sine_amp": sine["amplitude"],
        "sine_omega": 2 * math.pi * sine["frequency"],
        "sine_start": sine["start"],
        "sine_target": ["mill_roll", "contact_roll", "slider", "frame"].index(sine["target"]),
    }
    lines = [f"{k} {v!r}" for k, v in values.items()]
    n = c["nip"]
    for r, k, b in zip(n["radius"], n["stiffness"], n["damping"], strict=True):
        lines += [f"nip_r {r!r}", f"nip_k {k!r}", f"nip_b {b!r}"]
    return "\n".join(lines) + "\n"


def run_floor(exe: Path, c: dict, tag: str, record: bool = False) -> dict:
    work = HERE / "c_floor"
    params = work / f"{tag}.params"
    params.write_text(floor_params(c))
    args = [str(exe), str(params)]
    rec_path = work / f"{tag}.bin"
    if record:
        args.append(str(rec_path))
    out = subprocess.run(args, check=True, capture_output=True, text=True)
    params.unlink()
    result = json.loads(out.stdout)
    if record:
        result["rows"] = np.fromfile(rec_path).reshape(-1, 3)
        rec_path.unlink()
    return result


# --- child processes (peak memory of one run each) ---------------------------------------------
def child(config_path: str, columns_path: str | None) -> None:
    c = json.loads(Path(config_path).read_text())
    out, wall = run_core(c)
    rows = len(out["columns"]["t"])
    if columns_path:
        np.savez(columns_path, **{k: out["columns"][k] for k in ("t", "x_cw", "delta")})
    last_event = max((e["t_end"] for e in out["events"]), default=None)
    print(
        json.dumps(
            {
                "wall_s": wall,
                "core_wall_s": out["stats"]["wall_time_s"],
                "n_samples": out["stats"]["n_samples"],
                "exact_fraction": out["stats"]["exact_samples"] / out["stats"]["n_samples"],
                "rows": rows,
                "columns": len(out["columns"]),
                "bounce_events": len(out["events"]),
                "last_bounce_end_s": last_event,
                "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            }
        )
    )


def run_child(c: dict, tag: str, keep_columns: bool = False) -> dict:
    """One core run in a fresh process; with ``keep_columns`` its t, x_cw and delta come back
    under "series"."""
    path = HERE / f".{tag}.json"
    columns = HERE / f".{tag}.npz"
    path.write_text(json.dumps(c, allow_nan=False))
    args = [sys.executable, __file__, "--child", str(path)]
    if keep_columns:
        args += ["--columns", str(columns)]
    try:
        out = subprocess.run(args, check=True, capture_output=True, text=True)
        result = json.loads(out.stdout.strip().splitlines()[-1])
        if keep_columns:
            with np.load(columns) as z:
                result["series"] = {k: z[k] for k in z.files}
    finally:
        path.unlink()
        columns.unlink(missing_ok=True)
    return result


def phase_errors(run: dict, ref: dict) -> dict:
    """Errors against the reference over the whole winding and split where the reference's
    last bounce ends (the bouncing phase of the light roll, then steady contact)."""
    t = ref["series"]["t"]
    split = ref["last_bounce_end_s"]
    out = {"whole": rel_error(run["series"], ref["series"])}
    if split is not None and t[0] < split < t[-1]:
        k = int(np.searchsorted(t, split))
        out["bouncing_phase"] = rel_error(run["series"], ref["series"], slice(0, k))
        out["contact_phase"] = rel_error(run["series"], ref["series"], slice(k, None))
        out["split_at_s"] = split
    return out


def end_to_end(repeat: int = 3) -> dict:
    """``contactroll.simulate`` of the default scenario (run, result, summary; no files or
    report), best of ``repeat``, per physical second."""
    scenario = contactroll.load_scenario(SCENARIO)
    span = scenario.to_core_config()["time"]["end"] - scenario.to_core_config()["time"]["start"]
    walls = []
    for _ in range(repeat):
        started = time.perf_counter()
        result = contactroll.simulate(scenario)
        walls.append(time.perf_counter() - started)
    return {
        "scenario": SCENARIO.name,
        "span_s": span,
        "wall_s": min(walls),
        "core_wall_s": result.stats["wall_time_s"],
        "wall_per_physical_s": min(walls) / span,
    }


# --- main ------------------------------------------------------------------------------------
def machine() -> dict:
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu or platform.processor(),
        "nproc": os.cpu_count(),
        "python": platform.python_version(),
        "loadavg_at_start": os.getloadavg(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10x shorter spans (smoke run)")
    ap.add_argument("--out", type=Path, default=HERE / "results.json")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--columns", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.columns)
        return
    from baseline_scipy import Baseline  # here: the memory children need no scipy

    scale = 0.1 if args.quick else 1.0
    window = 2.0 * scale
    full_end = 7200.0 * scale
    every = 800
    res: dict = {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "quick": args.quick,
        "machine": machine(),
    }
    print(f"machine: {res['machine']}")

    # (a), (b): window, equal accuracy against the reference.
    wc = window_config(window)
    ref, _ = run_core(with_substeps(wc, REFERENCE_SUBSTEPS))
    ref = {k: np.asarray(v) for k, v in ref["columns"].items()}
    half_ref, _ = run_core(with_substeps(wc, REFERENCE_SUBSTEPS // 2))
    substeps = wc["time"]["substeps"]
    rk4_wc = with_substeps(wc, substeps)
    core_out, _ = run_core(rk4_wc)
    core_walls = [run_core(rk4_wc)[1] for _ in range(5)]
    auto_wc = with_substeps(wc, substeps, "auto")
    auto_out, _ = run_core(auto_wc)
    auto_walls = [run_core(auto_wc)[1] for _ in range(5)]
    n_window = round(window / wc["time"]["sample_time"])
    res["window"] = {
        "span_s": window,
        "start_s": wc["time"]["start"],
        "samples": n_window,
        "reference": f"core, {REFERENCE_SUBSTEPS} RK4 substeps per sample",
        "reference_self_check": rel_error(half_ref["columns"], ref),
        "peak_to_peak": {k: float(np.ptp(ref[k])) for k in ("x_cw", "delta")},
        "core": {
            "stepper": "rk4",
            "substeps": substeps,
            "wall_s": min(core_walls),
            "error": rel_error(core_out["columns"], ref),
        },
        "core_auto": {
            "stepper": "auto",
            "exact_fraction": auto_out["stats"]["exact_samples"] / n_window,
            "wall_s": min(auto_walls),
            "error": rel_error(auto_out["columns"], ref),
        },
        "baselines": [],
    }
    print(
        f"window {window} s: core rk4 ({substeps} substeps) {min(core_walls) * 1e3:.1f} ms, "
        f"auto {min(auto_walls) * 1e3:.1f} ms"
    )
    for method, rtol, label in BASELINES:
        b = Baseline(wc, method=method, rtol=rtol)
        started = time.perf_counter()
        out = b.run()
        wall = time.perf_counter() - started
        entry = {
            "label": label,
            "method": method,
            "rtol": rtol,
            "atol": "rtol x (1e-3 m, 1e-2 m/s, 1e3 N)",
            "wall_s": wall,
            "rhs_per_sample": out["stats"]["n_rhs"] / b.n_samples,
            "error": rel_error(out["columns"], ref),
            "agreement_with_core": rel_error(out["columns"], core_out["columns"]),
        }
        res["window"]["baselines"].append(entry)
        print(f"  baseline {method} rtol {rtol:g}: {wall:.2f} s, error {entry['error']}")

    # (c), (e): full winding and memory, each run in its own process.
    # The automatic stepper (RK4 fallback at the default substeps), RK4 at the default
    # substeps and at one step per sample (as the C floor), against a converged reference.
    reference = run_child(
        winding_config(full_end, every, WINDING_REFERENCE_SUBSTEPS), "reference", True
    )
    print(f"winding reference: {reference['core_wall_s']:.1f} s")
    tenth = full_end / 10
    ref_tenth = run_child(
        winding_config(tenth, every, WINDING_REFERENCE_SUBSTEPS), "ref_tenth", True
    )
    ref_check = run_child(
        winding_config(tenth, every, 2 * WINDING_REFERENCE_SUBSTEPS), "ref_check", True
    )
    auto = run_child(winding_config(full_end, every, substeps, stepper="auto"), "auto", True)
    print(f"winding auto: {auto['core_wall_s']:.2f} s")
    rk4_default = run_child(winding_config(full_end, every, substeps), "rk4_default", True)
    full = run_child(winding_config(full_end, every, substeps=1), "full", True)
    res["winding_steppers"] = {
        "span_s": full_end,
        "record_every": every,
        "reference": {
            "stepper": "rk4",
            "substeps": WINDING_REFERENCE_SUBSTEPS,
            "core_wall_s": reference["core_wall_s"],
            "bounce_events": reference["bounce_events"],
            "last_bounce_end_s": reference["last_bounce_end_s"],
            "self_check_first_tenth": phase_errors(ref_tenth, ref_check),
        },
    }
    for label, run, n_sub, stepper in [
        ("auto", auto, substeps, "auto"),
        ("rk4_default", rk4_default, substeps, "rk4"),
        ("rk4_1", full, 1, "rk4"),
    ]:
        res["winding_steppers"][label] = {
            "stepper": stepper,
            "substeps": n_sub,
            "core_wall_s": run["core_wall_s"],
            "ns_per_sample": run["core_wall_s"] * 1e9 / run["n_samples"],
            "exact_fraction": run["exact_fraction"],
            "bounce_events": run["bounce_events"],
            "error": phase_errors(run, reference),
        }
    for run in (reference, ref_tenth, ref_check, auto, rk4_default, full):
        run.pop("series")
    same_rows = run_child(winding_config(full_end / 100, every // 100, substeps=1), "same_rows")
    few_rows = run_child(winding_config(full_end / 100, every, substeps=1), "few_rows")
    sub_default = run_child(winding_config(full_end / 10, every), "sub_default")
    res["winding"] = {
        "span_s": full_end,
        "excitation": "sine 1000 N, 10 Hz, on the contact roll, whole winding",
        "record_every": every,
        "substeps": 1,
        **full,
        "x_real_time": full_end / full["core_wall_s"],
        "ns_per_sample": full["core_wall_s"] * 1e9 / full["n_samples"],
    }
    res["memory"] = {
        "full": {"span_s": full_end, "every": every, **full},
        "same_rows_short": {"span_s": full_end / 100, "every": every // 100, **same_rows},
        "few_rows_short": {"span_s": full_end / 100, "every": every, **few_rows},
        "bytes_per_row_recorded": 8 * full["columns"],
    }
    # (f): the default scenario end to end.
    res["end_to_end"] = end_to_end()
    # Same quantity measured for the scenario's default substeps on a tenth of the winding.
    res["core_default_substeps"] = {
        "substeps": substeps,
        "span_s": full_end / 10,
        **sub_default,
        "ns_per_sample": sub_default["core_wall_s"] * 1e9 / sub_default["n_samples"],
    }
    print(
        f"winding {full_end:g} s: {full['core_wall_s']:.2f} s, "
        f"{res['winding']['ns_per_sample']:.0f} ns/sample, maxrss {full['maxrss_mb']:.1f} MB"
    )

    # (d): the C floor, on the full winding and (for its accuracy) on the window.
    exe = build_floor()
    floor_full = run_floor(exe, winding_config(full_end, every), "full")
    floor_again = run_floor(exe, winding_config(full_end, every), "full")
    if floor_again["ns_per_sample"] < floor_full["ns_per_sample"]:
        floor_full = floor_again
    fw = window_config(window)
    fw["schedule"] = [{"time": fw["time"]["start"], "force_set": 3000.0}]
    floor_win = run_floor(exe, fw, "window", record=True)
    rows = floor_win.pop("rows")
    res["c_floor"] = {
        "compiler": "gcc -O3",
        "scheme": "one RK4 step per 125 us sample, no event location",
        "full": floor_full,
        "window_error": rel_error({"x_cw": rows[:, 1], "delta": rows[:, 2]}, ref),
    }

    # Ratios.
    w = res["window"]
    eq = w["baselines"][0]
    core_err = max(w["core"]["error"].values())
    ws = res["winding_steppers"]
    e2e = res["end_to_end"]
    res["ratios"] = {
        "auto_winding_wall_s_for_7200s": ws["auto"]["core_wall_s"] * 7200.0 / full_end,
        "auto_ns_per_sample": ws["auto"]["ns_per_sample"],
        "c_floor_ns_per_sample_over_auto": floor_full["ns_per_sample"]
        / ws["auto"]["ns_per_sample"],
        "rk4_default_ns_per_sample_over_auto": ws["rk4_default"]["ns_per_sample"]
        / ws["auto"]["ns_per_sample"],
        "auto_error_le_rk4_default_error": max(ws["auto"]["error"]["whole"].values())
        <= max(ws["rk4_default"]["error"]["whole"].values()),
        "speedup_auto_vs_baseline_equal_accuracy": eq["wall_s"] / w["core_auto"]["wall_s"],
        "baseline_error_le_auto_error": max(eq["error"].values())
        <= max(w["core_auto"]["error"].values()),
        "speedup_end_to_end_vs_baseline_per_physical_s": (eq["wall_s"] / window)
        / e2e["wall_per_physical_s"],
        "speedup_vs_baseline_equal_accuracy": eq["wall_s"] / w["core"]["wall_s"],
        "baseline_error_le_core_error": max(eq["error"].values()) <= core_err,
        "speedup_vs_baseline_loose": w["baselines"][1]["wall_s"] / w["core"]["wall_s"],
        "baseline_x_real_time": window / eq["wall_s"],
        "baseline_loose_x_real_time": window / w["baselines"][1]["wall_s"],
        "core_window_x_real_time": window / w["core"]["wall_s"],
        "winding_x_real_time": res["winding"]["x_real_time"],
        "winding_wall_s_for_7200s": res["winding"]["core_wall_s"] * 7200.0 / full_end,
        "ns_per_sample_core": res["winding"]["ns_per_sample"],
        "ns_per_sample_core_default_substeps": res["core_default_substeps"]["ns_per_sample"],
        "ns_per_sample_c_floor": floor_full["ns_per_sample"],
        "core_vs_floor": res["winding"]["ns_per_sample"] / floor_full["ns_per_sample"],
        "core_default_substeps_vs_floor": res["core_default_substeps"]["ns_per_sample"]
        / floor_full["ns_per_sample"],
        "c_floor_x_real_time": full_end / floor_full["wall_s"],
    }
    res["machine"]["loadavg_at_end"] = os.getloadavg()
    args.out.write_text(json.dumps(res, indent=2) + "\n")
    print_table(res)
    print(f"\nwrote {args.out}")


def print_table(res: dict) -> None:
    w, r, m = res["window"], res["ratios"], res["memory"]
    rows = [
        ("window (physics)", f"{w['span_s']:g} s from {w['start_s']:g} s", ""),
        ("reference self-check (128 vs 256)", f"{max(w['reference_self_check'].values()):.1e}", ""),
    ]
    for b in w["baselines"]:
        rows.append(
            (
                f"baseline solve_ivp {b['method']} rtol {b['rtol']:g}",
                f"{b['wall_s']:.2f} s ({w['span_s'] / b['wall_s']:.2f}x real time)",
                f"err {max(b['error'].values()):.1e}",
            )
        )
    c = w["core"]
    rows += [
        (
            f"core, {c['substeps']} substeps",
            f"{c['wall_s'] * 1e3:.1f} ms ({r['core_window_x_real_time']:.0f}x real time)",
            f"err {max(c['error'].values()):.1e}",
        ),
        ("C floor (1 RK4/sample)", "", f"err {max(res['c_floor']['window_error'].values()):.1e}"),
        (
            "speed-up vs baseline, equal accuracy",
            f"{r['speedup_vs_baseline_equal_accuracy']:.0f}x",
            "target >= 1000x",
        ),
        ("speed-up vs baseline, loose rtol", f"{r['speedup_vs_baseline_loose']:.0f}x", ""),
        (
            f"winding {res['winding']['span_s']:g} s, 1 substep, "
            f"every {res['winding']['record_every']}",
            f"{res['winding']['core_wall_s']:.2f} s ({r['winding_x_real_time']:.0f}x real time)",
            "target < 6 s, >= 1200x",
        ),
        (
            "ns per sample: core 1 substep / core default substeps / C floor",
            f"{r['ns_per_sample_core']:.0f} / {r['ns_per_sample_core_default_substeps']:.0f} / "
            f"{r['ns_per_sample_c_floor']:.0f}",
            f"{r['core_vs_floor']:.1f}x / {r['core_default_substeps_vs_floor']:.1f}x floor",
        ),
        (
            "maxrss: winding / same rows short / few rows short",
            f"{m['full']['maxrss_mb']:.1f} / {m['same_rows_short']['maxrss_mb']:.1f} / "
            f"{m['few_rows_short']['maxrss_mb']:.1f} MB",
            f"rows {m['full']['rows']} / {m['same_rows_short']['rows']}"
            f" / {m['few_rows_short']['rows']}",
        ),
    ]
    ws = res["winding_steppers"]
    for label in ("auto", "rk4_default", "rk4_1"):
        x = ws[label]
        err = x["error"]
        rows.append(
            (
                f"winding {ws['span_s']:g} s, {x['stepper']} ({x['substeps']} substeps)",
                f"{x['core_wall_s']:.2f} s, {x['ns_per_sample']:.0f} ns/sample",
                f"err {max(err['whole'].values()):.1e}"
                + (
                    f" (contact phase {max(err['contact_phase'].values()):.1e})"
                    if "contact_phase" in err
                    else ""
                ),
            )
        )
    rows += [
        (
            "winding: auto vs C floor per sample",
            f"{r['c_floor_ns_per_sample_over_auto']:.2f}x faster",
            "target >= 3x, <= 1.5 s",
        ),
        (
            "default scenario end to end vs baseline, per physical s",
            f"{r['speedup_end_to_end_vs_baseline_per_physical_s']:.0f}x",
            "target >= 1000x",
        ),
    ]
    width = max(len(a) for a, _, _ in rows)
    print()
    for a, b, c_ in rows:
        print(f"{a:<{width}}  {b:<34} {c_}")


if __name__ == "__main__":
    main()
