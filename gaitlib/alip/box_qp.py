"""Exact solver for the ankle-torque MPC's QP: box constraints, diagonal-plus-low-rank Hessian.

The condensed MPC problem has the form::

    minimise   ½ Σ_j w_j (a_j + g_jᵀ u)²  +  ½ Σ_k d_k u_k²
    subject to lo ≤ u ≤ hi

with few terminal terms j (r ≤ 4 rows of G, weights w_j > 0) and n ≈ 10–40 variables (d_k > 0).
Its Hessian ``Gᵀ W G + diag(d)`` is diagonal plus rank r, so the problem is solved in the r
dimensions of the dual variable μ = W (a + G u) instead of the n of u:

* for fixed μ the box-constrained minimiser in u is explicit, ``u(μ) = clip(−Gᵀμ / d, lo, hi)``;
* the dual function ``q(μ) = −½ μᵀW⁻¹μ + μᵀa + Σ_k min_{u_k ∈ box} (½ d_k u_k² + (Gᵀμ)_k u_k)``
  is strongly concave and piecewise quadratic, with gradient ``a + G u(μ) − W⁻¹μ``;
* Newton's method on q with a backtracking line search converges globally and, once the set of
  unclipped variables is right, exactly in one more step (each step solves an r × r system).

Warm-starting μ from the previous control tick usually needs one or two Newton steps. The
primal iterate u(μ) is feasible at every iteration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoxQPSolution", "solve_box_lowrank_qp"]

_ARMIJO = 1e-4


@dataclass(frozen=True, eq=False)
class BoxQPSolution:
    """Result of :func:`solve_box_lowrank_qp`.

    Attributes:
        u: Minimiser, shape (n,), inside the box.
        mu: Dual variable W (a + G u), shape (r,) (warm start for the next solve).
        iterations: Newton steps taken.
        converged: Whether the dual gradient fell below the tolerance.
        dual_residual: ``max |a + G u − W⁻¹ μ|`` at the returned point.
    """

    u: NDArray[np.float64]
    mu: NDArray[np.float64]
    iterations: int
    converged: bool
    dual_residual: float

    def objective(self, G, weights, a, d) -> float:
        """Primal objective at ``u`` (for checks)."""
        residual = a + G @ self.u
        return 0.5 * float(weights @ residual**2) + 0.5 * float(d @ self.u**2)


def solve_box_lowrank_qp(
    G: NDArray[np.float64],
    weights: NDArray[np.float64],
    a: NDArray[np.float64],
    d: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    mu0: NDArray[np.float64] | None = None,
    *,
    max_iterations: int = 30,
    tolerance: float = 1e-10,
) -> BoxQPSolution:
    """Solve ``min ½ Σ w_j (a_j + g_jᵀu)² + ½ Σ d_k u_k²`` s.t. ``lo ≤ u ≤ hi`` exactly.

    Args:
        G: Terminal sensitivities, shape (r, n).
        weights: w_j > 0, shape (r,).
        a: Terminal offsets, shape (r,).
        d: Diagonal regularisation d_k > 0, shape (n,).
        lo: Lower bounds, shape (n,), ``lo <= hi``.
        hi: Upper bounds, shape (n,).
        mu0: Warm start for μ, shape (r,) (default zeros).
        max_iterations: Newton step limit.
        tolerance: Stop when ``max |a + G u − W⁻¹μ| <= tolerance · (1 + max |a|)``.

    Returns:
        The solution; ``converged`` is False only if the limit was reached.
    """
    inv_w = 1.0 / weights
    scaled = G / d  # G D⁻¹: u(μ) = clip(−μᵀ G D⁻¹, lo, hi)
    mu = np.zeros(a.shape[0]) if mu0 is None else np.array(mu0, dtype=float)
    threshold = tolerance * (1.0 + float(np.abs(a).max()))
    u = np.minimum(np.maximum(-(mu @ scaled), lo), hi)
    gradient = a + G @ u - inv_w * mu
    residual = float(np.abs(gradient).max())
    iterations = 0
    while residual > threshold and iterations < max_iterations:
        iterations += 1
        free = (u > lo) & (u < hi)
        hessian = (scaled * free) @ G.T  # G_F D_F⁻¹ G_Fᵀ
        direction = _solve_small(hessian, inv_w, gradient)
        trial = mu + direction
        u_trial = np.minimum(np.maximum(-(trial @ scaled), lo), hi)
        gradient_trial = a + G @ u_trial - inv_w * trial
        residual_trial = float(np.abs(gradient_trial).max())
        if residual_trial > threshold and not _ascends(
            G, inv_w, a, d, mu, u, trial, u_trial, gradient, direction
        ):  # the free set changed a lot: exact line search on the concave dual instead
            trial = mu + _exact_step(G, inv_w, a, d, lo, hi, mu, direction) * direction
            u_trial = np.minimum(np.maximum(-(trial @ scaled), lo), hi)
            gradient_trial = a + G @ u_trial - inv_w * trial
            residual_trial = float(np.abs(gradient_trial).max())
        mu, u, gradient, residual = trial, u_trial, gradient_trial, residual_trial
    return BoxQPSolution(
        u=u, mu=mu, iterations=iterations, converged=residual <= threshold, dual_residual=residual
    )


def _solve_small(hessian, inv_w, gradient):
    """Solve (hessian + diag(inv_w)) x = gradient for r <= 4 (closed form for r <= 2)."""
    r = gradient.shape[0]
    if r == 1:
        return gradient / (hessian[0, 0] + inv_w[0])
    if r == 2:
        h00 = hessian[0, 0] + inv_w[0]
        h11 = hessian[1, 1] + inv_w[1]
        h01 = hessian[0, 1]
        g0, g1 = gradient[0], gradient[1]
        det = h00 * h11 - h01 * h01
        return np.array([(h11 * g0 - h01 * g1) / det, (h00 * g1 - h01 * g0) / det])
    matrix = hessian + np.diag(inv_w)
    return np.linalg.solve(matrix, gradient)


def _dual_value(G, inv_w, a, d, mu, u):
    """The dual function q(μ) at μ with its minimiser u = u(μ)."""
    return -0.5 * float(inv_w @ mu**2) + float(mu @ a) + float(0.5 * (d @ u**2) + (mu @ G) @ u)


def _ascends(G, inv_w, a, d, mu, u, trial, u_trial, gradient, direction) -> bool:
    """Armijo test of the full Newton step on q."""
    gain = _dual_value(G, inv_w, a, d, trial, u_trial) - _dual_value(G, inv_w, a, d, mu, u)
    return gain >= _ARMIJO * float(gradient @ direction)


def _exact_step(G, inv_w, a, d, lo, hi, mu, direction) -> float:
    """Maximiser t* > 0 of the concave piecewise-quadratic φ(t) = q(μ + tΔ).

    ``φ'(t) = Δ·a − Δ·W⁻¹μ − t Δ·W⁻¹Δ + e·u(t)`` with ``e = GᵀΔ`` and
    ``u_k(t) = clip(−(c_k + t e_k)/d_k, lo_k, hi_k)``, ``c = Gᵀμ``: φ' is non-increasing and
    linear between the breakpoints where some u_k reaches a bound, so its root is found exactly
    from φ' at the sorted breakpoints.
    """
    c, e = mu @ G, direction @ G
    constant = float(direction @ a - direction @ (inv_w * mu))
    curvature = float(direction @ (inv_w * direction))
    with np.errstate(divide="ignore", invalid="ignore"):
        breakpoints = np.concatenate([(-lo * d - c) / e, (-hi * d - c) / e])
    breakpoints = np.sort(breakpoints[np.isfinite(breakpoints) & (breakpoints > 0.0)])
    times = np.concatenate([[0.0], breakpoints])
    u = np.minimum(np.maximum(-(c + times[:, None] * e) / d, lo), hi)  # (m, n)
    slopes = constant - times * curvature + u @ e  # φ'(t_i), non-increasing
    below = np.flatnonzero(slopes <= 0.0)
    if below.size == 0:  # beyond the last breakpoint the free set is fixed: φ' is linear
        last = times[-1]
        beyond = np.minimum(np.maximum(-(c + (last + 1.0) * e) / d, lo), hi)
        free = (beyond > lo) & (beyond < hi)
        return float(last + slopes[-1] / (curvature + float((e * e / d) @ free)))
    i = int(below[0])
    if i == 0:
        return 0.0
    t_a, t_b, s_a, s_b = times[i - 1], times[i], slopes[i - 1], slopes[i]
    return float(t_a + s_a * (t_b - t_a) / (s_a - s_b))
