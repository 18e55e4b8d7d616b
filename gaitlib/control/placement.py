"""Foothold corrections of the swing foot: lateral (lookup table) and sagittal (ALIP).

Both move the swing-foot targets of the current step by an offset that is blended in with a
smoothstep ``w(s) = 3s² − 2s³`` (zero offset, rate and acceleration at s = 0, the full offset at
s = 1), so the targets stay smooth:

* **lateral** (output 6, swing_foot_y): the paper's foot placement. The gait's lateral
  :class:`~gaitlib.alip.FootPlacementTable` gives the foothold ``y_des(t_left, θ_lat, L_lat)``
  that brings the lateral momentum at the end of the next step to its nominal value.
* **sagittal** (output 5, swing_foot_x): added here so that the robot can walk at a speed other
  than the gait's (the paper's hardware walked its 0.5 m/s gaits at up to 2.2 m/s). The
  constant-height ALIP (H = the gait's mean r_c, ℓ = √(g/H)), linearized about the gait,
  predicts the deviation of the CoM and of L_y at the end of the step from the measured
  deviation now; the foothold offset makes the deviation of L_y at the end of the next step
  equal to ``m H (v_cmd − v_gait)``:

      δP = δx_end + (cosh(ℓT) (δL_end − m H v_land) − m H δv) / (m H ℓ sinh(ℓT))

  where ``v_land`` is how much faster the surface the foot lands on moves than the stance
  foot's (0 except in a boarding step onto a walkway): L about the new contact is taken
  relative to its velocity, so landing on a belt moving v_land faster lowers it by m H v_land.
  ``PlacementConfig.sagittal_gain`` scales the feedback on the measured deviation (δx_end and the
  δL_end of the state) only; the v_land and δv terms are feedforward.

  The formula above carries δL over the impact unchanged, which holds on flat ground. With
  ``impact_aware`` the law linearizes the impact instead, about the gait's landing
  (:class:`~gaitlib.control.gaits.Landing`): the ``com_height`` output holds the CoM height z
  and its vertical speed v_z at their nominal values, so a deviation of L is one of the
  forward speed, δv_h = (δL + m v_z δx)/(m z), and L about the new foothold (P_h, P_z) is
  L − m (P_z v_h − P_h v_z). The foothold also moves up the estimated slope σ with the offset.
  So δL⁺ = a δL_end + b δx_end + k δP with a = 1 − P_z/z, b = −m v_z P_z/z and
  k = m (v_z − σ v_h), and the law becomes

      δP = ((mHℓ S + C b) δx_end + C a δL_end − m H (C v_land + δv)) / (mHℓ S − C k)

  (S, C = sinh, cosh of ℓT). On flat ground P_z = 0 and v_z ≈ 0: the two laws agree; uphill
  part of a faster end of step is lost in the impact, which the first law ignores.

Footholds are recomputed until ``freeze_phase`` and then held, low-passed with ``filter_s``
and bounded: ±``max_sagittal_offset_m`` sagittally, widened on one side or both by
:meth:`FootholdPlanner.widen_sagittal` (a surface change, a boarding step, an overspeed step).
Why these values and this law: ``docs/decisions/0012-footholds.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from gaitlib.control import settings as st
from gaitlib.control.gaits import ControlDomain, NominalSample
from gaitlib.errors import ConfigError
from gaitlib.model.outputs import Output
from gaitlib.units import CONTROL_PERIOD_S, GRAVITY_MPS2

__all__ = ["FootholdPlanner", "PlacementConfig", "sagittal_offset", "smoothstep"]

_X, _Y, _Z = Output.SWING_FOOT_X, Output.SWING_FOOT_Y, Output.SWING_FOOT_Z


def _check_range(name: str, value: object) -> tuple[float, float]:
    try:
        low, high = (float(x) for x in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ConfigError(name, value, "(min, max) with 0 <= min < max [m]") from None
    if not (math.isfinite(high) and 0.0 <= low < high):
        raise ConfigError(name, value, "(min, max) with 0 <= min < max [m]")
    return low, high


@dataclass(frozen=True)
class PlacementConfig:
    """Settings of :class:`FootholdPlanner` and of the swing-height target."""

    SECTION: ClassVar[str] = "placement"

    lateral: bool = st.flag(True, "move swing_foot_y to the foot-placement table's foothold")
    lateral_range_m: tuple[float, float] = st.custom(
        (0.05, 0.6),
        "allowed size of swing_foot_y at touchdown (min, max) [m]",
        _check_range,
        "0 <= min < max",
    )
    sagittal_gain: float = st.number(
        1.0, "gain on the feedback part of the sagittal foothold law (0: off) [-]", low=0.0
    )
    impact_aware: bool = st.flag(
        True, "the sagittal law linearizes the impact about the gait's landing"
    )
    max_sagittal_offset_m: float = st.number(
        0.45, "bound on the sagittal foothold correction [m]", low=0.0
    )
    surface_change_offset_m: float = st.number(
        0.7, "the bound, widened on one side after a surface change [m]", low=0.0
    )
    freeze_phase: float = st.number(
        0.8, "footholds are held from this phase on [-]", low=0.0, high=1.0, low_open=True
    )
    filter_s: float = st.number(
        0.02, "time constant of the footholds' low-pass filter [s]", low=0.0, low_open=True
    )
    terrain_height_correction: bool = st.flag(
        True, "move the swing_foot_z target from the gait's slope onto the estimated one"
    )

    def __post_init__(self) -> None:
        st.validate(self)


def smoothstep(s: float) -> tuple[float, float, float]:
    """w, dw/ds, d²w/ds² of 3s² − 2s³ on [0, 1] (held at the ends)."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return 3 * s * s - 2 * s**3, 6 * s - 6 * s * s, 6 - 12 * s


