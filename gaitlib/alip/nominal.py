"""Nominal step of a gait in ALIP coordinates, and a synthetic Cassie-like generator.

A :class:`NominalStep` holds, for one plane and one step, the samples over the phase
s ∈ [0, 1] of θ*_c(s), L*(s), r*_c(s), ṙ*_c(s) and u*(s) that the foot-placement law and the
ankle-torque MPC track. Optimized gaits will be converted to the same object; until then
:func:`synthetic_gait` builds a plausible one from Cassie-sized numbers.

The synthetic gait is a point mass whose height above the stance contact follows
``z(s) = H + bump · sin²(π s)`` (it is highest at mid-step and has ż = 0 at touchdown, so the
impact loses no angular momentum). Its horizontal motion in each plane is then exact ALIP
motion; r*_c(s) = |ρ(s)| is fitted by a Bézier curve, and θ*_c, L* are re-integrated through
the variable-height ALIP with that curve, so that the nominal satisfies the model it is used
with. The step is symmetric about mid-step:

* sagittal: θ*(1 − s) = −θ*(s), L*(1 − s) = L*(s), step length 2 r*(1) sin θ*(1);
* lateral (left stance, CoM to the right of the foot): θ*(1 − s) = θ*(s),
  L*(1 − s) = −L*(s); the next (right-stance) step is the mirror image.
"""

from __future__ import annotations

import enum
import itertools
import math
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.dynamics import STANDARD_GRAVITY_MPS2
from gaitlib.alip.height import BezierHeight, check_positive
from gaitlib.alip.impact import impact_map
from gaitlib.alip.integration import Integrator, integrate
from gaitlib.bezier import evaluate as bezier_evaluate
from gaitlib.bezier import fit as bezier_fit
from gaitlib.errors import ConfigError

__all__ = ["NominalStep", "Plane", "SyntheticGait", "SyntheticGaitSpec", "synthetic_gait"]


class Plane(enum.Enum):
    """Plane of an ALIP model (axes in :mod:`gaitlib.alip.dynamics`)."""

    SAGITTAL = "sagittal"
    """Forward and up; L = L_y; the stance ankle torque acts here."""
    LATERAL = "lateral"
    """Left and up; L = −L_x; no ankle torque (Cassie)."""


