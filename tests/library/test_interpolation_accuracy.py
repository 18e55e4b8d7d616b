"""Interpolating between optimized gaits approximates the gait optimized at that point.

Uses the shipped ``library/paper.h5``: the 4° gait is left out, re-created from the 0° and 8°
gaits by linear interpolation in incline, and compared with the 4° gait the optimizer found.
Error measures: the largest difference of Bézier coefficients per output (the quantity a
controller tracks), in [rad] or [m]; the largest difference of the sampled joint angles [rad].
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlib.library import GaitLibrary
from gaitlib.library.interpolated import gait_at

LIBRARY = Path(__file__).resolve().parents[2] / "library" / "paper.h5"
# Measured on the shipped library: 4.3e-3 (coefficients) and 3.7e-3 rad (joints); the bounds
# leave a factor of two to five.
ALPHA_BOUND = 0.01
JOINT_BOUND_RAD = 0.02


@pytest.mark.skipif(not LIBRARY.is_file(), reason="the shipped library/paper.h5 is missing")
def test_halfway_interpolation_between_0_and_8_degrees_is_close_to_the_4_degree_gait():
    """Blend of the 0° and 8° gaits at 4° vs the optimized 4° gait: small coefficient error."""
    library = GaitLibrary.open(LIBRARY)
    by_incline = {
        round(g.incline_deg): g for g in library.gaits.values() if g.speed_mps == pytest.approx(0.5)
    }
    blended = gait_at([by_incline[0], by_incline[8]], 4.0, 0.5)
    assert sorted(blended.weights) == pytest.approx([0.5, 0.5])
    solved = by_incline[4]
    alpha_error = max(
        float(np.abs(b.alpha - s.alpha).max())
        for b, s in zip(blended.domains, solved.domains, strict=True)
    )
    joint_error = max(
        float(np.abs(b.q[:, 7:] - s.q[:, 7:]).max())
        for b, s in zip(blended.domains, solved.domains, strict=True)
    )
    print(f"halfway interpolation error: alpha {alpha_error:.2e}, joints {joint_error:.2e} rad")
    assert alpha_error < ALPHA_BOUND
    assert joint_error < JOINT_BOUND_RAD
