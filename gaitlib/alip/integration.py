"""Time integration of the variable-height ALIP over (part of) one step.

The paper integrates the model with explicit Euler, ``x_{n+1} = x_n + Δt f(t_n, x_n)``
(:attr:`Integrator.EULER`); :attr:`Integrator.RK4` (classic fourth-order Runge–Kutta) is the
accurate reference, and :func:`euler_error` reports what Euler loses at a given Δt.

Time grid: steps of exactly ``dt_s`` from ``t0_s``, then one shorter step that ends on
``t1_s``. The end state is therefore a continuous function of ``t0_s``, which keeps tables
built from it smooth. Times are measured from the touchdown that started the step [s]; the
pendulum length is read from the step's :class:`~gaitlib.alip.height.HeightProfile` at the
phase ``t / T``.

States may be scalars or 1-D arrays (a batch of independent initial states integrated
together, used to build lookup tables).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.dynamics import STANDARD_GRAVITY_MPS2
from gaitlib.alip.height import HeightProfile, check_positive
from gaitlib.errors import ConfigError

__all__ = [
    "AlipTrajectory",
    "EulerErrorReport",
    "EulerPlan",
    "Integrator",
    "TorqueInput",
    "euler_error",
    "integrate",
    "propagate",
    "step_times",
]

TorqueInput = float | Callable[[NDArray[np.float64]], ArrayLike]
"""Ankle moment u [N·m]: a constant, or a function of time since touchdown ``t_s`` [s] (an
array) returning the moment at those times."""

_LAST_STEP_TOLERANCE_S = 1e-12
"""A remainder shorter than this after the whole steps is dropped [s]."""


class Integrator(enum.Enum):
    """Numerical integration scheme."""

    EULER = "euler"
    """Explicit Euler, first order (what the paper uses)."""
    RK4 = "rk4"
    """Classic Runge–Kutta, fourth order."""


@dataclass(frozen=True, eq=False)
class AlipTrajectory:
    """Sampled solution of the variable-height ALIP.

    Attributes:
        t_s: Sample times since touchdown, shape (n,) [s].
        theta_rad: CoM angle θ_c, shape (n,) or (n, batch) [rad].
        L: Angular momentum about the contact point, same shape as ``theta_rad`` [kg·m²/s].
    """

    t_s: NDArray[np.float64]
    theta_rad: NDArray[np.float64]
    L: NDArray[np.float64]


@dataclass(frozen=True)
class EulerErrorReport:
    """How far explicit Euler at ``dt_s`` is from an accurate solution of the same problem.

    The reference is RK4 at ``dt_s / reference_substeps`` (its error is smaller by many orders
    of magnitude for the step sizes used in control).

    Attributes:
        dt_s: The Euler step [s].
        duration_s: Integrated time span [s].
        end_theta_error_rad: |θ_Euler − θ_ref| at the end [rad].
        end_L_error: |L_Euler − L_ref| at the end [kg·m²/s].
        max_theta_error_rad: Largest |θ error| over the Euler samples [rad].
        max_L_error: Largest |L error| over the Euler samples [kg·m²/s].
    """

    dt_s: float
    duration_s: float
    end_theta_error_rad: float
    end_L_error: float
    max_theta_error_rad: float
    max_L_error: float


def step_times(t0_s: float, t1_s: float, dt_s: float) -> NDArray[np.float64]:
    """Grid ``t0, t0 + dt, …, t1``: whole steps of ``dt_s`` and one final shorter step.

    Args:
        t0_s: Start time [s].
        t1_s: End time [s], >= ``t0_s``.
        dt_s: Step size [s], > 0.

    Returns:
        Sample times, shape (n_steps + 1,), first ``t0_s`` and last exactly ``t1_s``.

    Raises:
        ConfigError: ``dt_s`` is not > 0 or ``t1_s < t0_s``.
    """
    dt = check_positive("dt_s", dt_s)
    span = float(t1_s) - float(t0_s)
    if not span >= 0.0:
        raise ConfigError("t1_s", t1_s, f">= t0_s = {t0_s}")
    n_whole = math.floor(span / dt + 1e-9)
    times = float(t0_s) + dt * np.arange(n_whole + 1)
    times = times[times < float(t1_s) - _LAST_STEP_TOLERANCE_S]
    return np.append(times, float(t1_s))


def integrate(
    theta0_rad: ArrayLike,
    L0: ArrayLike,
    t0_s: float,
    t1_s: float,
    *,
    height: HeightProfile,
    mass_kg: float,
    dt_s: float,
    method: Integrator = Integrator.EULER,
    torque_nm: TorqueInput = 0.0,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
) -> AlipTrajectory:
    """Integrate the variable-height ALIP from ``t0_s`` to ``t1_s`` and keep every sample.

    Args:
        theta0_rad: Initial CoM angle θ_c [rad], scalar or 1-D batch.
        L0: Initial angular momentum [kg·m²/s], same shape as ``theta0_rad``.
        t0_s: Start time since touchdown [s].
        t1_s: End time since touchdown [s] (usually the step duration T).
        height: Pendulum length r_c(s) of this step.
        mass_kg: Total mass m [kg].
        dt_s: Integration step [s].
        method: Euler (the paper's choice) or RK4.
        torque_nm: Ankle moment u [N·m], constant or a function of time (see
            :data:`TorqueInput`). Euler holds it at the step start; RK4 samples its stages.
        gravity_mps2: g [m/s²].

    Returns:
        The trajectory on :func:`step_times` ``(t0_s, t1_s, dt_s)``.
    """
    times = step_times(t0_s, t1_s, dt_s)
    theta, L = _initial_state(theta0_rad, L0)
    mass = check_positive("mass_kg", mass_kg)
    if method is Integrator.EULER:
        thetas, Ls = _euler(theta, L, times, height, mass, torque_nm, gravity_mps2, keep=True)
    elif method is Integrator.RK4:
        thetas, Ls = _rk4(theta, L, times, height, mass, torque_nm, gravity_mps2, keep=True)
    else:
        raise ConfigError("method", method, "an Integrator member")
    return AlipTrajectory(t_s=times, theta_rad=np.asarray(thetas), L=np.asarray(Ls))


def propagate(
    theta0_rad: ArrayLike,
    L0: ArrayLike,
    t0_s: float,
    t1_s: float,
    *,
    height: HeightProfile,
    mass_kg: float,
    dt_s: float,
    method: Integrator = Integrator.EULER,
    torque_nm: TorqueInput = 0.0,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
) -> tuple[NDArray[np.float64] | float, NDArray[np.float64] | float]:
    """Like :func:`integrate` but return only the end state ``(θ_c [rad], L [kg·m²/s])``."""
    times = step_times(t0_s, t1_s, dt_s)
    theta, L = _initial_state(theta0_rad, L0)
    mass = check_positive("mass_kg", mass_kg)
    if method is Integrator.EULER:
        return _euler(theta, L, times, height, mass, torque_nm, gravity_mps2, keep=False)
    if method is Integrator.RK4:
        return _rk4(theta, L, times, height, mass, torque_nm, gravity_mps2, keep=False)
    raise ConfigError("method", method, "an Integrator member")


def euler_error(
    theta0_rad: float,
    L0: float,
    t0_s: float,
    t1_s: float,
    *,
    height: HeightProfile,
    mass_kg: float,
    dt_s: float,
    torque_nm: TorqueInput = 0.0,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
    reference_substeps: int = 16,
) -> EulerErrorReport:
    """Quantify the error of explicit Euler at ``dt_s`` against a fine RK4 solution.

    Args:
        theta0_rad, L0, t0_s, t1_s, height, mass_kg, dt_s, torque_nm, gravity_mps2: As for
            :func:`integrate` (scalar initial state).
        reference_substeps: RK4 steps per Euler step in the reference, >= 1.

    Returns:
        The errors at the end and the largest along the Euler samples.
    """
    if not (isinstance(reference_substeps, int) and reference_substeps >= 1):
        raise ConfigError("reference_substeps", reference_substeps, "an integer >= 1")
    common = {"height": height, "mass_kg": mass_kg, "torque_nm": torque_nm}
    coarse = integrate(theta0_rad, L0, t0_s, t1_s, dt_s=dt_s, gravity_mps2=gravity_mps2, **common)
    # The reference integrates each Euler interval with RK4 substeps so that both share samples.
    theta_ref = [float(theta0_rad)]
    L_ref = [float(L0)]
    for start, end in zip(coarse.t_s[:-1], coarse.t_s[1:], strict=True):
        theta_end, L_end = propagate(
            theta_ref[-1],
            L_ref[-1],
            float(start),
            float(end),
            dt_s=(float(end) - float(start)) / reference_substeps,
            method=Integrator.RK4,
            gravity_mps2=gravity_mps2,
            **common,
        )
        theta_ref.append(float(theta_end))
        L_ref.append(float(L_end))
    theta_error = np.abs(coarse.theta_rad - np.array(theta_ref))
    L_error = np.abs(coarse.L - np.array(L_ref))
    return EulerErrorReport(
        dt_s=float(dt_s),
        duration_s=float(t1_s) - float(t0_s),
        end_theta_error_rad=float(theta_error[-1]),
        end_L_error=float(L_error[-1]),
        max_theta_error_rad=float(theta_error.max()),
        max_L_error=float(L_error.max()),
    )


def _initial_state(theta0_rad: ArrayLike, L0: ArrayLike) -> tuple[float | NDArray, float | NDArray]:
    """Scalars stay Python floats (fast path); arrays become float arrays of equal shape."""
    if np.ndim(theta0_rad) == 0 and np.ndim(L0) == 0:
        return float(theta0_rad), float(L0)
    theta = np.array(theta0_rad, dtype=float)
    L = np.array(L0, dtype=float)
    if theta.shape != L.shape or theta.ndim != 1:
        raise ConfigError(
            "L0.shape", L.shape, f"a 1-D batch of the same shape as theta0_rad {theta.shape}"
        )
    return theta, L


def _torque_at(torque_nm: TorqueInput, times: NDArray[np.float64]) -> NDArray[np.float64]:
    """Ankle moment at ``times`` as an array of the same shape [N·m]."""
    if callable(torque_nm):
        return np.broadcast_to(np.asarray(torque_nm(times), dtype=float), times.shape)
    return np.full(times.shape, float(torque_nm))


class EulerPlan:
    """Explicit-Euler coefficients for one time grid, computed once and reused.

    ``θ_{n+1} = θ_n + a_n L_n`` and ``L_{n+1} = L_n + b_n sin θ_n + c_n`` with
    ``a_n = h_n / (m r_n²)``, ``b_n = h_n m g r_n``, ``c_n = h_n u_n`` (right-hand side at the
    start of each step). Useful when many states are propagated over the same grid (foot
    placement, lookup tables).

    Args:
        times: The grid, e.g. from :func:`step_times` [s].
        height: Pendulum length r_c(s) of the step.
        mass_kg: Total mass m [kg].
        torque_nm: Ankle moment (see :data:`TorqueInput`).
        gravity_mps2: g [m/s²].
    """

    def __init__(
        self,
        times: NDArray[np.float64],
        height: HeightProfile,
        mass_kg: float,
        torque_nm: TorqueInput = 0.0,
        gravity_mps2: float = STANDARD_GRAVITY_MPS2,
    ) -> None:
        times = np.asarray(times, dtype=float)
        h = np.diff(times)
        r = np.asarray(height.r_at_time(times[:-1]), dtype=float)
        self.times = times
        self.a = (h / (mass_kg * r * r)).tolist()
        self.b = (h * mass_kg * gravity_mps2 * r).tolist()
        self.c = (h * _torque_at(torque_nm, times[:-1])).tolist()

    def run(self, theta, L, *, keep: bool = False):
        """Propagate ``(θ [rad], L [kg·m²/s])`` (floats or equal-shape arrays) over the grid.

        Returns:
            The end state, or with ``keep`` the stacked samples (n_times, …) of θ and L.
        """
        sin = math.sin if isinstance(theta, float) else np.sin
        thetas, Ls = [theta], [L]
        for a_n, b_n, c_n in zip(self.a, self.b, self.c, strict=True):
            theta, L = theta + a_n * L, L + b_n * sin(theta) + c_n
            if keep:
                thetas.append(theta)
                Ls.append(L)
        if keep:
            return np.array(thetas), np.array(Ls)
        return theta, L


def _euler(theta, L, times, height, mass, torque_nm, gravity, *, keep):
    """Explicit Euler on ``times``; the right-hand side is evaluated at each step's start."""
    return EulerPlan(times, height, mass, torque_nm, gravity).run(theta, L, keep=keep)


def _rk4(theta, L, times, height, mass, torque_nm, gravity, *, keep):
    """Classic RK4 on ``times`` with r_c and u sampled at the stage times."""
    h = np.diff(times)
    stage_times = np.stack([times[:-1], times[:-1] + 0.5 * h, times[1:]])  # (3, n)
    r = np.asarray(height.r_at_time(stage_times.ravel()), dtype=float).reshape(3, -1)
    u = _torque_at(torque_nm, stage_times.ravel()).reshape(3, -1)
    inv_mr2 = (1.0 / (mass * r * r)).T.tolist()
    mgr = (mass * gravity * r).T.tolist()
    u_rows = u.T.tolist()
    scalar = isinstance(theta, float)
    sin = math.sin if scalar else np.sin
    thetas, Ls = [theta], [L]
    for h_n, (i0, i1, i2), (g0, g1, g2), (u0, u1, u2) in zip(
        h.tolist(), inv_mr2, mgr, u_rows, strict=True
    ):
        k1t, k1L = i0 * L, g0 * sin(theta) + u0
        t2, L2 = theta + 0.5 * h_n * k1t, L + 0.5 * h_n * k1L
        k2t, k2L = i1 * L2, g1 * sin(t2) + u1
        t3, L3 = theta + 0.5 * h_n * k2t, L + 0.5 * h_n * k2L
        k3t, k3L = i1 * L3, g1 * sin(t3) + u1
        t4, L4 = theta + h_n * k3t, L + h_n * k3L
        k4t, k4L = i2 * L4, g2 * sin(t4) + u2
        theta = theta + h_n / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
        L = L + h_n / 6.0 * (k1L + 2.0 * k2L + 2.0 * k3L + k4L)
        if keep:
            thetas.append(theta)
            Ls.append(L)
    if keep:
        return np.array(thetas), np.array(Ls)
    return theta, L