@dataclass(frozen=True, eq=False)
class NominalStep:
    """Samples of one nominal step in one plane.

    Attributes:
        plane: Which plane the samples describe.
        s: Phases, shape (n,), strictly increasing from 0 to 1 [-].
        theta_rad: θ*_c(s) [rad].
        L: L*(s) about the stance contact [kg·m²/s].
        r_m: r*_c(s) [m].
        rdot_mps: ṙ*_c(s), the time rate [m/s].
        u_nm: Nominal ankle moment u*(s) [N·m] (zeros in the lateral plane).
        step_duration_s: Step duration T [s].
        mass_kg: Total mass m [kg].
        step_vector_m: Nominal stance→swing vector (P_h, P_z) at the end of the step [m].
        r_alpha_m: Bézier control points of r*_c(s) [m], or ``None`` to fit them from the
            samples (see :meth:`height_profile`).
        gravity_mps2: g [m/s²].
        sole_lever_nm: Optional λ*(s) [N·m]: the nominal ground moment about the sole midpoint
            minus u* (the lever of the ground force between the pivot on the toe axis and the
            sole, sagittal); the MPC then also bounds u + λ* (``docs/alip.md``).
    """

    plane: Plane
    s: NDArray[np.float64]
    theta_rad: NDArray[np.float64]
    L: NDArray[np.float64]
    r_m: NDArray[np.float64]
    rdot_mps: NDArray[np.float64]
    u_nm: NDArray[np.float64]
    step_duration_s: float
    mass_kg: float
    step_vector_m: tuple[float, float]
    r_alpha_m: NDArray[np.float64] | None = None
    gravity_mps2: float = STANDARD_GRAVITY_MPS2
    sole_lever_nm: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.plane, Plane):
            raise ConfigError("plane", self.plane, "a Plane member")
        s = _frozen_array("s", self.s)
        if s.ndim != 1 or s.size < 2:
            raise ConfigError("s.shape", s.shape, "(n,) with n >= 2 phases")
        if abs(s[0]) > 1e-12 or abs(s[-1] - 1.0) > 1e-12 or np.any(np.diff(s) <= 0.0):
            raise ConfigError("s", "…", "strictly increasing phases from 0 to 1")
        object.__setattr__(self, "s", s)
        for name in ("theta_rad", "L", "r_m", "rdot_mps", "u_nm"):
            values = _frozen_array(name, getattr(self, name))
            if values.shape != s.shape:
                raise ConfigError(f"{name}.shape", values.shape, f"{s.shape} to match s")
            object.__setattr__(self, name, values)
        if np.any(self.r_m <= 0.0):
            raise ConfigError("r_m", float(self.r_m.min()), "pendulum lengths > 0")
        check_positive("step_duration_s", self.step_duration_s)
        check_positive("mass_kg", self.mass_kg)
        check_positive("gravity_mps2", self.gravity_mps2)
        vector = tuple(float(x) for x in self.step_vector_m)
        if len(vector) != 2 or not all(math.isfinite(x) for x in vector):
            raise ConfigError("step_vector_m", self.step_vector_m, "a finite (P_h, P_z) pair [m]")
        object.__setattr__(self, "step_vector_m", vector)
        if self.r_alpha_m is not None:
            object.__setattr__(self, "r_alpha_m", _frozen_array("r_alpha_m", self.r_alpha_m))
        if self.sole_lever_nm is not None:
            lever = _frozen_array("sole_lever_nm", self.sole_lever_nm)
            if lever.shape != s.shape:
                raise ConfigError("sole_lever_nm.shape", lever.shape, f"{s.shape} to match s")
            object.__setattr__(self, "sole_lever_nm", lever)

    def height_profile(self, degree: int = 8) -> BezierHeight:
        """r*_c(s) as a Bézier curve: ``r_alpha_m`` if given, else a fit of degree ``degree``."""
        if self.r_alpha_m is not None:
            return BezierHeight(self.r_alpha_m, self.step_duration_s)
        alpha = bezier_fit(self.s, self.r_m, min(degree, self.s.size - 1))
        return BezierHeight(alpha, self.step_duration_s)

    @cached_property
    def height(self) -> BezierHeight:
        """The default :meth:`height_profile` (cached)."""
        return self.height_profile()

    def at(self, s: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Nominal values at phase(s) ``s`` by linear interpolation of the samples.

        Returns:
            ``(θ* [rad], L* [kg·m²/s], r* [m], ṙ* [m/s], u* [N·m])``.
        """
        phase = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
        return tuple(
            np.interp(phase, self.s, values)
            for values in (self.theta_rad, self.L, self.r_m, self.rdot_mps, self.u_nm)
        )

    def mirrored(self) -> NominalStep:
        """The same step with the other stance leg: θ, L, u, λ* and P_h change sign."""
        return replace(
            self,
            theta_rad=-self.theta_rad,
            L=-self.L,
            u_nm=-self.u_nm,
            sole_lever_nm=None if self.sole_lever_nm is None else -self.sole_lever_nm,
            step_vector_m=(-self.step_vector_m[0], self.step_vector_m[1]),
        )

    def next_step(self) -> NominalStep:
        """Nominal of the following step: the mirror image laterally, the same sagittally."""
        return self.mirrored() if self.plane is Plane.LATERAL else self

    def dynamics_defect(self, dt_s: float = 1e-3) -> tuple[float, float]:
        """How far the samples are from the variable-height ALIP (a self-check).

        Re-integrates the model with RK4 from the first sample, with :attr:`height` and the
        sampled u*, and compares.

        Returns:
            ``(max |Δθ| [rad], max |ΔL| [kg·m²/s])`` over the samples.
        """
        T = self.step_duration_s
        trajectory = integrate(
            float(self.theta_rad[0]),
            float(self.L[0]),
            0.0,
            T,
            height=self.height,
            mass_kg=self.mass_kg,
            dt_s=dt_s,
            method=Integrator.RK4,
            torque_nm=lambda t: np.interp(t / T, self.s, self.u_nm),
            gravity_mps2=self.gravity_mps2,
        )
        theta = np.interp(self.s * T, trajectory.t_s, trajectory.theta_rad)
        L = np.interp(self.s * T, trajectory.t_s, trajectory.L)
        return float(np.abs(theta - self.theta_rad).max()), float(np.abs(L - self.L).max())

    def impact_defect(self) -> tuple[float, float]:
        """Mismatch between the impact map of the end state and the next step's start.

        Returns:
            ``(θ⁺ − θ*_next(0) [rad], L⁺ − L*_next(0) [kg·m²/s])``; zero for a periodic gait.
        """
        after = impact_map(
            self.theta_rad[-1],
            self.L[-1],
            self.r_m[-1],
            self.rdot_mps[-1],
            self.step_vector_m,
            self.mass_kg,
        )
        following = self.next_step()
        return (
            float(after.theta_rad - following.theta_rad[0]),
            float(after.L - following.L[0]),
        )


@dataclass(frozen=True)
class SyntheticGaitSpec:
    """Cassie-sized numbers for :func:`synthetic_gait`.

    Attributes:
        mass_kg: Total mass [kg] (Cassie: about 32–33 kg).
        com_height_m: CoM height H above the stance contact at touchdown and liftoff [m].
        height_bump_m: Extra CoM height at mid-step [m], >= 0.
        speed_mps: Average forward speed, step length / T [m/s].
        step_width_m: Lateral distance between consecutive footholds [m], > 0.
        step_duration_s: Step duration T [s].
        n_samples: Number of phase samples, odd (mid-step is a sample), >= 11.
        bezier_degree: Degree of the Bézier curve of r*_c(s), even (symmetric), 2..16.
        gravity_mps2: g [m/s²].
    """

    mass_kg: float = 32.0
    com_height_m: float = 0.85
    height_bump_m: float = 0.02
    speed_mps: float = 0.5
    step_width_m: float = 0.25
    step_duration_s: float = 0.4
    n_samples: int = 201
    bezier_degree: int = 8
    gravity_mps2: float = STANDARD_GRAVITY_MPS2

    def __post_init__(self) -> None:
        for name in ("mass_kg", "com_height_m", "step_width_m", "step_duration_s"):
            check_positive(name, getattr(self, name))
        check_positive("gravity_mps2", self.gravity_mps2)
        if not (math.isfinite(self.height_bump_m) and 0.0 <= self.height_bump_m < 0.5):
            raise ConfigError("height_bump_m", self.height_bump_m, "a number in [0, 0.5) m")
        if not (math.isfinite(self.speed_mps) and abs(self.speed_mps) <= 3.0):
            raise ConfigError("speed_mps", self.speed_mps, "a number in [-3, 3] m/s")
        if not (isinstance(self.n_samples, int) and self.n_samples >= 11 and self.n_samples % 2):
            raise ConfigError("n_samples", self.n_samples, "an odd integer >= 11")
        degree = self.bezier_degree
        if not (isinstance(degree, int) and 2 <= degree <= 16 and degree % 2 == 0):
            raise ConfigError("bezier_degree", degree, "an even integer in [2, 16]")


@dataclass(frozen=True, eq=False)
class SyntheticGait:
    """A synthetic nominal step in both planes (left stance; mirror for the right).

    Attributes:
        spec: The numbers it was built from.
        sagittal: Sagittal nominal step (u* = 0).
        lateral: Lateral nominal step of a left-stance step.
    """

    spec: SyntheticGaitSpec
    sagittal: NominalStep
    lateral: NominalStep = field(repr=False)


@lru_cache(maxsize=8)
def synthetic_gait(spec: SyntheticGaitSpec = SyntheticGaitSpec()) -> SyntheticGait:
    """Build a plausible Cassie nominal step in ALIP coordinates (cached per spec).

    Args:
        spec: Mass, heights, speed, step width, timing and sampling.

    Returns:
        The sagittal and lateral nominal steps; both satisfy the variable-height ALIP with
        their own Bézier r*_c(s) (see :meth:`NominalStep.dynamics_defect`).
    """
    T = spec.step_duration_s
    n_half = (spec.n_samples - 1) // 2
    substeps = 4
    t_half = np.linspace(0.5 * T, T, n_half * substeps + 1)
    unit_L, unit_x = _prescribed_height_fundamental(spec, t_half)  # (2, n) each: x, L
    # Both problems are linear in the mid-step state: scale the unit solutions.
    L_mid = spec.speed_mps * T / (2.0 * unit_L[0, -1])  # x(T) − x(0) = 2 x(T) = v T
    y_mid = -0.5 * spec.step_width_m / unit_x[0, -1]  # left stance: CoM right of the foot
    sagittal = _nominal_in_plane(spec, Plane.SAGITTAL, t_half, L_mid * unit_L, L_mid, n_half)
    lateral = _nominal_in_plane(spec, Plane.LATERAL, t_half, y_mid * unit_x, y_mid, n_half)
    return SyntheticGait(spec=spec, sagittal=sagittal, lateral=lateral)


def _com_height(spec: SyntheticGaitSpec, t_s: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """CoM height z(t) = H + bump sin²(π t / T) [m] and its rate ż(t) [m/s]."""
    phase = t_s / spec.step_duration_s
    z = spec.com_height_m + spec.height_bump_m * np.sin(np.pi * phase) ** 2
    z_dot = spec.height_bump_m * np.pi * np.sin(2.0 * np.pi * phase) / spec.step_duration_s
    return z, z_dot


def _prescribed_height_fundamental(
    spec: SyntheticGaitSpec, times: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Point mass at prescribed height: solutions from (x, L) = (0, 1) and (1, 0) at ``times[0]``.

    With ``L = m (z ẋ − x ż)``: ``ẋ = (L / m + x ż) / z`` and ``L̇ = m g x`` (linear in (x, L)).
    Integrated with RK4 on ``times``; returns two arrays of shape (2, len(times)).
    """
    m, g = spec.mass_kg, spec.gravity_mps2

    def rates(t: float, state: NDArray[np.float64]) -> NDArray[np.float64]:
        z, z_dot = _com_height(spec, np.array([t]))
        x, L = state
        return np.array([(L / m + x * z_dot[0]) / z[0], m * g * x])

    solutions = []
    for initial in ((0.0, 1.0), (1.0, 0.0)):
        state = np.array(initial)
        samples = [state]
        for t0, t1 in itertools.pairwise(times):
            h = t1 - t0
            k1 = rates(t0, state)
            k2 = rates(t0 + 0.5 * h, state + 0.5 * h * k1)
            k3 = rates(t0 + 0.5 * h, state + 0.5 * h * k2)
            k4 = rates(t1, state + h * k3)
            state = state + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            samples.append(state)
        solutions.append(np.array(samples).T)
    return solutions[0], solutions[1]


def _nominal_in_plane(
    spec: SyntheticGaitSpec,
    plane: Plane,
    t_half: NDArray[np.float64],
    point_mass: NDArray[np.float64],
    mid_value: float,
    n_half: int,
) -> NominalStep:
    """Fit r(s) from the point-mass half step, re-integrate θ, L with it, mirror to a step."""
    T = spec.step_duration_s
    substeps = (t_half.size - 1) // n_half
    z, _ = _com_height(spec, t_half)
    r_half = np.hypot(point_mass[0], z)[::substeps]  # s from 1/2 to 1
    s = np.linspace(0.0, 1.0, spec.n_samples)
    r_samples = np.concatenate([r_half[:0:-1], r_half])  # symmetric about s = 1/2
    alpha = bezier_fit(s, r_samples, spec.bezier_degree, fix_start=True, fix_end=True)
    alpha = 0.5 * (alpha + alpha[::-1])  # exact symmetry r(1 − s) = r(s)
    height = BezierHeight(alpha, T)

    z_mid = spec.com_height_m + spec.height_bump_m
    if plane is Plane.SAGITTAL:
        theta_mid, L_mid = 0.0, mid_value
    else:
        theta_mid, L_mid = math.atan2(mid_value, z_mid), 0.0
    half = integrate(
        theta_mid,
        L_mid,
        0.5 * T,
        T,
        height=height,
        mass_kg=spec.mass_kg,
        dt_s=(0.5 * T) / (n_half * substeps),
        method=Integrator.RK4,
        gravity_mps2=spec.gravity_mps2,
    )
    theta_half = half.theta_rad[::substeps]
    L_half = half.L[::substeps]
    if plane is Plane.SAGITTAL:  # θ odd, L even about mid-step
        theta = np.concatenate([-theta_half[:0:-1], theta_half])
        L = np.concatenate([L_half[:0:-1], L_half])
    else:  # θ even, L odd
        theta = np.concatenate([theta_half[:0:-1], theta_half])
        L = np.concatenate([-L_half[:0:-1], L_half])
    theta[n_half] = theta_mid
    L[n_half] = L_mid
    r = np.asarray(bezier_evaluate(alpha, s, 0))
    rdot = np.asarray(bezier_evaluate(alpha, s, 1)) / T
    step = 2.0 * r[-1] * math.sin(theta[-1])
    return NominalStep(
        plane=plane,
        s=s,
        theta_rad=theta,
        L=L,
        r_m=r,
        rdot_mps=rdot,
        u_nm=np.zeros_like(s),
        step_duration_s=T,
        mass_kg=spec.mass_kg,
        step_vector_m=(step, 0.0),
        r_alpha_m=alpha,
        gravity_mps2=spec.gravity_mps2,
    )


def _frozen_array(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """A read-only float copy of ``values``; raise :class:`ConfigError` if any is not finite."""
    array = np.array(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ConfigError(name, "…", "finite values")
    array.setflags(write=False)
    return array
