"""contactroll: the mechatronic feeding drive of a winder's contact roll.

Simulate the winder with the linear drive's electronic damping, analyse and tune it, and
report. The Python API mirrors the CLI::

    import contactroll
    scenario = contactroll.load_scenario("scenarios/paper-winder.toml")
    result = contactroll.simulate(scenario)
    result.save("out/paper-winder")

The names below are imported on first use (PEP 562), so that ``contactroll --help`` does not
wait for numpy and pydantic.
"""

from __future__ import annotations

import importlib
from typing import Any

# `simulate` is both a submodule and its function: imported here so that the package's
# attribute is the function (simulate.py itself imports only the standard library).
from .simulate import SimulationError, simulate

__all__ = ["Result", "Scenario", "ScenarioError", "SimulationError", "load_scenario", "simulate"]
__version__ = "0.1.0"

_LAZY = {
    "Result": "result",
    "Scenario": "scenario",
    "ScenarioError": "scenario",
    "load_scenario": "scenario",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
