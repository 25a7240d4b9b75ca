"""contactroll: the mechatronic feeding drive of a winder's contact roll.

Simulate the winder with the linear drive's electronic damping, analyse and tune it, and
report. The Python API mirrors the CLI::

    import contactroll
    scenario = contactroll.load_scenario("scenarios/paper-winder.toml")
    result = contactroll.simulate(scenario)
    result.save("out/paper-winder")
"""

from .result import Result
from .scenario import Scenario, ScenarioError, load_scenario
from .simulate import SimulationError, simulate

__all__ = ["Result", "Scenario", "ScenarioError", "SimulationError", "load_scenario", "simulate"]
__version__ = "0.1.0"
