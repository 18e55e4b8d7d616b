"""The sagittal foothold law of the walking controller against the linear ALIP it stands on.

The law (``gaitlib.control.placement.sagittal_offset``) is a closed form; here the same
constant-height pendulum is propagated numerically (a matrix exponential) through the rest of
this step and the whole next one, from a perturbed state and with the foothold the law chose,
and the momentum at the end of the next step is compared with what the law promises.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import expm

from gaitlib.control.gaits import Landing
from gaitlib.control.placement import sagittal_offset
from gaitlib.units import GRAVITY_MPS2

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
        theta_sagittal_rad=sample.theta_sagittal_rad, L_sagittal=L, r_sagittal_m=sample.r_sagittal_m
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


# A landing uphill, as on the 20° gait at 1.5 m/s: the new foothold 0.21 m above the stance
# foot, the CoM 0.9 m above it and rising at 0.58 m/s at touchdown; its forward speed is the
# nominal orbit's at the end of the step (L = m (z v_h − x v_z)).
_X_END, _L_END = _nominal(1.0)
LANDING = Landing(
    height_m=0.9,
    vz_mps=0.58,
    vh_mps=(_L_END + MASS_KG * 0.58 * _X_END) / (MASS_KG * 0.9),
    rise_m=0.21,
)
UPHILL = SimpleNamespace(**vars(DOMAIN), landing=LANDING)


def _next_step_end_uphill(x, L, offset, slope) -> float:
    """L at the end of the next step after a touchdown on the slope from (x, L) at the end of
    this one, resimulated: the CoM height and vertical speed are held at the landing's (the
    com_height output holds them), L about the new foothold follows from the cross product,
    and the next step is the pendulum."""
    z, vz = LANDING.height_m, LANDING.vz_mps
    vh = (L + MASS_KG * vz * x) / (MASS_KG * z)  # L = m (z v_h − x v_z)
    step = np.array([2 * HALF_STEP_M + offset, 0.0, LANDING.rise_m + slope * offset])
    L_plus = L + MASS_KG * np.cross(-step, np.array([vh, 0.0, vz]))[1]
    return float(_flow(np.array([x - step[0], L_plus]), STEP_S)[1])


def _uphill_miss(scale: float, slope: float, impact: float | None) -> float:
    """End-of-next-step L minus the unperturbed touchdown's plus m H δv, for a deviation at
    touchdown (s = 1) of ``scale`` × (3 cm, 10 kg·m²/s) and δv = scale × 0.2 m/s."""
    x_n, L_n = _nominal(1.0)
    reference = _next_step_end_uphill(x_n, L_n, 0.0, slope)
    x, L, dv = x_n + 0.03 * scale, L_n + 10.0 * scale, 0.2 * scale
    offset = sagittal_offset(UPHILL, _reduced(x, L), 1.0, STEP_S, dv, None, 0.0, 1.0, impact)
    return _next_step_end_uphill(x, L, offset, slope) - reference - MASS_KG * HEIGHT_M * dv


def test_the_impact_aware_law_meets_its_target_after_an_uphill_touchdown():
    """The law's foothold brings the next step's end L to the unperturbed touchdown's plus
    m H δv, exactly with the foothold's height held, and to second order when the foothold
    moves up the 20° slope with the offset (the impact is then bilinear in offset and speed:
    half the deviation, a quarter of the miss). The law that carries L over the impact
    unchanged misses to first order (half the deviation, half the miss): about a quarter of
    the 10 kg·m²/s excess is lost in the impact, it asks for too long a step, and the next step
    ends short."""
    assert abs(_uphill_miss(1.0, 0.0, 0.0)) < 1e-6
    uphill = math.tan(math.radians(20.0))
    aware = [_uphill_miss(scale, uphill, uphill) for scale in (1.0, 0.5)]
    textbook = [_uphill_miss(scale, uphill, None) for scale in (1.0, 0.5)]
    assert aware[1] == pytest.approx(aware[0] / 4, rel=0.05)
    assert textbook[0] < -3.0
    assert 0.4 < textbook[1] / textbook[0] < 0.6  # first order (its own bilinear part aside)
    assert abs(aware[0]) < abs(textbook[0]) / 3


def test_on_flat_ground_the_impact_aware_law_is_the_textbook_one():
    """No rise and no vertical speed at touchdown: both laws give the same foothold."""
    flat = SimpleNamespace(
        **vars(DOMAIN), landing=Landing(height_m=0.85, vz_mps=0.0, vh_mps=1.0, rise_m=0.0)
    )
    x, L = _nominal(0.4) + np.array([0.02, -7.0])
    aware = sagittal_offset(flat, _reduced(x, L), 0.4, STEP_S, 0.3, None, 0.5, 1.0, 0.0)
    textbook = sagittal_offset(flat, _reduced(x, L), 0.4, STEP_S, 0.3, None, 0.5, 1.0, None)
    assert aware == pytest.approx(textbook, abs=1e-12)


def test_the_landing_is_the_gaits_end_of_step_by_its_outputs_and_finite_differences():
    """The shipped 20° gait at 1.5 m/s: the landing's CoM height and foot rise are the stored
    com_height and swing_foot_z outputs at the end of the step, taken from the feet's sagittal
    ALIP pivots (the CoM height less the pivot's height above the sole midpoint; the rise the
    same with both feet on the slope, to 2 mm), and its CoM velocity is the finite difference
    of the CoM over the last two samples (positions only)."""
    import pinocchio as pin

    from gaitlib.control.config import WalkingConfig
    from gaitlib.control.gaits import ControlGait
    from gaitlib.library import GaitLibrary
    from gaitlib.model.cassie import load_cassie
    from gaitlib.model.pivot import alip_pivot

    robot = load_cassie()
    library = GaitLibrary.open(Path(__file__).resolve().parents[2] / "library" / "walking.h5")
    record = next(g for g in library if g.incline_deg == 20.0 and g.speed_mps == 1.5)
    gait = ControlGait.from_gait(record, record.gait_id, robot, WalkingConfig().ankle.mpc)
    model, data = robot.pinocchio, robot.pinocchio.createData()
    for domain in record.domains:
        landing = gait.domains[domain.stance].landing
        outputs = np.asarray(domain.extras["outputs"])
        q, t = np.asarray(domain.q), np.asarray(domain.t)
        pin.framesForwardKinematics(model, data, q[-1])
        sole = data.oMf[model.getFrameId(domain.contact_frame)].translation
        above = alip_pivot(robot, domain.contact_frame).world_of(model, data)[2] - sole[2]
        assert 0.04 < above < 0.06
        assert landing.height_m == pytest.approx(outputs[-1, 4] - above, abs=1e-6)
        assert landing.rise_m == pytest.approx(outputs[-1, 7], abs=2e-3)
        com = [pin.centerOfMass(model, data, q[k]).copy() for k in (-2, -1)]
        velocity = (com[1] - com[0]) / (t[-1] - t[-2])
        assert landing.vh_mps == pytest.approx(velocity[0], abs=0.05)
        assert landing.vz_mps == pytest.approx(velocity[2], abs=0.05)
        assert landing.vz_mps > 0.4  # the CoM rises with the slope at touchdown
