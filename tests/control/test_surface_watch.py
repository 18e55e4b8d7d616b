"""SurfaceWatch on synthetic stance-foot speeds: surface changes and the boarding test."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlib.control.surface_watch import SurfaceConfig, SurfaceWatch
from gaitlib.units import CONTROL_PERIOD_S


def _observe_step(watch: SurfaceWatch, speeds) -> object:
    """One step's ticks over s ∈ [0, 0.3]; returns the change it reported, if any."""
    watch.start_step()
    change = None
    for s, speed in zip(np.linspace(0.0, 0.3, len(speeds)), speeds, strict=True):
        change = watch.observe(float(speed), float(s)) or change
    return change


def test_a_stance_foot_on_another_surface_is_a_change_once_per_step():
    """A median stance-foot speed that jumps beyond change_mps from the last step's is a
    change (faster: onto a walkway; slower: onto a treadmill); the same speed, a small drift
    and a foot that bounces for a fifth of the window (+0.2 m/s on a −1.4 m/s belt, which
    moves the mean by 0.3 m/s) are not."""
    watch = SurfaceWatch(SurfaceConfig())
    n = 61
    bounce = [0.2 if 0.15 <= s < 0.19 else -1.4 for s in np.linspace(0.0, 0.3, n)]
    expected = [None, None, True, None, False, None, None]
    cases = ([0.0] * n, [0.02] * n, [0.8] * n, [0.8] * n, [-1.4] * n, bounce, [-1.4] * n)
    for speeds, faster in zip(cases, expected, strict=True):
        change = _observe_step(watch, speeds)
        assert (change.faster if change is not None else None) == faster
    window = [v for s, v in zip(np.linspace(0, 0.3, n), bounce, strict=True) if 0.05 <= s <= 0.25]
    assert np.mean(window) > -1.4 + watch.config.change_mps


def _first_candidate(watch: SurfaceWatch, speed_mps: float) -> float | None:
    cfg = watch.config
    for k in range(int((cfg.boarding_latest_s + 0.005) / CONTROL_PERIOD_S)):
        gain = watch.boarding_candidate(k * CONTROL_PERIOD_S, speed_mps)
        if gain is not None:
            return k * CONTROL_PERIOD_S
    return None


def test_a_foot_carried_delta_v_faster_for_long_enough_is_a_boarding_candidate():
    """From boarding_window_s on, after half that window on end Δv faster than the last
    surface: a candidate; a smaller jump is none; no candidate without a known surface."""
    watch = SurfaceWatch(SurfaceConfig())
    cfg = watch.config
    watch.start_step()
    assert _first_candidate(watch, 1.2) is None  # no surface measured yet
    watch.surface_speed_mps = 0.0
    watch.start_step()
    assert _first_candidate(watch, cfg.boarding_speed_mps - 0.1) is None
    watch.start_step()
    assert _first_candidate(watch, 1.2) == pytest.approx(cfg.boarding_window_s, abs=0.001)


def _candidate_over(watch: SurfaceWatch, speeds_mps) -> float | None:
    """The first gain over one tick per speed from the step start, or None."""
    watch.start_step()
    for k, speed in enumerate(speeds_mps):
        gain = watch.boarding_candidate(k * CONTROL_PERIOD_S, float(speed))
        if gain is not None:
            return gain
    return None


def test_a_kick_of_the_stance_foot_is_no_boarding_but_a_steady_carry_is():
    """Decision 0302: a stance contact point kicked from rest to 2.2 m/s and back within 40 ms
    (an impact on still ground, measured on a model with heavier rotors) spreads by more than
    Δv and is no candidate, though every sample is Δv faster; a foot carried at 0.8 m/s with
    ±0.1 m/s of jitter is one, with the mean gain."""
    watch = SurfaceWatch(SurfaceConfig())
    watch.surface_speed_mps = 0.0
    t = np.arange(int(watch.config.boarding_latest_s / CONTROL_PERIOD_S)) * CONTROL_PERIOD_S
    during = (t >= 0.04) & (t <= 0.08)
    kick = np.where(during, 0.5 + 1.7 * np.sin(np.pi * (t - 0.04) / 0.04), 0.0)
    assert (kick[during] >= watch.config.boarding_speed_mps).all()
    assert _candidate_over(watch, kick) is None
    carried = 0.8 + 0.1 * np.sin(2 * np.pi * t / 0.01)
    assert _candidate_over(watch, carried) == pytest.approx(0.8, abs=0.02)


def test_a_boarding_step_and_the_next_are_not_checked_and_keep_the_belt_floor():
    watch = SurfaceWatch(SurfaceConfig())
    watch.surface_speed_mps = 0.0
    watch.start_step()
    step = watch.board(1.2, belt_foot_x_m=3.0)
    assert step.gain_mps == 1.2 and watch.floor_x_m == 3.0
    assert watch.start_step() == pytest.approx(1.2)  # the boarding step itself
    assert _first_candidate(watch, 1.2) is None and watch.floor_x_m == 3.0
    assert watch.start_step() == 0.0  # the step after it: still not checked
    assert _first_candidate(watch, 1.2) is None and watch.floor_x_m == 3.0
    assert watch.start_step() == 0.0  # then checked again, the floor gone
    assert watch.floor_x_m is None and _first_candidate(watch, 1.2) is not None


def test_boarding_is_off_at_zero_speed():
    watch = SurfaceWatch(SurfaceConfig(boarding_speed_mps=0.0))
    watch.surface_speed_mps = 0.0
    watch.start_step()
    assert _first_candidate(watch, 2.0) is None


def _full_step(watch: SurfaceWatch, speed_at) -> None:
    """One whole step's ticks over s ∈ [0, 1] with stance-foot speed speed_at(s)."""
    watch.start_step()
    for s in np.linspace(0.0, 1.0, 201):
        watch.observe(float(speed_at(s)), float(s))


def test_after_a_foot_dragged_across_the_edge_and_held_the_next_step_is_not_checked():
    """A stance foot dragged at 0.27 m/s while its surface is read (s ≤ 0.3), then held still
    (heel on the ground; Agility's file at start −1.5 m, decision 0013): the next step's 0.75
    m/s foot on the belt is no boarding candidate. The same foot carried steadily at 0.27 m/s,
    standing still, or a ground foot slipping back late in stance (−0.35 m/s; gaitlib's 1.2 m/s
    walkway, one step before the belt) leaves the next step checked."""
    dragged = lambda s: 0.27 if s < 0.3 else 0.02  # noqa: E731
    slipping = lambda s: 0.02 if s < 0.3 else -0.35  # noqa: E731
    cases = ((dragged, False), (lambda s: 0.27, True), (lambda s: 0.0, True), (slipping, True))
    for speed_at, checked in cases:
        watch = SurfaceWatch(SurfaceConfig())
        _full_step(watch, lambda s: 0.0)
        _full_step(watch, speed_at)
        watch.start_step()
        found = _first_candidate(watch, (watch.surface_speed_mps or 0.0) + 0.5)
        assert (found is not None) == checked
