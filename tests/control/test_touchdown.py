"""TouchdownDetector on synthetic outputs: each way a step ends, and each way it does not."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitlib.control.touchdown import TouchdownConfig, TouchdownDetector

T = 0.4


def _outputs(height_m: float, swing_z_rate_mps: float, swing_x_m: float = 0.5):
    y = np.zeros(9)
    y[5] = swing_x_m
    dy = np.zeros(9)
    dy[7] = swing_z_rate_mps
    return SimpleNamespace(y=y, dy=dy, swing_sole_low_m=height_m, stance_sole_low_m=0.0)


@pytest.fixture
def detector():
    return TouchdownDetector(TouchdownConfig())


def test_a_loaded_swing_knee_spring_is_a_touchdown_whatever_the_foot_height_says(detector):
    """3 cm of swing-foot 'height' (a lagging incline estimate) does not hide a touchdown once
    the knee spring carries load; an unloaded spring there is no touchdown."""
    assert detector.landed(_outputs(0.03, 0.0), 0.8, -0.05, 0.0, T)
    assert not detector.landed(_outputs(0.03, -0.3), 0.8, -0.002, 0.0, T)


def test_a_swing_foot_at_the_ground_and_descending_is_a_touchdown(detector):
    assert detector.landed(_outputs(0.005, -0.2), 0.9, 0.0, 0.0, T)
    assert not detector.landed(_outputs(0.005, +0.2), 0.9, 0.0, 0.0, T)  # rising: not yet


def test_no_touchdown_is_accepted_before_the_earliest_phase(detector):
    """A loaded spring and a foot on the ground at s = 0.5 (< min_phase) do not end the step."""
    assert not detector.landed(_outputs(0.0, -0.5), 0.5, -0.1, 0.0, T)


def test_a_late_swing_foot_that_stopped_near_the_ground_is_a_touchdown(detector):
    """Past s = 1 the height target keeps descending; a foot within reach of the ground that
    no longer descends stands on it. Before s = 1, or far above the ground, or still
    descending, it is not a touchdown; at max_phase the step ends regardless (forced)."""
    assert detector.landed(_outputs(0.03, 0.0), 1.05, 0.0, 0.0, T)
    assert not detector.landed(_outputs(0.03, 0.0), 0.95, 0.0, 0.0, T)
    assert not detector.landed(_outputs(0.3, 0.0), 1.05, 0.0, 0.0, T)
    assert not detector.landed(_outputs(0.03, -0.3), 1.05, 0.0, 0.0, T)
    max_phase = detector.config.max_phase
    assert detector.landed(_outputs(0.3, 0.0), max_phase, 0.0, 0.0, T)
    assert detector.forced(max_phase) and not detector.forced(1.05)


def test_the_expected_ground_rises_with_the_estimated_incline(detector):
    """A foot 0.5 m ahead and 8.8 cm above the stance sole is on a 10° slope's ground: a
    touchdown on the 10° estimate, not on a flat one."""
    rise = 0.5 * np.tan(np.radians(10.0))
    out = _outputs(rise + 0.005, -0.2)
    assert detector.landed(out, 0.9, 0.0, 10.0, T)
    assert not detector.landed(out, 0.9, 0.0, 0.0, T)
