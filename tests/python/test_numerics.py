"""The kernels of the damping-loop analysis equal scipy's: the core's matrix exponential
(``contactroll._core.expm``, the exact stepper's Padé) and the numpy root finder (brentq)."""

from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm
from scipy.optimize import brentq

from contactroll import load_scenario
from contactroll._core import expm
from contactroll.analysis.numerics import bracketed_root


def _loop_matrix(name: str) -> np.ndarray:
    """The augmented ZOH matrix [[A, B], [0, 0]]·T of a shipped scenario's damping loop."""
    import importlib

    simulate = importlib.import_module("contactroll.simulate")
    scenario = load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / f"{name}.toml")
    cfg = scenario.to_core_config()
    a_plant = np.asarray(simulate.compile_scenario(scenario).linearised(cfg["time"]["end"], False))
    a = np.zeros((10, 10))
    a[:8, :8] = a_plant
    a[1, 8], a[3, 8] = -1.0 / 50.0, 1.0 / 400.0  # a force input on two masses
    a[8, 8] = -2 * np.pi * 1000.0
    a[8, 9] = 2 * np.pi * 1000.0
    return a * float(cfg["time"].get("sample_time", 125e-6))


@pytest.mark.parametrize("name", ["paper-winder", "test-stand"])
def test_expm_equals_scipy_on_the_damping_loop(name):
    m = _loop_matrix(name)
    ref = scipy_expm(m)
    assert np.max(np.abs(expm(m) - ref)) <= 1e-11 * np.max(np.abs(ref))


def test_expm_equals_scipy_on_random_and_special_matrices():
    rng = np.random.default_rng(7)
    for scale in (1e-3, 0.3, 3.0, 40.0):
        m = scale * rng.standard_normal((6, 6))
        ref = scipy_expm(m)
        assert np.max(np.abs(expm(m) - ref)) <= 1e-12 * np.max(np.abs(ref)), scale
    np.testing.assert_array_equal(expm(np.zeros((3, 3))), np.eye(3))
    rot = np.array([[0.0, -1.0], [1.0, 0.0]]) * np.pi / 2  # a quarter turn
    np.testing.assert_allclose(expm(rot), [[0.0, -1.0], [1.0, 0.0]], atol=1e-15)
    with pytest.raises(ValueError, match="finite"):
        expm(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="outside the allowed range"):
        expm(np.zeros((13, 13)))


@pytest.mark.parametrize(
    "fun, a, b",
    [
        (lambda x: np.cos(x) - x, 0.0, 1.0),
        (lambda x: (x - 0.3) ** 3, 0.0, 1.0),  # a triple root: the Illinois rule still closes in
        (lambda x: np.exp(x) - 1e4, 0.0, 20.0),
        (lambda x: np.tan(x - 0.1), 1.0, -0.5),  # ends given the other way round
    ],
)
def test_bracketed_root_equals_brentq(fun, a, b):
    ref = brentq(fun, min(a, b), max(a, b), xtol=1e-15, maxiter=1000)
    assert abs(bracketed_root(fun, a, b, xtol=1e-9, rtol=1e-12) - ref) <= 1e-9 + 1e-12 * abs(ref)


def test_bracketed_root_refuses_an_interval_without_a_sign_change():
    with pytest.raises(ValueError, match="different signs"):
        bracketed_root(lambda x: x * x + 1.0, -1.0, 1.0)
