"""Nip tables derived from a film's stack-test law (`nip.material`)."""

from pathlib import Path

import numpy as np
import pytest

from contactroll import ScenarioError, load_scenario
from contactroll.film import MATERIALS, nip_contact, nip_table, radial_modulus, stack_stress

ROOT = Path(__file__).resolve().parents[2]


def test_radial_modulus_is_the_derivative_of_the_stack_test_law():
    law = MATERIALS["PET"]
    eps = np.linspace(0.0, 0.03, 7)
    h = 1e-7
    numeric = (stack_stress(eps + h, law) - stack_stress(eps - h, law)) / (2 * h)
    np.testing.assert_allclose(radial_modulus(stack_stress(eps, law), law), numeric, rtol=1e-6)


def test_contact_half_width_is_the_winkler_hertz_fixed_point():
    law = MATERIALS["PET"]
    q, r_eff, depth = 300.0, 0.1, law.depth
    a, p, er, k = nip_contact(q, r_eff, law, depth)
    assert p == pytest.approx(q / (2 * a))
    assert a == pytest.approx((1.5 * q * r_eff / (er / depth)) ** (1 / 3), rel=1e-9)
    assert k == pytest.approx(2 * a * er / depth)


def test_pet_table_reproduces_the_calibrated_paper_winder():
    """The shipped paper winder carries the table derived in docs/paper-winder.md §4."""
    shipped = load_scenario(ROOT / "scenarios" / "paper-winder.toml").nip
    r, k, b = nip_table(
        "PET", shipped.radius, width=10.0, contact_roll_radius=0.15, pressing_force=3000.0
    )
    np.testing.assert_allclose(k, shipped.stiffness, rtol=1e-5)
    np.testing.assert_allclose(b, shipped.damping, rtol=1e-4)


def test_scenario_with_a_material_derives_its_tables(tmp_path):
    text = (ROOT / "scenarios" / "paper-winder.toml").read_text()
    start = text.index("[nip]")
    end = text.index("[plant]")
    path = tmp_path / "pet.toml"
    path.write_text(text[:start] + '[nip]\nmaterial = "PET"\n\n' + text[end:])
    nip = load_scenario(path).nip
    assert nip.material == "PET" and nip.pressing_force == 3000.0  # the scheduled set point
    assert len(nip.radius) == 18 and nip.radius[0] == pytest.approx(0.15)
    i = int(np.argmin(np.abs(np.array(nip.radius) - 0.4)))
    assert np.interp(0.4, nip.radius, nip.stiffness) == pytest.approx(8.398e6, rel=2e-3), i
    # A stiffer film (smaller compressed depth) gives a stiffer nip.
    stiff = (
        load_scenario(path)
        .with_changes(
            {"nip.depth": 0.03, "nip.stiffness": None, "nip.damping": None, "nip.radius": None}
        )
        .nip
    )
    assert np.interp(0.4, stiff.radius, stiff.stiffness) > 1.5 * 8.398e6


def test_missing_tables_without_material_is_an_error_naming_the_field(tmp_path):
    text = (ROOT / "scenarios" / "paper-winder.toml").read_text()
    start, end = text.index("[nip]"), text.index("[plant]")
    path = tmp_path / "none.toml"
    path.write_text(text[:start] + "[nip]\nradius = [0.2]\n\n" + text[end:])
    with pytest.raises(ScenarioError, match=r"nip\.stiffness: missing.*nip\.material"):
        load_scenario(path)


def _pet_winder(**nip):
    """The shipped paper winder with its nip table derived from `nip.material` instead."""
    import tomllib

    from contactroll.scenario import Scenario

    with open(ROOT / "scenarios" / "paper-winder.toml", "rb") as fh:
        data = tomllib.load(fh)
    data["nip"] = {"radius": data["nip"]["radius"], "material": "PET", **nip}
    return Scenario.from_dict(data)


@pytest.mark.parametrize(
    ("change", "force", "width", "roll_radius"),
    [
        ({"schedule[0].force_set": 6000.0}, 6000.0, 10.0, 0.15),
        ({"winding.width": 5.0}, 3000.0, 5.0, 0.15),
        ({"plant.contact_roll_radius": 0.3}, 3000.0, 10.0, 0.3),
    ],
)
def test_with_changes_rederives_the_nip_table_from_the_material(change, force, width, roll_radius):
    sc = _pet_winder()
    assert sc.nip.stiffness[0] == pytest.approx(8.23e6, rel=2e-3)
    changed = sc.with_changes(change)
    _, k, b = nip_table(
        "PET",
        sc.nip.radius,
        width=width,
        contact_roll_radius=roll_radius,
        pressing_force=force,
    )
    np.testing.assert_allclose(changed.nip.stiffness, k, rtol=1e-12)
    np.testing.assert_allclose(changed.nip.damping, b, rtol=1e-12)
    assert changed.nip.pressing_force == force
    # A second change starts from the changed scenario, not from the first derivation.
    again = changed.with_changes({"drive.damping_constant": 6000.0})
    np.testing.assert_allclose(again.nip.stiffness, k, rtol=1e-12)


def test_with_changes_equals_the_changed_file_and_keeps_a_given_pressing_force():
    from contactroll.simulate import compile_scenario
    from contactroll.summary import modal_summary

    pinned = _pet_winder(pressing_force=3000.0).with_changes({"schedule[0].force_set": 6000.0})
    assert pinned.nip.stiffness[0] == pytest.approx(8.23e6, rel=2e-3)
    changed = _pet_winder().with_changes({"schedule[0].force_set": 6000.0})
    assert changed.nip.stiffness[0] == pytest.approx(1.56e7, rel=5e-3)
    data = _pet_winder().model_dump()
    data["nip"] = {"radius": data["nip"]["radius"], "material": "PET"}
    data["schedule"][0]["force_set"] = 6000.0
    written = type(changed).from_dict(data)  # the scenario file with 6000 N written in it

    def first_mode(sc):
        a = compile_scenario(sc).linearised(3503.0, True)
        return modal_summary(a)["eigenfrequencies_hz"][0]

    assert first_mode(changed) == pytest.approx(first_mode(written), rel=1e-12)
    assert first_mode(changed) == pytest.approx(9.13, abs=0.01)  # 8.50 Hz at 3000 N


def _pet_winder_data(**winding) -> dict:
    """The shipped paper winder's file with the nip from `nip.material` and the given
    winding fields (the file's film density left out unless given)."""
    import tomllib

    with open(ROOT / "scenarios" / "paper-winder.toml", "rb") as fh:
        data = tomllib.load(fh)
    data["nip"] = {"radius": data["nip"]["radius"], "material": "PET"}
    data["winding"].pop("film_density")
    data["winding"].update(winding)
    return data


def test_with_changes_of_the_material_takes_the_new_films_density_unless_given():
    # The wound mass grows with the film density: PET's 1390 kg/m³ kept for a PE film would
    # overstate the wound roll's mass by half. A density the file gives stays given.
    from contactroll.film import material_law
    from contactroll.scenario import Scenario

    pet = Scenario.from_dict(_pet_winder_data())
    assert pet.winding.film_density == material_law("PET").density
    pe = pet.with_changes({"nip.material": "PE"})
    assert pe.winding.film_density == material_law("PE").density == 920.0
    given = Scenario.from_dict(_pet_winder_data(film_density="1000 kg/m^3"))
    assert given.with_changes({"nip.material": "PE"}).winding.film_density == 1000.0
