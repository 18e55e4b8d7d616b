"""The variable-height ALIP linearized about a nominal step and discretized exactly per interval.

With the pendulum length held on its nominal (δr = 0), the deviations δx = (δθ, δL) from the
nominal (θ*(s), L*(s)) and δu = u − u* obey ``δẋ = A(s) δx + B δu`` with::

    A = [[0, α], [β, 0]],   α = 1 / (m r*²),   β = m g r* cos θ*,   B = [0, 1]

(linearizing ``θ̇ = L/(m r²)``, ``L̇ = m g r sin θ + u``). On an interval of length h with A
frozen at its midpoint and δu held, the transition is exact (ω = √(αβ))::

    Φ = [[cosh ωh, α sinh ωh / ω], [β sinh ωh / ω, cosh ωh]]
    Γ = [α (cosh ωh − 1) / ω², sinh ωh / ω]
"""

from __future__ import annotations

import math

import numpy as np

from gaitlib.alip.nominal import NominalStep
from gaitlib.errors import ConfigError

__all__ = ["LinearizedStep", "interval_transition"]

MAX_NOMINAL_LEAN_RAD = math.radians(80.0)
"""Largest |θ*| accepted: the linearization needs cos θ* > 0 [rad]."""


class LinearizedStep:
    """Per-interval linearization and exact discretization of one nominal step.

    Args:
        nominal: The nominal step.
        n_intervals: Number N of equal intervals of the step.
        torque_bound_nm: ū; gives the bounds on δu per interval.
        sole_bound_nm: s̄: with the nominal's ``sole_lever_nm`` λ*, also |u + λ*| ≤ s̄.

    Attributes:
        alpha: α per interval, shape (N,) [1/(kg·m²)].
        beta: β per interval, shape (N,) [N·m/rad].
        phi: Φ_k, shape (N, 2, 2).
        gamma: Γ_k, shape (N, 2).
        psi: Ψ_k = Φ_{N−1} ⋯ Φ_k (Ψ_N = I), the transition from the start of interval k to the
            end of the step, shape (N + 1, 2, 2).
        end_sensitivity: Ψ_{k+1} Γ_k, the end-of-step (δθ, δL) per unit δu_k, shape (2, N).
        lo: Lower bounds max(−ū, −s̄ − λ*_k) − u*_k on δu_k (u*, λ* at interval midpoints),
            shape (N,) [N·m].
        hi: Upper bounds min(ū, s̄ − λ*_k) − u*_k, shape (N,) [N·m].

    Raises:
        ConfigError: |θ*| exceeds 80° somewhere.
    """

    def __init__(
        self,
        nominal: NominalStep,
        n_intervals: int,
        torque_bound_nm: float,
        sole_bound_nm: float | None = None,
    ) -> None:
        T, m, g = nominal.step_duration_s, nominal.mass_kg, nominal.gravity_mps2
        N = n_intervals
        h = T / N
        midpoints = (np.arange(N) + 0.5) / N
        theta = np.interp(midpoints, nominal.s, nominal.theta_rad)
        r = np.asarray(nominal.height.r(midpoints), dtype=float)
        u = np.interp(midpoints, nominal.s, nominal.u_nm)
        if np.any(np.abs(theta) > MAX_NOMINAL_LEAN_RAD):
            raise ConfigError("nominal.theta_rad", float(np.max(np.abs(theta))), "|θ*| <= 80°")
        self.alpha = 1.0 / (m * r * r)
        self.beta = m * g * r * np.cos(theta)
        transitions = [
            interval_transition(a, b, h) for a, b in zip(self.alpha, self.beta, strict=True)
        ]
        self.phi = np.array([[[p00, p01], [p10, p11]] for (p00, p01, p10, p11), _ in transitions])
        self.gamma = np.array([gamma for _, gamma in transitions])
        psi = np.empty((N + 1, 2, 2))
        psi[N] = np.eye(2)
        for k in range(N - 1, -1, -1):
            psi[k] = psi[k + 1] @ self.phi[k]
        self.psi = psi
        self.end_sensitivity = np.einsum("kij,kj->ik", psi[1:], self.gamma)
        low, high = np.full(N, -torque_bound_nm), np.full(N, torque_bound_nm)
        if nominal.sole_lever_nm is not None and sole_bound_nm is not None:
            lever = np.interp(midpoints, nominal.s, nominal.sole_lever_nm)
            low, high = (
                np.maximum(low, -sole_bound_nm - lever),
                np.minimum(high, sole_bound_nm - lever),
            )
            middle = 0.5 * (low + high)
            low, high = np.minimum(low, middle), np.maximum(high, middle)  # never empty
        self.lo = low - u
        self.hi = high - u


def interval_transition(
    alpha: float, beta: float, duration_s: float
) -> tuple[tuple[float, float, float, float], tuple[float, float]]:
    """Exact (Φ, Γ) of ``δẋ = [[0, α], [β, 0]] δx + [0, 1] δu`` over ``duration_s``, δu held.

    Returns:
        ``((Φ00, Φ01, Φ10, Φ11), (Γ0, Γ1))`` as Python floats (the MPC's hot path).
    """
    omega = math.sqrt(alpha * beta)
    x = omega * duration_s
    c = math.cosh(x)
    if x > 1e-6:
        sinh_over = math.sinh(x) / omega  # sinh(ωh)/ω
        cosh_minus = (c - 1.0) / (omega * omega)  # (cosh(ωh) − 1)/ω²
    else:  # series, avoids 0/0
        sinh_over = duration_s * (1.0 + x * x / 6.0)
        cosh_minus = 0.5 * duration_s * duration_s * (1.0 + x * x / 12.0)
    return (c, alpha * sinh_over, beta * sinh_over, c), (alpha * cosh_minus, sinh_over)
