"""The exact in-contact stepper (`time.stepper = "auto"`) against RK4: the same physics where
the nip stays closed (to the converged RK4 solution), the same bounce events where it opens,
the energy balance, and bit-for-bit reproducibility (issue 6 §1)."""

import json
from pathlib import Path

import numpy as np
import pytest
import test_physics_closed_forms as closed_forms
from physics_configs import run, winder

import contactroll

ROOT = Path(__file__).resolve().parents[2]
SAMPLE_TIME = 125e-6


def with_stepper(cfg: dict, stepper: str, substeps: int | None = None) -> dict:
    out = json.loads(json.dumps(cfg))
    out["time"]["stepper"] = stepper
    if substeps is not None:
        out["time"]["substeps"] = substeps
    return out


def in_contact_winder(frozen: bool) -> dict:
    cfg = winder()
    cfg["winding"]["frozen"] = frozen
    cfg["time"]["end"] = 3500.6
    cfg["excitation"] = [
        {"kind": "sine", "target": "contact_roll", "amplitude": 1000.0, "frequency": 10.0}
    ]
    return cfg


@pytest.mark.parametrize("frozen", [True, False])
def test_exact_stepping_equals_converged_rk4_while_the_nip_stays_closed(frozen):
    cfg = in_contact_winder(frozen)
    exact = run(with_stepper(cfg, "auto"))
    reference = run(with_stepper(cfg, "rk4", substeps=64))
    assert exact["events"] == reference["events"] == []
    assert exact["stats"]["exact_samples"] >= exact["stats"]["n_samples"] - 1
    assert reference["stats"]["exact_samples"] == 0
    for name in ("x_cw", "x_s", "delta", "f_nip"):
        a, r = exact["columns"][name], reference["columns"][name]
        assert np.max(np.abs(a - r)) <= 1e-9 * np.ptp(r), name


@pytest.mark.parametrize("stepper", ["auto", "rk4"])
def test_energy_balance_closes_with_either_stepper(stepper, monkeypatch):
    seen = []

    def run_with_stepper(cfg):
        out = run(with_stepper(cfg, stepper))
        seen.append(out["stats"]["exact_samples"])
        return out

    monkeypatch.setattr(closed_forms, "run", run_with_stepper)
    closed_forms.test_energy_balance_closes()
    # `auto` steps the in-contact samples exactly; `rk4` none.
    assert (seen[0] > 0) is (stepper == "auto")


def scenario_config(name: str) -> dict:
    return contactroll.load_scenario(ROOT / "scenarios" / f"{name}.toml").to_core_config()


@pytest.mark.parametrize("name", ["paper-table1-b-2500", "paper-table1-b-5000"])
def test_bouncing_scenarios_bounce_alike_with_either_stepper(name):
    cfg = scenario_config(name)
    auto = run(with_stepper(cfg, "auto"))
    rk4 = run(with_stepper(cfg, "rk4"))
    assert auto["stats"]["exact_samples"] > 0
    assert bool(auto["events"]) is bool(rk4["events"])
    assert len(auto["events"]) == len(rk4["events"])
    for a, b in zip(auto["events"], rk4["events"], strict=True):
        assert abs(a["t_start"] - b["t_start"]) < SAMPLE_TIME
        assert abs(a["t_end"] - b["t_end"]) < SAMPLE_TIME


def test_exact_stepping_is_reproducible_bit_for_bit():
    cfg = with_stepper(scenario_config("paper-table1-b-2500"), "auto")
    cfg["time"]["end"] = cfg["time"]["start"] + 3.0
    a, b = run(cfg), run(cfg)
    for name, column in a["columns"].items():
        assert np.array_equal(column, b["columns"][name]), name
    assert a["events"] == b["events"]
