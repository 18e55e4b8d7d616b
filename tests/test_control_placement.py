"""The sagittal foothold law of the walking controller against the linear ALIP it stands on.

The law (``gaitlib.control.placement.sagittal_offset``) is a closed form; here the same
constant-height pendulum is propagated numerically (a matrix exponential) through the rest of
this step and the whole next one, from a perturbed state and with the foothold the law chose,
and the momentum at the end of the next step is compared with what the law promises.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import expm

from gaitlib.control.placement import GRAVITY_MPS2, sagittal_offset

MASS_KG, HEIGHT_M, STEP_S, HALF_STEP_M = 32.0, 0.85, 0.4, 0.12
ELL = math.sqrt(GRAVITY_MPS2 / HEIGHT_M)
A = np.array([[0.0, 1.0 / (MASS_KG * HEIGHT_M)], [MASS_KG * GRAVITY_MPS2, 0.0]])  # (x, L)
# The symmetric period-one orbit: x from -a to +a, L back to its start value, step 2a.
L0 = (
    MASS_KG * HEIGHT_M * ELL * HALF_STEP_M * (1 + math.cosh(ELL * STEP_S)) / math.sinh(ELL * STEP_S)
)


def _flow(state: np.ndarray, t: float) -> np.ndarray:
    return expm(A * t) @ state


def _nominal(s: float) -> np.ndarray:
    return _flow(np.array([-HALF_STEP_M, L0]), s * STEP_S)


def _sample(x: float, L: float):
    return SimpleNamespace(
        theta_sagittal_rad=math.atan2(x, HEIGHT_M),
        L_sagittal=L,
        r_sagittal_m=math.hypot(x, HEIGHT_M),
    )


DOMAIN = SimpleNamespace(
    sagittal=SimpleNamespace(mass_kg=MASS_KG),
    mean_height_m=HEIGHT_M,
    nominal=lambda s: _sample(*_nominal(s)),
)


def _reduced(x: float, L: float):
    sample = _sample(x, L)
    return SimpleNamespace(
        sagittal=SimpleNamespace(theta_rad=sample.theta_sagittal_rad, L=L, r_m=sample.r_sagittal_m)
    )


def _end_of_next_step(s, dx, dL, dv, landing, told=None, gain=1.0) -> float:
    """L about the next foothold at the end of the next step, propagated numerically, with
    the foothold the law chose when told the landing surface moves ``told`` faster (default:
    the truth, ``landing``)."""
    x, L = _nominal(s) + np.array([dx, dL])
    told = landing if told is None else told
    offset = sagittal_offset(DOMAIN, _reduced(x, L), s, STEP_S, dv, None, told, gain)
    x_end, L_end = _flow(np.array([x, L]), STEP_S * (1 - s))
    foothold = 2 * HALF_STEP_M + offset
    # about the new contact, relative to its velocity: the belt moves `landing` faster
    after = np.array([x_end - foothold, L_end - MASS_KG * HEIGHT_M * landing])
    return float(_flow(after, STEP_S)[1])


def test_the_unperturbed_orbit_keeps_its_foothold():
    x, L = _nominal(0.3)
    assert abs(sagittal_offset(DOMAIN, _reduced(x, L), 0.3, STEP_S, 0.0)) < 1e-12


@pytest.mark.parametrize(
    ("s", "dx", "dL", "dv", "landing"),
    [
        (0.3, 0.0, -8.0, 0.0, 0.0),  # slow: a shorter step brings L back
        (0.6, 0.02, 5.0, 0.5, 0.0),  # and a commanded speed 0.5 m/s above the gait's
        (0.1, -0.05, -20.0, 0.0, 1.2),  # a boarding step onto a 1.2 m/s walkway
        (0.5, 0.0, 0.0, 0.2, 0.8),
    ],
)
def test_the_next_step_ends_with_the_gait_momentum_plus_m_H_dv(s, dx, dL, dv, landing):
    """Resimulated, L about the new (moving) foothold at the end of the next step is the
    gait's plus m H δv, as the law promises; a law blind to the belt's speed misses it by
    cosh(ℓT) m H v_land (about 70 kg·m²/s onto a 1.2 m/s walkway)."""
    target = L0 + MASS_KG * HEIGHT_M * dv
    assert _end_of_next_step(s, dx, dL, dv, landing) == pytest.approx(target, abs=1e-6)
    blind = _end_of_next_step(s, dx, dL, dv, landing, told=0.0) - target
    expected = -math.cosh(ELL * STEP_S) * MASS_KG * HEIGHT_M * landing
    assert blind == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("gain", [0.5, 0.8])
def test_a_feedback_gain_below_one_leaves_that_share_of_the_deviation_and_none_of_the_command(
    gain,
):
    """The gain scales the correction of the measured deviation only: a perturbed robot ends
    the next step with (1 − gain) of the miss a law without feedback would leave, while the
    commanded speed change and a walkway's landing speed are still met exactly."""
    s, dv, landing = 0.4, 0.3, 0.8
    target = L0 + MASS_KG * HEIGHT_M * dv
    assert _end_of_next_step(s, 0.0, 0.0, dv, landing, gain=gain) == pytest.approx(target, abs=1e-6)
    dx, dL = 0.03, -10.0
    open_loop = _end_of_next_step(s, dx, dL, dv, landing, gain=0.0) - target
    miss = _end_of_next_step(s, dx, dL, dv, landing, gain=gain) - target
    assert abs(open_loop) > 10.0
    assert miss == pytest.approx((1.0 - gain) * open_loop, abs=1e-6)
