"""MuJoCo simulation of Cassie: the full model, scenarios, a standing controller and the runner.

Depends on :mod:`gaitlib.control` (the controller interface), never the other way round.
"""

from gaitlib.sim.model import MujocoCassie, load_mujoco_model
from gaitlib.sim.runner import run_scenario, simulate
from gaitlib.sim.scenario import Scenario, load_scenario

__all__ = [
    "MujocoCassie",
    "Scenario",
    "load_mujoco_model",
    "load_scenario",
    "run_scenario",
    "simulate",
]
