"""The compiled and the NumPy paths of the walking controller give the same torques.

The NumPy controller walks 1.5 s in MuJoCo (launch, then steps) while every state it is handed
is kept; the compiled controller is then handed the same states. Both must take the same
decisions (steps, gaits, fallbacks) and return torques equal to 1e-6 N·m at every tick (the
kernels agree with the NumPy path to 1e-9 per evaluation, tests/control/test_compiled.py).
"""

from __future__ import annotations

import dataclasses

import pytest

from gaitlib.control.config import WalkingConfig
from gaitlib.control.walking import WalkingController


class _Recorder:
    def __init__(self, controller) -> None:
        self.controller, self.ticks = controller, []
        self.command = None

    def reset(self, state) -> None:
        self.first = state
        self.controller.reset(state)

    def set_command(self, speed_mps: float) -> None:
        self.command = speed_mps
        self.controller.set_command(speed_mps)

    def step(self, state, t):
        torques = self.controller.step(state, t)
        self.ticks.append((state, t, self.command, torques))
        return torques


def test_compiled_and_numpy_controllers_agree_tick_by_tick(
    walking_library_path, scenario_dir, tmp_path
):
    pytest.importorskip("casadi")
    from gaitlib.control.compiled import CompiledOutputDynamics
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import load_scenario

    numpy_config = WalkingConfig().replace(tracking={"kernel": "numpy"})
    reference = WalkingController(walking_library_path, config=numpy_config)
    compiled = WalkingController(
        walking_library_path, config=WalkingConfig().replace(tracking={"kernel": "compiled"})
    )
    assert isinstance(compiled.dynamics, CompiledOutputDynamics)
    scenario = load_scenario(scenario_dir / "treadmill_flat_0.5mps.toml")
    recorder = _Recorder(reference)
    run_scenario(dataclasses.replace(scenario, duration_s=1.5), recorder, tmp_path, plots=False)
    assert reference.status.steps >= 1  # past the launch, into walking

    compiled.reset(recorder.first)
    worst = 0.0
    for state, t, command, expected in recorder.ticks:
        if command is not None:
            compiled.set_command(command)
        torques = compiled.step(state, t)
        worst = max(worst, max(abs(torques[n] - expected[n]) for n in expected))
    assert compiled.status.steps == reference.status.steps
    assert compiled.status.gait_id == reference.status.gait_id
    assert compiled.status.fallbacks == reference.status.fallbacks
    assert worst < 1e-6
