"""Step starts of the walking controller on the standing test gait (no simulation): the
boarding step's restart, the overspeed step's braking bound, the speed along the slope.

The collaborators' own decisions are tested in their files (test_touchdown.py,
test_surface_watch.py, ...); here the orchestrator's use of them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from synthetic_gaits import single_gait, standing_gait

from gaitlib.control.config import WalkingConfig
from gaitlib.control.status import ControllerStatus
from gaitlib.control.walking import WalkingController
from gaitlib.library import write_library
from gaitlib.model.cassie import standing_configuration
from gaitlib.model.outputs import Output
from gaitlib.side import Side
from gaitlib.units import CONTROL_PERIOD_S


@pytest.fixture(scope="module")
def library_path(robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("steps") / "standing.h5"
    write_library(path, *single_gait(standing_gait(robot)))
    return path


@pytest.fixture
def controller(robot, library_path):
    return WalkingController(library_path, robot=robot)


def test_a_stance_foot_carried_off_faster_than_the_last_surface_takes_the_step_back(
    controller, robot
):
    """A stance foot boarding_speed_mps faster than the last surface, with the robot's momentum
    about it m H Δv below the gait's, restarts the step on the other foot, the swing foot held
    where it is and placed for a landing that much faster, not behind the belt foot. A robot
    moving along with its foot (no momentum deficit) goes on."""
    cfg = controller.config.surface
    q = robot.to_pinocchio_q(standing_configuration(robot))
    still = np.zeros(robot.nv)
    gait = controller.start_gait
    contact = controller._outputs(q, still, Side.LEFT).stance_point_world_m
    ticks = np.arange(0.0, cfg.boarding_latest_s + 0.005, CONTROL_PERIOD_S)

    def first_boarding(speed_mps: float, t0: float, robot_speed_mps: float = 0.0):
        v = still.copy()
        v[0] = robot_speed_mps  # the pelvis is level: its x axis is the world's
        out = dataclasses.replace(
            controller._outputs(q, v, Side.LEFT),
            stance_point_velocity_world_mps=np.array([speed_mps, 0.0, 0.0]),
            stance_point_world_m=contact,
        )
        for t in t0 + ticks:
            if controller._boarding(q, v, out, float(t)):
                return float(t) - t0
        return None

    controller.surface.surface_speed_mps = 0.0
    controller._start_step(gait, Side.LEFT, 0.5, None)
    domain = controller._domain
    nominal_L = domain.nominal(0.1).L_sagittal
    along = 1.2 + 1.5 * nominal_L / (robot.total_mass * domain.mean_height_m)
    assert first_boarding(1.2, 0.5, robot_speed_mps=along) is None
    assert controller._stance is Side.LEFT and controller.status.boarding_steps == 0

    controller._start_step(gait, Side.LEFT, 1.0, None)
    after = first_boarding(1.2, 1.0)
    assert after == pytest.approx(cfg.boarding_window_s, abs=0.001)
    assert controller._stance is Side.RIGHT and controller.status.boarding_steps == 1
    held = controller._outputs(q, still, Side.RIGHT).y[Output.SWING_FOOT_X]
    np.testing.assert_allclose(controller._curves.alpha[Output.SWING_FOOT_X, 2:], held)
    assert controller.footholds.landing_speed_mps == pytest.approx(1.2, rel=0.03)  # filtered
    wide = controller.config.placement.surface_change_offset_m
    assert controller.footholds.sagittal_range_m == (-wide, wide)
    assert controller.surface.floor_x_m == pytest.approx(contact[0])


def test_a_step_after_one_much_faster_than_aimed_for_may_brake_with_a_longer_step(
    robot, library_path
):
    """Off a walkway onto still ground the robot walks far faster than commanded: the next
    step's bound for longer steps (braking) is raised to surface_change_offset_m, shorter steps
    keep max_sagittal_offset_m. Slightly fast, no measured speed yet, and the feature off all
    keep the usual symmetric bound."""
    base = WalkingConfig()
    over = base.surface.overspeed_mps
    usual = base.placement.max_sagittal_offset_m
    wide = base.placement.surface_change_offset_m
    cases = ((None, over, False), (0.5 + over - 0.05, over, False), (0.5 + over + 0.05, over, True))
    cases += ((0.5 + 1.2, 0.0, False),)
    for measured, setting, raised in cases:
        config = base.replace(surface={"overspeed_mps": setting})
        controller = WalkingController(library_path, robot=robot, config=config)
        controller.set_command(0.5)
        if measured is not None:
            controller.speed.start_step()
            controller.speed.sample(measured)
            controller.speed.end_step(integrate=False)
        controller.status = ControllerStatus()
        controller._start_step(controller.start_gait, Side.LEFT, 0.0, None)
        assert controller.footholds.sagittal_range_m == (-usual, wide if raised else usual)
        assert controller.status.overspeed_steps == (1 if raised else 0)


@pytest.mark.parametrize("incline_deg", [0.0, 15.0])
def test_the_measured_forward_speed_is_along_the_estimated_slope(controller, robot, incline_deg):
    """A rigid robot moving at 1 m/s up a 15° slope reads 1 m/s on the 15° estimate (the
    command's and the gaits' convention), and its cos 15° horizontal part on a flat one."""
    q = robot.to_pinocchio_q(standing_configuration(robot))
    q[3:7] = (0.0, 0.0, 0.0, 1.0)  # level pelvis: its local velocity is the world velocity
    v = np.zeros(robot.nv)
    slope = np.radians(15.0)
    v[0], v[2] = np.cos(slope), np.sin(slope)
    controller.incline.estimate_deg = incline_deg
    out = dataclasses.replace(
        controller._outputs(q, v, Side.LEFT),
        stance_point_world_m=np.zeros(3),
        stance_point_velocity_world_mps=np.zeros(3),
    )
    _, speed = controller._alip(out)
    assert speed == pytest.approx(1.0 if incline_deg == 15.0 else np.cos(slope), abs=1e-9)
