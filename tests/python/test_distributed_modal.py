"""`contactroll analyse modal` on a distributed scenario: modes labelled in-phase or rocking
by the symmetry of their shapes, the shipped distributed paper winder agreeing with the lumped
one."""

import json

import numpy as np
import pytest

from contactroll import load_scenario
from contactroll.analysis.distributed_modal import distributed_modes, mode_label
from contactroll.cli import main
from contactroll.simulate import compile_scenario
from contactroll.summary import modal_summary


def test_a_symmetric_shape_is_in_phase_and_an_antisymmetric_one_rocking():
    y = np.linspace(0.0, 10.0, 51)
    bow = 1.0 - ((y - 5.0) / 5.0) ** 2
    tilt = (y - 5.0) / 5.0
    assert mode_label(np.ones(51), 0.4 * np.ones(51)) == "in-phase"
    assert mode_label(bow, -bow) == "in-phase"
    assert mode_label(tilt, 0.1 * tilt) == "rocking"


@pytest.fixture(scope="module")
def paper_modes():
    return distributed_modes(load_scenario("paper-winder-distributed"))


def test_the_distributed_paper_winder_has_the_lumped_in_phase_pair_and_a_rocking_mode(paper_modes):
    lumped = load_scenario("paper-winder")
    t = 3502.0
    f_lumped = modal_summary(np.asarray(compile_scenario(lumped).linearised(t, True)))[
        "eigenfrequencies_hz"
    ]
    in_phase = [m["frequency_hz"] for m in paper_modes if m["label"] == "in-phase"]
    # The lumped 8.5 Hz (wound roll) and 13.5 Hz (contact roll) modes, within 5 %.
    for f in f_lumped[:2]:
        assert min(abs(g - f) for g in in_phase) < 0.05 * f, (f, in_phase[:4])
    rocking = [m for m in paper_modes if m["label"] == "rocking"]
    assert rocking and rocking[0]["frequency_hz"] < 20.0
    shape = np.asarray(rocking[0]["contact_roll"])
    assert shape[0] * shape[-1] < 0  # the ends move against each other


def test_analyse_modal_of_a_distributed_scenario_writes_the_modes_and_their_shapes(tmp_path):
    out = tmp_path / "out"
    assert main(["analyse", "modal", "paper-winder-distributed", "--out", str(out)]) == 0
    data = json.loads((out / "modal.json").read_text())
    assert data["model"] == "distributed"
    labels = {m["label"] for m in data["modes"]}
    assert labels == {"in-phase", "rocking"}
    assert len(data["modes"][0]["contact_roll"]) == 51
    assert (out / "mode_shapes.png").stat().st_size > 10_000


def test_off_the_middle_the_rocking_lifts_an_end_unless_coupled_drives_damp_it():
    # docs/distributed.md, "Independent or coupled drives": paper-winder-rocking.
    from contactroll import simulate

    scenario = load_scenario("paper-winder-rocking")
    independent = simulate(scenario)
    coupled = simulate(
        scenario.with_changes(
            {"distributed.drives": "coupled", "distributed.rocking_damping": 50000.0}
        )
    )
    assert independent.summary["bouncing"] and not coupled.summary["bouncing"]
    assert independent.columns["open_fraction"].max() > 0.05
    # Each bounce event says where along the width its deepest gap was: at an end.
    assert {e["y_min"] for e in independent.events} <= {0.0, 10.0}

    def rocking_rms(result):
        c, t = result.nodes["contact_roll"], result.nodes["t"]
        r = 0.5 * (c[:, 0] - c[:, -1])[t >= 3502.5]
        return np.sqrt(np.mean((r - r.mean()) ** 2))

    assert rocking_rms(coupled) < 0.6 * rocking_rms(independent)
