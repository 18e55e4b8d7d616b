"""Sagittal ankle-torque MPC on the linearized variable-height ALIP.

Model. Deviations δx = (δθ, δL) from a nominal step (θ*(s), L*(s), r*(s), u*(s)), with the
pendulum length held on its nominal (δr = 0), follow the time-varying linear system of
:mod:`gaitlib.alip.linearization`, discretized exactly on N = round(T / dt_s) equal
intervals with δu = u − u* held on each. At phase s the first interval is the rest of the
current one (merged into the next when shorter than half an interval). With
``horizon_steps=2`` the prediction continues through the linearized impact map
(:func:`~gaitlib.alip.impact.impact_jacobian`, or a Jacobian passed to :meth:`build`, e.g. from
the full-order impact) and the whole next step.

Cost and constraints. Terminal deviations of L (and optionally θ) at the end of the current
step (and of the next), plus the torque deviation integrated over time::

    J = w_L δL_end² + w_θ δθ_end² [+ next-step terms] + ρ ∫ δu² dt,      |u* + δu| ≤ ū

Condensed in δu, this is a box-constrained QP with a diagonal-plus-rank-≤4 Hessian, solved
exactly by :func:`~gaitlib.alip.box_qp.solve_box_lowrank_qp` (warm-started between ticks).
The choice and its measured cost are in ``docs/alip.md`` ("Decision: MPC QP solver").

Runtime contract: :meth:`AnkleTorqueMPC.solve` never raises. Non-finite inputs, a phase past
the end of the step or a solver failure return the nominal torque clamped to the bound, with
``fallback=True`` and the reason in ``status``.
"""

from __future__ import annotations

import enum
import math
import time
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.box_qp import solve_box_lowrank_qp
from gaitlib.alip.impact import impact_jacobian
from gaitlib.alip.linearization import LinearizedStep, interval_transition
from gaitlib.alip.mpc_config import PAPER_ANKLE_TORQUE_BOUND_NM, ImpactMap, MPCConfig
from gaitlib.alip.nominal import NominalStep, Plane
from gaitlib.errors import ConfigError, GaitlibError

__all__ = [
    "PAPER_ANKLE_TORQUE_BOUND_NM",
    "AnkleTorqueMPC",
    "CondensedQP",
    "ImpactMap",
    "MPCConfig",
    "MPCResult",
    "MPCStatus",
]


class MPCStatus(enum.Enum):
    """Outcome of one :meth:`AnkleTorqueMPC.solve`."""

    SOLVED = "solved"
    """The QP was solved; ``u`` is optimal."""
    NO_TIME_LEFT = "no_time_left"
    """The phase is at (or past) the end of the step: nothing left to optimize."""
    INVALID_INPUT = "invalid_input"
    """The state or phase is not finite."""
    NOT_CONVERGED = "not_converged"
    """The solver hit its iteration limit."""
    SOLVER_ERROR = "solver_error"
    """The solver raised or returned non-finite numbers."""


@dataclass(frozen=True)
class MPCResult:
    """Outcome of one solve.

    Attributes:
        u_nm: Stance ankle moment to apply now [N·m], always within ±torque_bound_nm.
        status: What happened.
        predicted_end_L: L at the end of the current step predicted by the linear model with
            the returned torque plan [kg·m²/s] (NaN when the input was invalid).
        solve_time_s: Wall time of the call [s].
        fallback: True when ``u_nm`` is the clamped nominal torque rather than an optimum.
        iterations: QP solver iterations (0 on fallback).
    """

    u_nm: float
    status: MPCStatus
    predicted_end_L: float
    solve_time_s: float
    fallback: bool
    iterations: int = 0


