"""HeadingKeeper on synthetic states: the pelvis back to its heading, the swing foot aimed."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitlib.control.heading import HeadingConfig, HeadingKeeper, wrap_angle, yaw_of
from gaitlib.side import Side

UP = {Side.LEFT: 1.0, Side.RIGHT: 1.0}


def _level_q(yaw_rad: float = 0.0) -> np.ndarray:
    q = np.zeros(21)
    q[5], q[6] = np.sin(yaw_rad / 2), np.cos(yaw_rad / 2)  # base quaternion x y z w
    return q


def test_the_swing_foot_is_aimed_by_its_own_heading_less_its_hip_yaw_tracking_error():
    """A swing sole 0.1 rad off the heading with its hip yaw on target turns the swing hip-yaw
    target by 0.1 rad (in full at s = 1, not at s = 0); the same error explained by the hip-yaw
    joint lagging its target changes nothing; a pelvis on its heading leaves the stance hip
    yaw alone."""
    keeper = HeadingKeeper(HeadingConfig(), UP)
    keeper.reset(0.0)
    out = SimpleNamespace(swing_heading_rad=0.1, y=np.zeros(9))
    for s, share in ((0.0, 0.0), (1.0, 1.0)):
        c = keeper.correct(_level_q(), s, 0.0, 0.0, 0.0, out, Side.RIGHT)
        assert c.stance_yaw_rad == 0.0
        assert c.swing_yaw_rad == pytest.approx(0.1 * share)
    out.y[3] = 0.1  # the joint is 0.1 rad past its target: that is the error
    assert keeper.correct(_level_q(), 1.0, 0.0, 0.0, 0.0, out, Side.RIGHT).swing_yaw_rad == (
        pytest.approx(0.0, abs=1e-12)
    )


def test_a_turned_pelvis_is_turned_back_within_the_error_bound():
    """The stance hip-yaw target moves by gain × the pelvis yaw error; an error past
    max_error_rad is clipped; the gait's own yaw sway is not an error."""
    keeper = HeadingKeeper(HeadingConfig(gain=0.5), UP)
    keeper.reset(0.0)
    out = SimpleNamespace(swing_heading_rad=0.0, y=np.zeros(9))
    c = keeper.correct(_level_q(0.2), 0.5, 0.0, 0.0, 0.0, out, Side.LEFT)
    assert c.error_rad == pytest.approx(0.2) and c.stance_yaw_rad == pytest.approx(0.1)
    assert keeper.correct(_level_q(1.0), 0.5, 0.0, 0.0, 0.0, out, Side.LEFT).error_rad == 0.3
    assert keeper.correct(_level_q(0.2), 0.5, 0.0, 0.2, 0.0, out, Side.LEFT).error_rad == (
        pytest.approx(0.0, abs=1e-12)
    )


def test_no_correction_at_zero_gain_and_angles_wrap():
    keeper = HeadingKeeper(HeadingConfig(gain=0.0), UP)
    out = SimpleNamespace(swing_heading_rad=0.0, y=np.zeros(9))
    assert keeper.correct(_level_q(0.2), 0.5, 0.0, 0.0, 0.0, out, Side.LEFT) is None
    assert wrap_angle(np.pi + 0.1) == pytest.approx(-np.pi + 0.1)
    assert yaw_of(_level_q(0.7)) == pytest.approx(0.7)
