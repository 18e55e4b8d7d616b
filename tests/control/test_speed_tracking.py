"""SpeedTracker on synthetic steps: the integral, its bound, ramps, transients, persistence."""

from __future__ import annotations

import pytest

from gaitlib.control.speed_tracking import SpeedTracker, SpeedTrackingConfig

TICKS = 800


def _step(tracker: SpeedTracker, speed_mps: float, integrate: bool = True) -> float:
    """One step of TICKS ticks at ``speed_mps``; returns the bias after it."""
    tracker.start_step()
    for _ in range(TICKS):
        tracker.sample(speed_mps)
    tracker.end_step(integrate=integrate)
    return tracker.bias_mps


@pytest.fixture
def tracker():
    t = SpeedTracker(SpeedTrackingConfig())
    t.set_command(1.0)
    return t


def test_the_bias_integrates_the_step_mean_error_within_its_bound(tracker):
    """Each step adds gain × (mean command − mean speed); it stops at max_bias_mps."""
    cfg = tracker.config
    assert _step(tracker, 0.9) == pytest.approx(cfg.integral_gain * 0.1)
    assert tracker.target_mps() == pytest.approx(1.0 + cfg.integral_gain * 0.1)
    assert tracker.last_step_speed_mps == pytest.approx(0.9)
    for _ in range(50):
        _step(tracker, 0.9)
    assert tracker.bias_mps == pytest.approx(cfg.max_bias_mps)


def test_a_transient_a_ramp_and_a_forced_step_are_not_integrated(tracker):
    """A step 1 m/s behind (a transient, the bias 0), a step during which the command ramped,
    and a forced step end leave the bias alone."""
    assert _step(tracker, 0.0) == 0.0
    tracker.set_command(0.8)
    tracker.start_step()
    for k in range(TICKS):
        tracker.set_command(0.8 + 0.2 * k / TICKS)
        tracker.sample(0.85)
    tracker.end_step(integrate=True)
    assert tracker.bias_mps == 0.0
    tracker.set_command(1.0)
    assert _step(tracker, 0.9, integrate=False) == 0.0


def test_without_a_command_nothing_is_sampled_or_integrated():
    tracker = SpeedTracker(SpeedTrackingConfig())
    assert _step(tracker, 0.5) == 0.0
    assert tracker.target_mps() is None and tracker.last_step_speed_mps is None


def test_a_bias_that_drove_the_robot_past_the_command_unwinds():
    """Far faster than commanded is a transient for a bias of zero or below, but a positive
    bias (built while the robot walked slow) unwinds by the window's worth, and the same the
    other way round."""
    cfg = SpeedTrackingConfig()
    window, gain = cfg.integral_window_mps, cfg.integral_gain
    for bias, speed, expected in (
        (0.0, 2.3, 0.0),
        (-0.2, 2.3, -0.2),
        (0.42, 2.3, 0.42 - gain * window),
        (-0.3, 0.7, -0.3 + gain * window),
    ):
        tracker = SpeedTracker(cfg)
        tracker.set_command(1.5)
        tracker.bias_mps = bias
        assert _step(tracker, speed) == pytest.approx(expected)


def test_an_error_beyond_the_window_that_persists_is_integrated():
    """0.31 m/s slow step after step: the first integral_persist_steps − 1 steps pass for a
    transient, then each adds the window's worth. One step back inside the window, or a ramp,
    starts the count again."""
    cfg = SpeedTrackingConfig()
    window, gain, persist = cfg.integral_window_mps, cfg.integral_gain, cfg.integral_persist_steps
    assert persist > 1
    tracker = SpeedTracker(cfg)
    tracker.set_command(2.0)
    for _ in range(persist - 1):
        assert _step(tracker, 1.69) == 0.0
    assert _step(tracker, 1.69) == pytest.approx(gain * window)
    assert _step(tracker, 1.69) == pytest.approx(2 * gain * window)
    inside = _step(tracker, 1.9)
    assert inside == pytest.approx(2 * gain * window + gain * 0.1)
    assert all(_step(tracker, 1.69) == inside for _ in range(persist - 1))
    tracker.set_command(1.5)  # a ramp from 1.5 to 2 m/s, with the count at persist − 1
    tracker.start_step()
    tracker.set_command(2.0)
    for _ in range(TICKS):
        tracker.sample(1.69)
    tracker.end_step(integrate=True)
    assert tracker.bias_mps == inside
    assert all(_step(tracker, 1.69) == inside for _ in range(persist - 1))
    assert _step(tracker, 1.69) == pytest.approx(inside + gain * window)


def test_overspeed_is_measured_against_the_target_or_the_gait():
    tracker = SpeedTracker(SpeedTrackingConfig())
    tracker.set_command(1.0)
    assert tracker.overspeed_mps(0.5) == 0.0  # no step measured yet
    _step(tracker, 1.4, integrate=False)
    assert tracker.overspeed_mps(0.5) == pytest.approx(0.4)
    tracker.set_command(float("nan"))  # no command: against the gait's speed
    assert tracker.overspeed_mps(0.5) == pytest.approx(0.9)
