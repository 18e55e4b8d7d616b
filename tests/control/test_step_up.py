"""StepUpReflex on synthetic outputs: when a swing foot counts as caught, and the lift it gets."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitlib.control.step_up import StepUpConfig, StepUpReflex
from gaitlib.errors import ConfigError

T = 0.4
_X, _Z = 5, 7


def _outputs(swing_x_m: float, swing_x_rate_mps: float):
    y, dy = np.zeros(9), np.zeros(9)
    y[_X], dy[_X] = swing_x_m, swing_x_rate_mps
    return SimpleNamespace(y=y, dy=dy)


def _targets(swing_x_m: float = 0.2, swing_x_rate_mps: float = 1.0):
    yd, dyd, ddyd = np.zeros(9), np.zeros(9), np.zeros(9)
    yd[_X], dyd[_X] = swing_x_m, swing_x_rate_mps
    return yd, dyd, ddyd


def _lift(reflex: StepUpReflex, phase: float) -> tuple[float, float, float]:
    """(z, ż, z̈) added to zero height targets at ``phase`` (a caught foot)."""
    targets = _targets()
    reflex.apply(_outputs(0.0, 0.0), targets, phase, phase * T, T)
    return targets[0][_Z], targets[1][_Z], targets[2][_Z]


def test_a_swing_foot_held_behind_its_target_early_in_the_step_is_caught_once():
    """10 cm behind a target running at 1 m/s, not moving: caught at s = 0.2 (and counted
    once); from then on its height target is raised."""
    reflex = StepUpReflex(StepUpConfig())
    assert reflex.apply(_outputs(0.1, 0.0), _targets(), 0.2, 0.2 * T, T)
    assert not reflex.apply(_outputs(0.1, 0.0), _targets(), 0.21, 0.21 * T, T)
    assert _lift(reflex, 0.5)[0] > 0.0


@pytest.mark.parametrize(
    ("foot_x_m", "foot_rate_mps", "phase"),
    [
        (0.18, 0.0, 0.2),  # 2 cm behind: tracking error, not caught
        (0.1, 0.9, 0.2),  # far behind but catching up fast (a fast pelvis, a walkway)
        (0.1, 0.0, 0.02),  # before min_phase: the foot is still leaving the ground
        (0.1, 0.0, 0.6),  # after max_phase: a foot coming down onto the ground
    ],
)
def test_a_foot_close_to_its_target_moving_or_outside_the_window_is_not_caught(
    foot_x_m, foot_rate_mps, phase
):
    reflex = StepUpReflex(StepUpConfig())
    targets = _targets()
    before = [t.copy() for t in targets]
    assert not reflex.apply(_outputs(foot_x_m, foot_rate_mps), targets, phase, phase * T, T)
    for got, want in zip(targets, before, strict=True):
        np.testing.assert_array_equal(got, want)


def test_the_lift_is_raised_over_rise_s_held_and_gone_by_the_end_of_the_step():
    cfg = StepUpConfig()
    reflex = StepUpReflex(cfg)
    caught = 0.2
    assert reflex.apply(_outputs(0.0, 0.0), _targets(), caught, caught * T, T)
    raised = caught + cfg.rise_s / T
    assert _lift(reflex, raised)[0] == pytest.approx(cfg.lift_m)
    assert _lift(reflex, cfg.hold_phase)[0] == pytest.approx(cfg.lift_m)
    assert _lift(reflex, 1.0) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert 0.0 < _lift(reflex, 0.5 * (cfg.hold_phase + 1.0))[0] < cfg.lift_m


def test_the_lift_rates_are_the_time_derivatives_of_the_lift():
    """ż and z̈ of the lift against central differences of z and ż, on the rise and the fade."""
    reflex = StepUpReflex(StepUpConfig())
    reflex.apply(_outputs(0.0, 0.0), _targets(), 0.2, 0.2 * T, T)
    h = 1e-6
    for phase in (0.23, 0.27, 0.8, 0.9):
        _, dz0, ddz0 = _lift(reflex, phase)
        zp, dzp, _ = _lift(reflex, phase + h / T)
        zm, dzm, _ = _lift(reflex, phase - h / T)
        assert dz0 == pytest.approx((zp - zm) / (2 * h), rel=1e-5, abs=1e-7)
        assert ddz0 == pytest.approx((dzp - dzm) / (2 * h), rel=1e-4, abs=1e-5)


def test_a_new_step_forgets_the_caught_foot_and_lift_zero_turns_the_reflex_off():
    reflex = StepUpReflex(StepUpConfig())
    reflex.apply(_outputs(0.0, 0.0), _targets(), 0.2, 0.2 * T, T)
    reflex.reset()
    targets = _targets()
    reflex.apply(_outputs(0.19, 1.0), targets, 0.5, 0.5 * T, T)
    assert targets[0][_Z] == 0.0
    off = StepUpReflex(StepUpConfig(lift_m=0.0))
    assert not off.apply(_outputs(0.0, 0.0), _targets(), 0.2, 0.2 * T, T)


def test_a_search_window_past_the_hold_phase_is_refused():
    with pytest.raises(ConfigError, match=r"step_up\.max_phase"):
        StepUpConfig(max_phase=0.8, hold_phase=0.75)


def test_the_foot_is_judged_against_the_target_it_tracks_footholds_included():
    """2 cm behind the gait's target is a tracking error, but the footholds move the tracked
    target 5 cm further on (added after the reflex, in the tick's torque step): caught; and
    the watch window is what apply looks at."""
    reflex = StepUpReflex(StepUpConfig())
    assert reflex.watching(0.2) and not reflex.watching(0.6)
    assert not reflex.apply(_outputs(0.18, 0.0), _targets(), 0.2, 0.2 * T, T)
    assert reflex.apply(_outputs(0.18, 0.0), _targets(), 0.2, 0.2 * T, T, x_shift=(0.05, 0.0))
    assert not reflex.watching(0.3)  # once per step


def test_the_footholds_x_shift_is_what_add_to_adds():
    from gaitlib.control.placement import FootholdPlanner, PlacementConfig

    planner = FootholdPlanner(PlacementConfig())
    planner.offset_x_m = 0.07
    targets = _targets(0.0, 0.0)
    planner.add_to(targets, 0.3, T, 0.0)
    assert targets[0][_X] > 0.0 and targets[1][_X] > 0.0  # the default planner moves x
    assert planner.x_shift(0.3, T) == pytest.approx((targets[0][_X], targets[1][_X]))
