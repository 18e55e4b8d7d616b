"""Step-level decisions of the walking controller: touchdown, speed correction, gait choice.

Uses the structurally complete standing test gait of ``tests/synthetic_gaits.py`` (not a
walking gait), so each decision is checked on its own, without a simulation.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from synthetic_gaits import single_gait, standing_gait

from gaitlib.control.config import WalkingConfig
from gaitlib.control.status import ControllerStatus
from gaitlib.control.walking import WalkingController
from gaitlib.errors import ConfigError
from gaitlib.library import write_library
from gaitlib.model.cassie import standing_configuration


@pytest.fixture(scope="module")
def controller(robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("stepping") / "standing.h5"
    write_library(path, *single_gait(standing_gait(robot)))
    return WalkingController(path, robot=robot)


def _outputs(height_m: float, swing_z_rate_mps: float, swing_x_m: float = 0.5):
    y = np.zeros(9)
    y[5] = swing_x_m
    dy = np.zeros(9)
    dy[7] = swing_z_rate_mps
    return SimpleNamespace(y=y, dy=dy, swing_sole_low_m=height_m, stance_sole_low_m=0.0)


def test_a_loaded_swing_knee_spring_is_a_touchdown_whatever_the_foot_height_says(controller):
    """The load test: 3 cm of swing-foot 'height' (a lagging incline estimate) does not hide a
    touchdown once the knee spring carries load; an unloaded spring there is no touchdown."""
    controller._swing_spring_rad = -0.05
    assert controller._touched_down(_outputs(0.03, 0.0), 0.8)
    controller._swing_spring_rad = -0.002
    assert not controller._touched_down(_outputs(0.03, -0.3), 0.8)


def test_a_swing_foot_at_the_ground_and_descending_is_a_touchdown(controller):
    controller._swing_spring_rad = 0.0
    assert controller._touched_down(_outputs(0.005, -0.2), 0.9)
    assert not controller._touched_down(_outputs(0.005, +0.2), 0.9)  # rising: not yet


def test_a_late_swing_foot_that_stopped_near_the_ground_is_a_touchdown(controller):
    """Past s = 1 the height target keeps descending; a foot within reach of the ground that
    no longer descends stands on it. Before s = 1, or far above the ground, or still
    descending, it is not a touchdown."""
    controller._swing_spring_rad = 0.0
    assert controller._touched_down(_outputs(0.03, 0.0), 1.05)
    assert not controller._touched_down(_outputs(0.03, 0.0), 0.95)
    assert not controller._touched_down(_outputs(0.3, 0.0), 1.05)
    assert not controller._touched_down(_outputs(0.03, -0.3), 1.05)
    assert controller._touched_down(_outputs(0.3, 0.0), controller.config.max_phase)


def test_the_speed_correction_integrates_the_step_mean_error_within_its_bound(controller):
    """Each step adds gain × (mean command − mean speed); it stops at max_speed_bias_mps; a
    step whose error exceeds the window (a transient) or during which the command ramped is
    not integrated."""
    cfg = controller.config
    controller._speed_bias_mps = 0.0
    controller._command_mps = 1.0
    controller._step_start_command_mps = 1.0
    ticks = 800
    controller._step_speed = [0.9 * ticks, ticks, 1.0 * ticks]
    controller._update_speed_bias()
    assert controller._speed_bias_mps == pytest.approx(cfg.speed_integral_gain * 0.1)
    assert controller._target_mps() == pytest.approx(1.0 + cfg.speed_integral_gain * 0.1)
    for _ in range(50):
        controller._update_speed_bias()
    assert controller._speed_bias_mps == pytest.approx(cfg.max_speed_bias_mps)
    before = controller._speed_bias_mps
    controller._step_speed = [0.0, ticks, 1.0 * ticks]  # 1 m/s behind: a transient
    controller._update_speed_bias()
    assert controller._speed_bias_mps == before
    controller._speed_bias_mps = 0.0
    controller._step_start_command_mps = 0.8  # the command ramped during the step
    controller._step_speed = [0.85 * ticks, ticks, 0.9 * ticks]
    controller._update_speed_bias()
    assert controller._speed_bias_mps == 0.0  # lagging a ramp does not wind it up
    controller._command_mps = None


def test_a_bias_that_drove_the_robot_past_the_command_unwinds(controller):
    """A step far faster than commanded is a transient for a bias of zero or below, but a
    positive bias (built while the robot walked slow) unwinds by the window's worth; and the
    same the other way round."""
    cfg = controller.config
    window, gain = cfg.speed_integral_window_mps, cfg.speed_integral_gain
    controller._command_mps = controller._step_start_command_mps = 1.5
    ticks = 800
    for bias, speed, expected in (
        (0.0, 2.3, 0.0),  # a push forward, no bias: ignored
        (-0.2, 2.3, -0.2),  # a bias the same way as the error: ignored
        (0.42, 2.3, 0.42 - gain * window),  # wound up, and now 0.8 m/s fast: unwinds
        (-0.3, 0.7, -0.3 + gain * window),  # and the other way round
    ):
        controller._speed_bias_mps = bias
        controller._steps_beyond_window = 0
        controller._step_speed = [speed * ticks, ticks, 1.5 * ticks]
        controller._update_speed_bias()
        assert controller._speed_bias_mps == pytest.approx(expected)
    controller._command_mps = None


def test_an_error_beyond_the_window_that_persists_is_integrated(controller):
    """0.31 m/s slow step after step (the robot after the ramp to 2 m/s on 8°): the first
    speed_integral_persist_steps − 1 steps pass for a transient, then each adds the window's
    worth. One step back inside the window, or a ramp, starts the count again."""
    cfg = controller.config
    window, gain, persist = (
        cfg.speed_integral_window_mps,
        cfg.speed_integral_gain,
        cfg.speed_integral_persist_steps,
    )
    assert persist > 1
    controller._command_mps = controller._step_start_command_mps = 2.0
    controller._speed_bias_mps, controller._steps_beyond_window = 0.0, 0
    ticks = 800
    slow = [1.69 * ticks, ticks, 2.0 * ticks]

    def step(speed_sums, start=2.0):
        controller._step_start_command_mps = start
        controller._step_speed = list(speed_sums)
        controller._update_speed_bias()
        return controller._speed_bias_mps

    for _ in range(persist - 1):
        assert step(slow) == 0.0
    assert step(slow) == pytest.approx(gain * window)
    assert step(slow) == pytest.approx(2 * gain * window)
    inside = step([1.9 * ticks, ticks, 2.0 * ticks])  # back inside the window: integrated
    assert inside == pytest.approx(2 * gain * window + gain * 0.1)
    assert all(step(slow) == inside for _ in range(persist - 1))
    assert step(slow, start=1.5) == inside  # a ramp, with the count at persist − 1
    assert all(step(slow) == inside for _ in range(persist - 1))
    assert step(slow) == pytest.approx(inside + gain * window)
    controller._command_mps = None


def _two_gait_library(robot, path, a: dict, b: dict):
    info, gait = standing_gait(robot)
    gaits = [
        dataclasses.replace(gait, gait_id=f"g{i}", **changes) for i, changes in enumerate((a, b))
    ]
    write_library(path, info, gaits)
    return path


def test_nearest_incline_bands_sit_halfway_between_the_stored_inclines(robot, tmp_path):
    path = _two_gait_library(robot, tmp_path / "two.h5", {"incline_deg": 0.0}, {"incline_deg": 8.0})
    c = WalkingController(path, robot=robot, config=WalkingConfig(nearest_incline=True))
    assert [(b.from_incline_deg, b.gait_incline_deg) for b in c._bands] == [
        (-90.0, 0.0),
        (4.0, 8.0),
    ]
    c._incline = 3.9
    assert c._select_gait().incline_deg == 0.0
    c._incline = 4.1
    assert c._select_gait().incline_deg == 8.0
    paper = WalkingController(path, robot=robot)  # the paper's bands: the flat gait up to 7.5°
    paper._incline = 6.0
    assert paper._select_gait().incline_deg == 0.0


def test_the_speed_ladder_follows_the_command_but_stays_near_the_measured_speed(robot, tmp_path):
    """Ladder rungs every 0.1 m/s between a 0 and a 1 m/s gait: at most speed_ladder_max_rungs
    per step, never more than speed_ladder_window_mps above the last step's mean speed, and
    never up and away from the command for a robot far faster than it (off a walkway)."""
    path = _two_gait_library(robot, tmp_path / "speeds.h5", {"speed_mps": 0.0}, {"speed_mps": 1.0})
    c = WalkingController(path, robot=robot)
    ladder = c._speed_ladders[0.0]
    assert [round(g.speed_mps, 2) for g in ladder] == [round(0.1 * k, 2) for k in range(11)]
    c._gait = ladder[0]
    c._command_mps = 1.0
    c._last_step_speed_mps = None
    chosen = c._select_gait()
    assert chosen.speed_mps == pytest.approx(0.1 * c.config.speed_ladder_max_rungs)
    c._gait = ladder[5]
    c._last_step_speed_mps = 0.1  # far behind the command: the gait near the state
    chosen = c._select_gait()
    half_rung = 0.5 * c.config.speed_ladder_step_mps
    assert chosen.speed_mps <= 0.1 + c.config.speed_ladder_window_mps + half_rung + 1e-9
    c._gait = chosen
    c._last_step_speed_mps = None
    c._command_mps = chosen.speed_mps + 0.05  # between two rungs: no switch (hysteresis)
    assert c._select_gait() is chosen
    c._gait, c._command_mps = ladder[3], 0.3
    c._last_step_speed_mps = 0.9  # 0.6 m/s faster than commanded: stays on the 0.3 m/s rung
    assert c._select_gait() is ladder[3]
    c._gait = ladder[6]  # and from a faster rung it only comes down towards the command
    assert c._select_gait().speed_mps <= 0.6 + 1e-9


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("speed_ladder_max_rungs", 0),
        ("speed_integral_gain", 1.5),
        ("max_speed_bias_mps", -0.1),
        ("speed_ladder_window_mps", 0.0),
        ("late_descent_mps", -1.0),
        ("touchdown_load_spring_rad", 0.0),
        ("touchdown_stalled_height_m", float("nan")),
        ("boarding_speed_mps", -0.1),
        ("boarding_window_s", float("nan")),
        ("boarding_latest_s", 0.01),
        ("overspeed_mps", -0.5),
    ],
)
def test_bad_stepping_settings_are_refused_naming_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        WalkingConfig(**{field: value})


def _stance_moving(speed_mps: float):
    return SimpleNamespace(stance_point_velocity_world_mps=np.array([speed_mps, 0.0, 0.0]))


def test_a_stance_foot_on_another_surface_widens_the_sagittal_range_towards_recovery(controller):
    """The stance foot's median speed over s ∈ [0.05, 0.25] is compared with the last step's:
    a jump beyond surface_change_mps widens this step's range to surface_change_offset_m
    towards shorter steps if the new surface moves further forward (onto a walkway), towards
    longer ones if it moves further back (off it, onto a treadmill); the other side keeps
    max_sagittal_offset_m. The same speed keeps the normal range, and so does a foot that
    bounces for a fifth of the window (+0.2 m/s on the treadmill's −1.4 m/s belt), which would
    have moved the mean by 0.3 m/s."""
    cfg = controller.config
    usual, wide = cfg.max_sagittal_offset_m, cfg.surface_change_offset_m
    controller._surface_speed_mps = None
    phases = np.linspace(0.0, 0.3, 61)
    steady = lambda speed: [speed] * len(phases)  # noqa: E731
    bounce = [0.2 if 0.15 <= s < 0.19 else -1.4 for s in phases]
    cases = (
        (steady(0.0), (-usual, usual)),
        (steady(0.02), (-usual, usual)),
        (steady(0.8), (-wide, usual)),
        (steady(0.8), (-usual, usual)),
        (steady(-1.4), (-usual, wide)),
        (bounce, (-usual, usual)),
        (steady(-1.4), (-usual, usual)),
    )
    for speeds, expected in cases:
        controller._footholds.reset()
        controller._surface_window = []
        for s, speed in zip(phases, speeds, strict=True):
            controller._watch_surface(_stance_moving(speed), float(s))
        assert controller._footholds.sagittal_range_m == expected
    in_window = [v for s, v in zip(phases, bounce, strict=True) if 0.05 <= s <= 0.25]
    assert np.mean(in_window) > -1.4 + cfg.surface_change_mps
    controller._surface_speed_mps = None


def test_a_stance_foot_carried_off_faster_than_the_last_surface_takes_the_step_back(
    controller, robot
):
    """From boarding_window_s to boarding_latest_s into a step: a stance foot
    boarding_speed_mps or more faster than the last surface, with the robot's momentum about it
    m H Δv below the gait's (a foot on a moving walkway under a robot that has not caught up)
    restarts the step on the other foot, the swing foot held where it is and placed for a
    landing that much faster, not behind the belt foot. A smaller speed jump, a robot moving
    along with its foot (no momentum deficit), and the step after a boarding step all go on."""
    cfg = controller.config
    q = robot.to_pinocchio_q(standing_configuration(robot))
    still = np.zeros(robot.nv)
    gait = controller.start_gait
    ticks = np.arange(0.0, cfg.boarding_latest_s + 0.005, 0.0005)
    contact = controller._outputs(q, still, "left").stance_point_world_m

    def first_boarding(speed_mps: float, t0: float, robot_speed_mps: float = 0.0):
        v = still.copy()
        v[0] = robot_speed_mps  # the pelvis is level: its x axis is the world's
        out = SimpleNamespace(
            stance_point_velocity_world_mps=np.array([speed_mps, 0.0, 0.0]),
            stance_point_world_m=contact,
        )
        for t in t0 + ticks:
            if controller._boarding(q, v, out, float(t)):
                return float(t) - t0
        return None

    try:
        controller._surface_speed_mps = 0.0
        controller._reset_step(gait, "left", 0.0, None)
        assert first_boarding(cfg.boarding_speed_mps - 0.1, 0.0) is None
        controller._reset_step(gait, "left", 0.5, None)
        # moving along with its foot, plus 1.5 times the speed the gait's momentum asks for
        nominal_L = controller._domain.nominal(0.1).L_sagittal
        along = 1.2 + 1.5 * nominal_L / (controller._mass * controller._domain.mean_height_m)
        assert first_boarding(1.2, 0.5, robot_speed_mps=along) is None
        assert controller._stance == "left" and controller.status.boarding_steps == 0

        controller._reset_step(gait, "left", 1.0, None)
        after = first_boarding(1.2, 1.0)
        assert after == pytest.approx(cfg.boarding_window_s, abs=0.001)
        assert controller._stance == "right" and controller.status.boarding_steps == 1
        held = controller._outputs(q, still, "right").y[5]
        np.testing.assert_allclose(controller._alpha[5, 2:], held)
        assert controller._footholds.landing_speed_mps == pytest.approx(1.2, rel=0.03)  # filtered
        wide = cfg.surface_change_offset_m
        assert controller._footholds.sagittal_range_m == (-wide, wide)
        assert controller._belt_floor_x_m == pytest.approx(contact[0])  # no landing behind it

        controller._reset_step(gait, "left", 2.0, None)  # lands on the walkway: no check
        assert first_boarding(1.2, 2.0) is None
        assert controller._footholds.landing_speed_mps == 0.0
        assert controller._belt_floor_x_m is not None
        controller._reset_step(gait, "right", 3.0, None)  # and then checks again
        assert controller._belt_floor_x_m is None
        assert first_boarding(1.2, 3.0) is not None
    finally:
        controller._forget_the_walk()
        controller.status = ControllerStatus()
        controller._reset_step(gait, "right", 0.0, None)


def test_a_step_after_one_much_faster_than_aimed_for_may_brake_with_a_longer_step(controller):
    """Off a walkway onto still ground the robot walks far faster than commanded: the next
    step's bound for longer steps (braking) is raised to surface_change_offset_m, while shorter
    steps keep max_sagittal_offset_m. Slightly fast, no measured speed yet, and the feature
    switched off all keep the usual symmetric bound."""
    cfg = controller.config
    gait = controller.start_gait
    command = 0.5
    try:
        controller._command_mps, controller._speed_bias_mps = command, 0.0
        cases = (
            (None, cfg, False),
            (command + cfg.overspeed_mps - 0.05, cfg, False),
            (command + cfg.overspeed_mps + 0.05, cfg, True),
            (command + 1.2, dataclasses.replace(cfg, overspeed_mps=0.0), False),
        )
        for measured, config, raised in cases:
            controller.config = controller._footholds.config = config
            controller._last_step_speed_mps = measured
            before = controller.status.overspeed_steps
            controller._reset_step(gait, "left", 0.0, None)
            footholds = controller._footholds
            usual = cfg.max_sagittal_offset_m
            longer = cfg.surface_change_offset_m if raised else usual
            assert footholds.sagittal_range_m == (-usual, longer)
            assert controller.status.overspeed_steps == before + (1 if raised else 0)
    finally:
        controller.config = controller._footholds.config = cfg
        controller._forget_the_walk()
        controller.status = ControllerStatus()
        controller._reset_step(gait, "right", 0.0, None)


@pytest.mark.parametrize("incline_deg", [0.0, 15.0])
def test_the_measured_forward_speed_is_along_the_estimated_slope(controller, robot, incline_deg):
    """A rigid robot moving at 1 m/s up a 15° slope reads 1 m/s on the 15° estimate (the
    command's and the gaits' convention), and its cos 15° horizontal part on a flat one."""
    from gaitlib.model.cassie import standing_configuration

    q = robot.to_pinocchio_q(standing_configuration(robot))
    q[3:7] = (0.0, 0.0, 0.0, 1.0)  # level pelvis: its local velocity is the world velocity
    v = np.zeros(robot.pinocchio.nv)
    slope = np.radians(15.0)
    v[0], v[2] = np.cos(slope), np.sin(slope)
    saved = controller._incline
    try:
        controller._incline = incline_deg
        reduced = controller._reduced_state(q, v, np.zeros(3), np.zeros(3))
    finally:
        controller._incline = saved
    expected = 1.0 if incline_deg == 15.0 else np.cos(slope)
    assert reduced.forward_speed_mps == pytest.approx(expected, abs=1e-9)


def test_the_swing_foot_is_aimed_by_its_own_heading_less_its_hip_yaw_tracking_error(controller):
    """A swing sole 0.1 rad off the heading with its hip yaw on target turns the swing hip-yaw
    target by 0.1 rad (full at s = 1, none at s = 0); the same error explained by the hip-yaw
    joint lagging its target changes nothing; a level pelvis on its heading leaves the stance
    hip yaw alone."""
    q = np.zeros(21)
    q[6] = 1.0  # identity base quaternion (x y z w): pelvis yaw 0 = the start heading
    nominal = SimpleNamespace(pelvis_yaw_rad=0.0, swing_heading_rad=0.0)
    swing = "left" if controller._stance == "right" else "right"
    axis = controller._hip_yaw_up[swing]
    saved = controller._heading_rad
    try:
        controller._heading_rad = 0.0
        for s, share in ((0.0, 0.0), (1.0, 1.0)):
            yd = np.zeros(9)
            out = SimpleNamespace(swing_heading_rad=0.1, y=np.zeros(9))
            controller._heading_correction(q, s, yd, nominal, out)
            assert yd[2] == 0.0
            assert yd[3] == pytest.approx(-axis * 0.1 * share)
        yd = np.zeros(9)
        out = SimpleNamespace(swing_heading_rad=0.1, y=np.zeros(9))
        out.y[3] = axis * 0.1  # the joint is 0.1 rad past its target: that is the error
        controller._heading_correction(q, 1.0, yd, nominal, out)
        assert yd[3] == pytest.approx(0.0, abs=1e-12)
    finally:
        controller._heading_rad = saved
