"""Pass criteria: each one fails, with its reason, on a synthetic log built to fail it, and a
robot carried off the back of a treadmill onto a surface moving with the belt fails the row."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gaitlib.errors import ConfigError
from gaitlib.side import Side
from gaitlib.sim.criteria import (
    RunLog,
    Thresholds,
    ankle_torque,
    evaluate,
    joint_torque,
    no_fall,
    on_surface,
    speed_tracking,
)
from gaitlib.sim.profile import Profile
from gaitlib.sim.recording import stance_ankle_demand
from gaitlib.sim.scenario import load_scenario

HZ = 100.0
STEP_S = 0.4
COURSE = ("ground", "walkway", "ground-after")


def passing_log(duration_s: float = 10.0, command: float = 0.5, **changes) -> RunLog:
    """A synthetic 10 s walk that meets every criterion: steps every 0.4 s at the commanded
    speed, upright, on the course to its end, ankle at 10 N·m, motors at half their limit."""
    t = np.arange(0.0, duration_s, 1.0 / HZ)
    n = t.size
    touchdowns = tuple((k * STEP_S, "left" if k % 2 else "right") for k in range(1, 25))
    contacts = (
        (0.0, "left", "ground"),
        (0.0, "right", "ground"),
        (3.0, "left", "walkway"),
        (3.4, "right", "walkway"),
        (6.0, "left", "ground-after"),
        (6.4, "right", "ground-after"),
    )
    log = RunLog(
        t_s=t,
        pelvis_height_m=np.full(n, 0.9),
        pelvis_tilt_rad=np.full(n, 0.05),
        pelvis_lateral_m=np.full(n, -0.5),
        speed_rel_surface_mps=np.full(n, command),
        commanded_speed_mps=np.full(n, command),
        in_contact={"left": np.ones(n, bool), "right": np.ones(n, bool)},
        stance_ankle_Nm=np.full(n, 10.0),
        ankle_demand_measured=True,
        motor_torque_ratio={"left-knee": np.full(n, 0.5), "right-knee": np.full(n, 0.5)},
        touchdowns=touchdowns,
        foot_contacts=contacts,
        course=COURSE,
        steady_windows=((0.0, duration_s, command),),
        duration_s=duration_s,
        simulated_s=duration_s,
    )
    return replace(log, **changes)


def test_the_synthetic_walk_passes_every_criterion():
    """The baseline the other tests change one thing of: it passes, with no reasons."""
    verdict = evaluate(passing_log())
    assert verdict.passed and verdict.reasons == [], verdict
    assert {r.name for r in verdict.results} == {
        "no_fall",
        "on_surface",
        "speed_tracking",
        "ankle_torque",
        "joint_torque",
    }


def test_a_pelvis_below_the_height_limit_fails_no_fall():
    log = passing_log()
    height = log.pelvis_height_m.copy()
    height[500:] = 0.5
    result = no_fall(replace(log, pelvis_height_m=height))
    assert not result.passed and result.reason == "fell_pelvis_low"
    assert result.values["time_s"] == pytest.approx(5.0)


def test_a_pelvis_tilted_beyond_the_limit_fails_no_fall_while_still_high():
    """Upright height but 50° of tilt (a robot toppling over its feet) is a fall."""
    log = passing_log()
    tilt = log.pelvis_tilt_rad.copy()
    tilt[700:] = math.radians(50.0)
    result = no_fall(replace(log, pelvis_tilt_rad=tilt))
    assert not result.passed and result.reason == "fell_tilted"
    assert no_fall(replace(log, pelvis_tilt_rad=tilt), Thresholds(max_pelvis_tilt_deg=60)).passed


def test_a_non_foot_body_on_a_surface_fails_no_fall():
    result = no_fall(passing_log(body_contacts=((4.2, "left-tarsus"),)))
    assert not result.passed and result.reason == "fell_body_contact"
    assert "left-tarsus" in result.detail


def test_a_foot_on_a_surface_off_the_course_fails_left_surface():
    """Carried off the back onto a surface behind (moving or not): not on the course."""
    on_belt = ((0.0, "left", "treadmill"), (0.0, "right", "treadmill"))
    log = passing_log(course=("treadmill",), foot_contacts=on_belt)
    assert on_surface(log).passed
    result = on_surface(replace(log, foot_contacts=(*on_belt, (5.0, "left", "behind"))))
    assert not result.passed and result.reason == "left_surface" and "behind" in result.detail


def test_stepping_back_onto_an_earlier_surface_fails_left_surface():
    """Both feet on the walkway, then one back on the ground before it: left at its rear end."""
    log = passing_log()
    contacts = (*log.foot_contacts[:4], (4.0, "left", "ground"))
    result = on_surface(replace(log, foot_contacts=contacts))
    assert not result.passed and result.reason == "left_surface" and "back" in result.detail


def test_one_foot_touching_the_next_surface_and_coming_back_is_not_leaving():
    """A boarding step taken back (one foot on the walkway, then on the ground again while the
    other never left it) is allowed; the course is still completed."""
    log = passing_log()
    contacts = (
        (0.0, "left", "ground"),
        (0.0, "right", "ground"),
        (2.8, "left", "walkway"),
        (2.9, "left", "ground"),
        *log.foot_contacts[2:],
    )
    assert on_surface(replace(log, foot_contacts=contacts)).passed


def test_a_pelvis_beside_the_surface_fails_left_surface():
    log = passing_log()
    lateral = log.pelvis_lateral_m.copy()
    lateral[800:] = 0.05
    result = on_surface(replace(log, pelvis_lateral_m=lateral))
    assert not result.passed and result.reason == "left_surface" and "beside" in result.detail


def test_a_full_run_that_never_reaches_the_last_surface_fails_course_not_completed():
    """Still on the walkway at the end of the run; a run ended early is left to no_fall."""
    log = passing_log()
    short = replace(log, foot_contacts=log.foot_contacts[:4])
    result = on_surface(short)
    assert not result.passed and result.reason == "course_not_completed"
    assert on_surface(replace(short, simulated_s=5.0)).passed


def test_per_step_speed_oscillation_fails_tracking_although_its_mean_is_right():
    """Steps alternating 0.2 / 0.8 m/s at a 0.5 m/s command: mean error 0, RMS 0.3 > 0.15."""
    log = passing_log()
    step = np.floor(log.t_s / STEP_S).astype(int)
    speed = np.where(step % 2 == 0, 0.2, 0.8)
    assert abs(speed.mean() - 0.5) < 0.02  # a whole-run mean would call this tracked
    result = speed_tracking(replace(log, speed_rel_surface_mps=speed))
    assert not result.passed and result.reason == "speed_tracking"
    (window,) = result.values["windows"]
    assert window["rms_error_mps"] == pytest.approx(0.3, abs=0.01)
    assert window["limit_mps"] == pytest.approx(0.15) and window["t0_s"] == 1.0


def test_each_steady_window_is_reported_and_a_slow_one_fails_alone():
    """Two windows of the command: 0.5 m/s tracked, 1.0 m/s walked at 0.7 m/s."""
    log = passing_log(duration_s=20.0)
    cmd = np.where(log.t_s < 10.0, 0.5, 1.0)
    speed = np.where(log.t_s < 10.0, 0.5, 0.7)
    touchdowns = tuple((k * STEP_S, "left") for k in range(1, 50))
    log = replace(
        log,
        commanded_speed_mps=cmd,
        speed_rel_surface_mps=speed,
        touchdowns=touchdowns,
        steady_windows=((0.0, 10.0, 0.5), (10.0, 20.0, 1.0)),
    )
    result = speed_tracking(log)
    assert not result.passed
    assert [w["passed"] for w in result.values["windows"]] == [True, False]


def test_standing_still_while_told_to_walk_fails_tracking():
    """No touchdowns: the window counts as one step at the mean speed (0 against 0.5)."""
    log = passing_log(speed_rel_surface_mps=np.zeros(1000), touchdowns=())
    result = speed_tracking(log)
    assert not result.passed and result.values["windows"][0]["steps"] == 1


def test_profile_constant_spans_are_the_steady_windows():
    p = Profile(((0.0, 0.0), (2.0, 0.0), (4.0, 0.4), (14.0, 0.4), (16.0, 0.2), (30.0, 0.2)))
    assert p.constant_spans(45.0) == [(0.0, 2.0, 0.0), (4.0, 14.0, 0.4), (16.0, 45.0, 0.2)]
    assert Profile.constant(0.5).constant_spans(10.0) == [(0.0, 10.0, 0.5)]


def test_an_ankle_demand_beyond_the_band_for_over_5_percent_of_stance_fails():
    """10 % of stance at 30 N·m before the clip fails; 3 % passes; no-stance samples do not
    count."""
    log = passing_log()
    demand = log.stance_ankle_Nm.copy()
    demand[:100] = 30.0
    result = ankle_torque(replace(log, stance_ankle_Nm=demand))
    assert not result.passed and result.reason == "ankle_demand" and result.measured
    assert result.values["fraction_within_band"] == pytest.approx(0.9)
    demand[30:100] = math.nan  # feet in the air
    assert ankle_torque(replace(log, stance_ankle_Nm=demand)).passed


def test_the_clipped_torque_stand_in_is_marked_not_measured():
    result = ankle_torque(passing_log(ankle_demand_measured=False))
    assert result.passed and not result.measured and "not exposed" in result.detail


def test_the_demand_is_read_from_the_controller_status_when_it_exists():
    """getattr(controller.status, 'stance_ankle_demand_Nm', None): None without it."""

    class Status:
        stance_ankle_demand_Nm = 31.5

    class WithDemand:
        status = Status()

    class Without:
        status = object()

    assert stance_ankle_demand(WithDemand()) == 31.5
    assert stance_ankle_demand(Without()) is None and stance_ankle_demand(object()) is None


def test_a_motor_saturated_for_over_5_percent_of_the_run_fails_joint_torque():
    log = passing_log()
    ratio = log.motor_torque_ratio["left-knee"].copy()
    ratio[:80] = 1.0
    result = joint_torque(replace(log, motor_torque_ratio={"left-knee": ratio}))
    assert not result.passed and result.reason == "torque_saturated"
    assert "left-knee" in result.detail and result.values["saturated_fraction"]["left-knee"] == 0.08


def test_the_verdict_lists_every_failure_reason_in_criterion_order():
    log = passing_log(body_contacts=((4.0, "cassie-pelvis"),), ankle_demand_measured=True)
    ratio = {"left-knee": np.ones(1000)}
    verdict = evaluate(replace(log, motor_torque_ratio=ratio))
    assert not verdict.passed
    assert verdict.reasons == ["fell_body_contact", "torque_saturated"]
    stored = verdict.to_dict()
    assert stored["reasons"] == verdict.reasons
    assert stored["criteria"]["joint_torque"]["reason"] == "torque_saturated"


@pytest.mark.parametrize(
    ("field", "value"),
    [("max_pelvis_tilt_deg", 95.0), ("ankle_min_fraction", 1.5), ("min_pelvis_height_m", -1.0)],
)
def test_thresholds_out_of_range_are_refused_naming_the_field(field, value):
    with pytest.raises(ConfigError) as info:
        Thresholds(**{field: value})
    assert info.value.field == field


# The standing robot carried off the back of a belt onto a surface moving with it (4 s).
CARRIED_OFF = Path(__file__).parent / "data" / "carried_off.toml"


def test_a_robot_carried_off_the_back_of_the_belt_onto_a_moving_surface_fails_left_surface(
    tmp_path,
):
    """The standing controller on a 0.8 m belt ramping to 0.5 m/s is carried backwards onto
    a surface behind it that moves with the belt: it never falls (the old verdict passed it),
    and the run fails on_surface with ``left_surface``, and only that."""
    from gaitlib.sim.runner import run_scenario

    scenario = load_scenario(CARRIED_OFF)
    assert scenario.course_names == ("treadmill",)
    metrics = run_scenario(scenario, "standing", tmp_path, plots=False)
    assert not metrics["fell"] and metrics["simulated_s"] == pytest.approx(4.0)
    assert metrics["passed"] is False and metrics["failure_reasons"] == ["left_surface"]
    assert "behind" in metrics["criteria"]["on_surface"]["detail"]
    assert metrics["time_on_surface_s"]["behind"] > 0.5  # it stood there, carried along


def test_the_ankle_demand_is_reported_per_side_and_at_the_bound():
    """Peak and fraction at the bound, overall and per side, from each side's own samples."""
    log = passing_log()
    n = len(log.t_s)
    left, right = np.full(n, math.nan), np.full(n, math.nan)
    left[: n // 2] = 5.0
    left[:10] = -23.0  # on the bound counts as saturated
    right[n // 2 :] = 12.0
    right[n // 2 : n // 2 + 30] = 40.0
    overall = np.fmax(np.abs(left), np.abs(right))
    result = ankle_torque(
        replace(
            log, stance_ankle_Nm=overall, stance_ankle_by_side_Nm={"left": left, "right": right}
        )
    )
    half = n - n // 2
    assert result.values["max_stance_ankle_demand_Nm"] == 40.0
    assert result.values["stance_ankle_saturated_fraction"] == pytest.approx(40 / n)
    assert result.values["by_side"]["left"] == {
        "max_stance_ankle_demand_Nm": 23.0,
        "stance_ankle_saturated_fraction": pytest.approx(10 / (n // 2)),
    }
    assert result.values["by_side"]["right"]["stance_ankle_saturated_fraction"] == pytest.approx(
        30 / half
    )
    never = ankle_torque(
        replace(log, stance_ankle_by_side_Nm={"left": left, "right": np.full(n, math.nan)})
    )
    assert never.values["by_side"]["right"] is None


def test_the_walking_controllers_demand_is_keyed_by_its_stance_side():
    class Status:
        stance_ankle_demand_Nm = -7.5
        stance = Side.LEFT

    class Controller:
        status = Status()

    assert stance_ankle_demand(Controller()) == {"left": -7.5}
