"""StateMap's torque maps: design torques to the robot's and back are exact inverses."""

from __future__ import annotations

import numpy as np

from gaitlib.control.state_map import StateMap


def test_design_and_robot_torques_are_inverse_maps(robot):
    """Random design motor torques → the robot's (Agility's order and signs) → design, to rounding;
    a motor the robot's dict leaves out reads 0."""
    state_map = StateMap(robot)
    rng = np.random.default_rng(5)
    for _ in range(20):
        design = rng.normal(size=len(robot.actuator_names))
        robot_torques = state_map.robot_torques(design)
        assert list(robot_torques) == list(state_map.conventions.motor_names)
        np.testing.assert_allclose(state_map.design_torques(robot_torques), design, rtol=1e-15)
    missing = dict(state_map.robot_torques(np.ones(len(robot.actuator_names))))
    name = next(iter(missing))
    del missing[name]
    design = state_map.design_torques(missing)
    assert np.count_nonzero(design == 0.0) == 1