@dataclass(frozen=True, eq=False)
class CondensedQP:
    """The QP of one tick in condensed form (for inspection, tests and solver comparisons).

    ``min ½ Σ_j w_j (a_j + G_j δu)² + ½ Σ_k d_k δu_k²  s.t.  lo ≤ δu ≤ hi``; the dense form is
    ``H = Gᵀ diag(w) G + diag(d)``, ``f = Gᵀ diag(w) a``.

    Attributes:
        G: Terminal sensitivities, shape (r, n).
        weights: w, shape (r,).
        a: Terminal deviations under nominal torque, shape (r,).
        d: ρ × interval durations, shape (n,).
        lo: Lower bounds on δu, shape (n,) [N·m].
        hi: Upper bounds on δu, shape (n,) [N·m].
        u_nominal_now_nm: u*(s) at the current phase [N·m].
        end_state_offset: Predicted (δθ, δL) at the end of the current step with δu = 0.
        end_state_sensitivity: Its sensitivity to δu, shape (2, n).
        interval_end_phases: Phase at which each current-step variable's interval ends,
            shape (n_current,) (the first interval starts at the current phase; with
            ``horizon_steps=2`` the next step's N variables follow on the uniform grid).
    """

    G: NDArray[np.float64]
    weights: NDArray[np.float64]
    a: NDArray[np.float64]
    d: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    u_nominal_now_nm: float
    end_state_offset: NDArray[np.float64]
    end_state_sensitivity: NDArray[np.float64]
    interval_end_phases: NDArray[np.float64]

    def dense(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(H, f)`` of ``½ δuᵀ H δu + fᵀ δu`` (constant term dropped)."""
        weighted = self.G.T * self.weights
        return weighted @ self.G + np.diag(self.d), weighted @ self.a


class MPCNotBuiltError(GaitlibError):
    """:meth:`AnkleTorqueMPC.solve` or :meth:`condensed_qp` was called before :meth:`build`."""

    def __init__(self) -> None:
        super().__init__("call AnkleTorqueMPC.build(nominal) once before solving")


class AnkleTorqueMPC:
    """Ankle-torque MPC of one sagittal nominal step: ``build`` once, ``solve`` every tick.

    Args:
        config: Horizon, weights, bound and interval (default: :class:`MPCConfig`'s).
    """

    def __init__(self, config: MPCConfig | None = None) -> None:
        config = MPCConfig() if config is None else config
        if not isinstance(config, MPCConfig):
            raise ConfigError("config", config, "an MPCConfig")
        self.config = config
        self.nominal: NominalStep | None = None
        self._mu: NDArray[np.float64] | None = None

    def build(self, nominal: NominalStep, impact_jacobian_2x2: ArrayLike | None = None) -> None:
        """Precompute the condensed prediction of a nominal step.

        Args:
            nominal: The sagittal nominal step (the next step is ``nominal.next_step()``).
            impact_jacobian_2x2: ∂(θ⁺, L⁺)/∂(θ⁻, L⁻) to use for ``horizon_steps=2``; default
                the linearized reduced impact map at the nominal end of step (required with
                ``impact_map=FULL_ORDER``: the gait's full-order touchdown is not in
                ``nominal``).

        Raises:
            ConfigError: The nominal is not sagittal or leans past ±80° (the linearization
                needs cos θ* > 0), the Jacobian is not a finite 2 × 2, or it is missing for
                ``impact_map=FULL_ORDER``.
        """
        if not isinstance(nominal, NominalStep) or nominal.plane is not Plane.SAGITTAL:
            raise ConfigError("nominal", nominal, "a sagittal NominalStep")
        cfg = self.config
        T = nominal.step_duration_s
        N = max(1, round(T / cfg.dt_s))
        h = T / N
        self._N, self._h, self._T = N, h, T
        current = LinearizedStep(nominal, N, cfg.torque_bound_nm, cfg.sole_moment_bound_nm)
        self._current = current
        # Sensitivities of the current step's end state to δu_k (whole intervals).
        self._G_cur = current.end_sensitivity  # (2, N)
        self._alpha, self._beta = current.alpha.tolist(), current.beta.tolist()
        self._psi_rows = [tuple(matrix.ravel().tolist()) for matrix in current.psi]
        self._lo_cur, self._hi_cur = current.lo, current.hi
        self._d_cur = np.full(N, cfg.torque_weight * h)
        if cfg.horizon_steps == 2:
            following = LinearizedStep(
                nominal.next_step(), N, cfg.torque_bound_nm, cfg.sole_moment_bound_nm
            )
            if impact_jacobian_2x2 is None and cfg.impact_map is ImpactMap.FULL_ORDER:
                raise ConfigError(
                    "impact_jacobian_2x2", None, "the full-order Jacobian (impact_map='full_order')"
                )
            if impact_jacobian_2x2 is None:
                J = impact_jacobian(
                    nominal.theta_rad[-1],
                    nominal.L[-1],
                    nominal.r_m[-1],
                    nominal.rdot_mps[-1],
                    nominal.step_vector_m,
                    nominal.mass_kg,
                )
            else:
                J = np.array(impact_jacobian_2x2, dtype=float)
                if J.shape != (2, 2) or not np.all(np.isfinite(J)):
                    raise ConfigError("impact_jacobian_2x2", impact_jacobian_2x2, "a finite 2x2")
            self._to_next_end = following.psi[0] @ J  # (2, 2): current end → next end
            self._G_next = following.end_sensitivity
            self._next_lo, self._next_hi = following.lo, following.hi
            self._next_d = np.full(N, cfg.torque_weight * h)
        terminal = cfg._terminal_weights()
        self._rows = [row for row, _ in terminal]
        self._row_index = np.array(self._rows)
        self._weights = np.array([weight for _, weight in terminal])
        self._s_samples = nominal.s.tolist()
        self._theta_samples = nominal.theta_rad.tolist()
        self._L_samples = nominal.L.tolist()
        self._u_samples = nominal.u_nm.tolist()
        lever = nominal.sole_lever_nm
        self._lever_samples = None if lever is None else lever.tolist()
        self._L_end = float(nominal.L[-1])
        self.nominal = nominal
        self._mu = None

    def reset_warm_start(self) -> None:
        """Forget the previous solution (the next solve starts the QP from μ = 0)."""
        self._mu = None

    def nominal_at(self, s: float) -> tuple[float, float, float]:
        """Nominal ``(θ* [rad], L* [kg·m²/s], u* [N·m])`` at phase s, linear interpolation."""
        if self.nominal is None:
            raise MPCNotBuiltError()
        samples = self._s_samples
        phase = min(max(s, 0.0), 1.0)
        i = min(max(bisect_right(samples, phase) - 1, 0), len(samples) - 2)
        s0, s1 = samples[i], samples[i + 1]
        f = (phase - s0) / (s1 - s0)
        theta, L, u = self._theta_samples, self._L_samples, self._u_samples
        return (
            theta[i] + f * (theta[i + 1] - theta[i]),
            L[i] + f * (L[i + 1] - L[i]),
            u[i] + f * (u[i + 1] - u[i]),
        )

    def bounds_at(self, s: float) -> tuple[float, float]:
        """The bounds ``(low, high)`` on u at phase s [N·m]: ±ū, and the sole's ±s̄ − λ*(s)
        when the nominal gives its lever (linear interpolation)."""
        bound = self.config.torque_bound_nm
        lever = self._lever_samples
        if lever is None:
            return -bound, bound
        samples = self._s_samples
        phase = min(max(s, 0.0), 1.0)
        i = min(max(bisect_right(samples, phase) - 1, 0), len(samples) - 2)
        f = (phase - samples[i]) / (samples[i + 1] - samples[i])
        c = lever[i] + f * (lever[i + 1] - lever[i])
        sole = self.config.sole_moment_bound_nm
        low, high = max(-bound, -sole - c), min(bound, sole - c)
        return (low, high) if low <= high else (0.5 * (low + high),) * 2

    def condensed_qp(self, state: tuple[float, float], s: float) -> CondensedQP:
        """The QP of the tick at phase ``s`` for ``state = (θ_c [rad], L [kg·m²/s])``.

        Raises:
            MPCNotBuiltError: Before :meth:`build`.
            ConfigError: ``s`` is not in [0, 1) or the state is not finite.
        """
        if self.nominal is None:
            raise MPCNotBuiltError()
        theta, L, s = float(state[0]), float(state[1]), float(s)
        if not (math.isfinite(theta) and math.isfinite(L)):
            raise ConfigError("state", state, "a finite (theta_rad, L)")
        if not 0.0 <= s < 1.0:
            raise ConfigError("s", s, "a phase in [0, 1)")
        G, a, d, lo, hi, u_nom, offset_end, sens_end = self._assemble(theta, L, s)
        return CondensedQP(
            G=G,
            weights=self._weights,
            a=a,
            d=d,
            lo=lo,
            hi=hi,
            u_nominal_now_nm=u_nom,
            end_state_offset=offset_end,
            end_state_sensitivity=sens_end,
            interval_end_phases=(np.arange(sens_end.shape[1]) + self._N - sens_end.shape[1] + 1)
            / self._N,
        )

    def _assemble(self, theta: float, L: float, s: float):
        """Condensed QP data for a validated state and phase (the runtime hot path)."""
        N, h, T = self._N, self._h, self._T
        theta_nom, L_nom, u_nom = self.nominal_at(s)
        j = min(int(s * N), N - 1)
        tau = ((j + 1) / N - s) * T  # rest of interval j [s]
        (p00, p01, p10, p11), (g0, g1) = interval_transition(self._alpha[j], self._beta[j], tau)
        q00, q01, q10, q11 = self._psi_rows[j + 1]
        dtheta, dL = theta - theta_nom, L - L_nom
        x0 = p00 * dtheta + p01 * dL  # Φ_p δx
        x1 = p10 * dtheta + p11 * dL
        offset_end = np.array([q00 * x0 + q01 * x1, q10 * x0 + q11 * x1])  # Ψ_{j+1} Φ_p δx
        first = [q00 * g0 + q01 * g1, q10 * g0 + q11 * g1]  # Ψ_{j+1} Γ_p
        first_duration = tau
        rest = j + 1
        if tau < 0.5 * h and rest < N:  # merge a short remainder into the next interval
            first[0] += self._G_cur[0, rest]
            first[1] += self._G_cur[1, rest]
            first_duration += h
            rest += 1
        # Column/element 0 is the interval that contains s; the rest are whole intervals.
        sens_end = self._G_cur[:, rest - 1 :].copy()
        sens_end[:, 0] = first
        low, high = self.bounds_at(s)
        lo = self._lo_cur[rest - 1 :].copy()
        hi = self._hi_cur[rest - 1 :].copy()
        d = self._d_cur[rest - 1 :].copy()
        lo[0], hi[0] = low - u_nom, high - u_nom
        d[0] = self.config.torque_weight * first_duration
        if self.config.horizon_steps == 1:
            rows = self._row_index
            return (
                sens_end.take(rows, axis=0),
                offset_end.take(rows),
                d,
                lo,
                hi,
                u_nom,
                offset_end,
                sens_end,
            )
        n_cur = sens_end.shape[1]
        sens = np.zeros((4, n_cur + N))
        sens[:2, :n_cur] = sens_end
        sens[2:, :n_cur] = self._to_next_end @ sens_end
        sens[2:, n_cur:] = self._G_next
        offsets = np.concatenate([offset_end, self._to_next_end @ offset_end])
        lo = np.concatenate([lo, self._next_lo])
        hi = np.concatenate([hi, self._next_hi])
        d = np.concatenate([d, self._next_d])
        return sens[self._rows], offsets[self._rows], d, lo, hi, u_nom, offset_end, sens_end

    def solve(self, state: tuple[float, float], s: float) -> MPCResult:
        """Ankle torque for the current tick (never raises; see the module docstring).

        Args:
            state: Current sagittal ``(θ_c [rad], L [kg·m²/s])`` about the stance contact.
            s: Current phase of the step, in [0, 1].

        Returns:
            The torque, the status and the predicted end-of-step L.
        """
        start = time.perf_counter()
        try:
            theta, L, phase = float(state[0]), float(state[1]), float(s)
        except (TypeError, ValueError, IndexError):
            theta = L = phase = math.nan
        if self.nominal is None:
            return MPCResult(
                0.0, MPCStatus.SOLVER_ERROR, math.nan, time.perf_counter() - start, True
            )
        if not (math.isfinite(theta) and math.isfinite(L) and math.isfinite(phase)):
            return self._fallback(phase, MPCStatus.INVALID_INPUT, start)
        if phase >= 1.0 - 1e-9 or phase < 0.0:
            status = MPCStatus.NO_TIME_LEFT if phase >= 1.0 - 1e-9 else MPCStatus.INVALID_INPUT
            return self._fallback(phase, status, start)
        try:
            G, a, d, lo, hi, u_nom, offset_end, sens_end = self._assemble(theta, L, phase)
            solution = solve_box_lowrank_qp(
                G,
                self._weights,
                a,
                d,
                lo,
                hi,
                self._mu,
                max_iterations=self.config.max_iterations,
                tolerance=self.config.tolerance,
            )
            if not solution.converged:
                self._mu = None
                return self._fallback(phase, MPCStatus.NOT_CONVERGED, start, solution.iterations)
            du_first = float(solution.u[0])
            n_cur = sens_end.shape[1]
            predicted = self._L_end + float(offset_end[1] + sens_end[1] @ solution.u[:n_cur])
            if not (math.isfinite(du_first) and math.isfinite(predicted)):
                raise FloatingPointError("non-finite QP solution")
        except Exception:  # the runtime contract: report, never raise
            self._mu = None
            return self._fallback(phase, MPCStatus.SOLVER_ERROR, start)
        self._mu = solution.mu
        low, high = self.bounds_at(phase)
        u = min(max(u_nom + du_first, low), high)
        return MPCResult(
            u_nm=u,
            status=MPCStatus.SOLVED,
            predicted_end_L=predicted,
            solve_time_s=time.perf_counter() - start,
            fallback=False,
            iterations=solution.iterations,
        )

    def _fallback(self, phase: float, status: MPCStatus, start: float, iterations: int = 0):
        """The clamped nominal torque (0 if the phase is not even finite)."""
        if math.isfinite(phase):
            u_nom = self.nominal_at(phase)[2]
            low, high = self.bounds_at(phase)
            u = min(max(u_nom, low), high)
        else:
            u = 0.0
        return MPCResult(
            u_nm=u,
            status=status,
            predicted_end_L=math.nan,
            solve_time_s=time.perf_counter() - start,
            fallback=True,
            iterations=iterations,
        )
