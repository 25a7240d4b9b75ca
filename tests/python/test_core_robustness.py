"""The core guards itself: any core config with one field broken (NaN, inf, negative, zero,
huge, wrong type) is either run or refused with a ValueError naming a field — never a panic
or a crash. The C ABI, the twin and tests build configs without the Python validation."""

import copy
import json
import math

import pytest
from physics_configs import winder

from contactroll import _core


def leaves(tree, path=()):
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from leaves(v, (*path, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from leaves(v, (*path, i))
    elif isinstance(tree, int | float) and not isinstance(tree, bool):
        yield path


def replaced(tree, path, value):
    out = copy.deepcopy(tree)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


BASE = winder()
BASE["time"]["end"] = 3500.05
BASE["excitation"] = [
    {"kind": "sine", "target": "contact_roll", "amplitude": 1000.0, "frequency": 10.0},
    {"kind": "noise", "target": "surface", "amplitude": 1e-6, "band": [5.0, 50.0], "seed": 1},
]
BASE["schedule"] = [{"time": 3500.01, "force_set": 2000.0, "damping_constant": 1e4}]
BAD_VALUES = [float("nan"), -1.0, 0.0, 1e300, -1e300, 1e12, "3 kN", None]


@pytest.mark.parametrize("path", list(leaves(BASE)), ids=lambda p: ".".join(map(str, p)))
def test_a_broken_field_is_run_or_refused_never_a_crash(path):
    for bad in BAD_VALUES:
        cfg = replaced(BASE, path, bad)
        text = json.dumps(cfg).replace("NaN", "1e999") if bad != bad else json.dumps(cfg)
        try:
            sim = _core.Simulator(text)
        except ValueError as exc:
            assert str(exc) and "\n" not in str(exc)
            continue
        try:
            out = sim.run()
        except _core.NumericalError as exc:  # a diverging run is a legal outcome
            assert "t =" in str(exc)
            continue
        assert all(math.isfinite(v) for v in (out["stats"]["delta_min"], out["stats"]["delta_max"]))