class FootholdPlanner:
    """Foothold offsets of one step (reset at every step start)."""

    def __init__(self, config: PlacementConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """A new step: no offsets, the usual sagittal bound, no landing speed or floor."""
        self.offset_x_m = self.offset_y_m = 0.0
        self.lateral_foothold_m = 0.0
        bound = self.config.max_sagittal_offset_m
        self.sagittal_range_m = (-bound, bound)  # allowed sagittal offsets this step [m]
        self.landing_speed_mps = 0.0  # landing surface speed − stance surface speed [m/s]
        self.sagittal_floor_m: float | None = None  # least sagittal offset (belt edge) [m]

    def widen_sagittal(self, *, shorter: bool, longer: bool) -> None:
        """Allow this step's sagittal offset to reach ``surface_change_offset_m`` towards a
        shorter step (negative offsets), a longer one (positive), or both."""
        low, high = self.sagittal_range_m
        wide = self.config.surface_change_offset_m
        self.sagittal_range_m = (
            min(low, -wide) if shorter else low,
            max(high, wide) if longer else high,
        )

    def update(
        self,
        domain: ControlDomain,
        reduced,
        s: float,
        T: float,
        y_end_m: float,
        speed_error_mps: float,
        nominal: NominalSample | None = None,
        slope: float = 0.0,
    ) -> bool:
        """Update the offsets (before ``freeze_phase``) and :attr:`lateral_foothold_m`.

        Returns whether the lateral table's query failed (the foothold then stays the gait's).

        Args:
            domain: The current stance domain.
            reduced: Measured ALIP state (:class:`~gaitlib.alip.WorldPlanes`).
            s: Phase [-].
            T: Step duration [s].
            y_end_m: The current step's swing_foot_y target at s = 1 [m].
            speed_error_mps: Commanded minus gait speed [m/s].
            nominal: ``domain.nominal(s)`` if the caller has it already.
            slope: tan of the estimated incline (the impact-aware law's σ).
        """
        cfg = self.config
        a = CONTROL_PERIOD_S / (CONTROL_PERIOD_S + cfg.filter_s)
        update = s < cfg.freeze_phase
        failed = False
        if cfg.lateral:
            if update:
                try:
                    y_des = domain.placement.query(
                        T * (1.0 - s), reduced.theta_lateral_rad, reduced.L_lateral
                    )
                except Exception:  # a broken table must not stop the tick
                    y_des = y_end_m
                    failed = True
                low, high = cfg.lateral_range_m
                y_des = math.copysign(min(max(abs(y_des), low), high), y_end_m)
                offset = y_des - y_end_m
                self.offset_y_m += a * (
                    (offset if math.isfinite(offset) else 0.0) - self.offset_y_m
                )
            self.lateral_foothold_m = y_end_m + self.offset_y_m
        if cfg.sagittal_gain > 0 and update:
            offset = sagittal_offset(
                domain,
                reduced,
                s,
                T,
                speed_error_mps,
                nominal,
                self.landing_speed_mps,
                cfg.sagittal_gain,
                slope if cfg.impact_aware else None,
            )
            low, high = self.sagittal_range_m
            offset = min(max(offset, low), high) if math.isfinite(offset) else 0.0
            if self.sagittal_floor_m is not None:
                offset = max(offset, self.sagittal_floor_m)
            self.offset_x_m += a * (offset - self.offset_x_m)
        return failed

    def add_to(
        self, targets: tuple[np.ndarray, np.ndarray, np.ndarray], s: float, T: float, slope: float
    ) -> None:
        """Add the offsets, blended in by ``smoothstep(s)``, to the targets (in place): the
        lateral one to swing_foot_y, the sagittal one to swing_foot_x and, × ``slope``, to
        swing_foot_z (so that the foot still lands on the slope)."""
        cfg = self.config
        yd, dyd, ddyd = targets
        w, dw, ddw = smoothstep(s)
        if cfg.lateral:
            yd[_Y] += self.offset_y_m * w
            dyd[_Y] += self.offset_y_m * dw / T
            ddyd[_Y] += self.offset_y_m * ddw / T**2
        if cfg.sagittal_gain > 0:
            for row, scale in ((_X, 1.0), (_Z, slope)):
                yd[row] += scale * self.offset_x_m * w
                dyd[row] += scale * self.offset_x_m * dw / T
                ddyd[row] += scale * self.offset_x_m * ddw / T**2

    def x_shift(self, s: float, T: float) -> tuple[float, float]:
        """What :meth:`add_to` adds to the swing_foot_x target and to its rate at phase s."""
        if self.config.sagittal_gain <= 0:
            return 0.0, 0.0
        w, dw, _ = smoothstep(s)
        return self.offset_x_m * w, self.offset_x_m * dw / T


def sagittal_offset(
    domain: ControlDomain,
    reduced,
    s: float,
    T: float,
    dv: float,
    sample: NominalSample | None = None,
    landing_speed_mps: float = 0.0,
    gain: float = 1.0,
    slope: float | None = None,
) -> float:
    """ALIP one-step-ahead correction of swing_foot_x [m] (module docstring); ``dv`` is the
    commanded minus the gait's speed and ``landing_speed_mps`` the landing surface's speed
    relative to the stance foot's [m/s]. ``gain`` scales the feedback on the measured
    deviation only; the terms for ``dv`` and ``landing_speed_mps`` are feedforward. With
    ``slope`` (tan of the estimated incline) and a domain that has a ``landing``, the impact is
    linearized about it; with ``slope=None`` L is carried over the impact unchanged."""
    m = domain.sagittal.mass_kg
    sample = sample if sample is not None else domain.nominal(s)
    theta_n, L_n, r_n = sample.theta_sagittal_rad, sample.L_sagittal, sample.r_sagittal_m
    H = domain.mean_height_m
    ell = math.sqrt(GRAVITY_MPS2 / H)
    dx = reduced.r_sagittal_m * math.sin(reduced.theta_sagittal_rad) - float(r_n) * math.sin(
        float(theta_n)
    )
    dL = reduced.L_sagittal - float(L_n)
    t_left = T * (1.0 - s)
    c, sh = math.cosh(ell * t_left), math.sinh(ell * t_left)
    dx_end = c * dx + sh / (m * H * ell) * dL
    dL_end = m * H * ell * sh * dx + c * dL
    C, S = math.cosh(ell * T), math.sinh(ell * T)
    pendulum = m * H * ell * S  # ∂(L at the end of the next step)/∂(CoM offset at its start)
    a, b, k = 1.0, 0.0, 0.0  # δL⁺ = a δL_end + b δx_end + k δP
    landing = getattr(domain, "landing", None)
    if slope is not None and landing is not None:
        z, vz = landing.height_m, landing.vz_mps
        a = 1.0 - landing.rise_m / z
        b = -m * vz * landing.rise_m / z
        k = m * (vz - slope * landing.vh_mps)
    denominator = pendulum - C * k
    feedback = ((pendulum + C * b) * dx_end + C * a * dL_end) / denominator
    feedforward = -m * H * (C * landing_speed_mps + dv) / denominator
    return gain * feedback + feedforward
