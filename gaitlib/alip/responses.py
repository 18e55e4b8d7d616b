"""Responses of the ALIP controllers to perturbations: foot-placement sweeps, MPC closed loops.

The logic behind ``notebooks/03_foot_placement_and_mpc.ipynb`` and its figures:

* :func:`alip_consistent` re-integrates a nominal step's θ*, L* through the variable-height
  ALIP from its first sample (keeping r*, ṙ*, u*), so that a nominal taken from a full-order
  gait satisfies the reduced model the controllers predict with.
* :func:`placement_sweep` evaluates the lateral foot-placement law directly and through its
  lookup table over perturbations of L at several times left in the step.
* :func:`mpc_response` runs the ankle-torque MPC in closed loop on the nonlinear ALIP: a
  perturbation δL at phase s₀, the MPC re-solved every tick with the torque held over the tick,
  against the open loop (nominal torque u*).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from gaitlib.alip.integration import Integrator, integrate, propagate, step_times
from gaitlib.alip.mpc import AnkleTorqueMPC
from gaitlib.alip.nominal import NominalStep
from gaitlib.alip.placement_table import FootPlacementTable
from gaitlib.errors import ConfigError

__all__ = [
    "ClosedLoopResponse",
    "PlacementSweep",
    "alip_consistent",
    "mpc_response",
    "placement_sweep",
]


def alip_consistent(nominal: NominalStep, dt_s: float = 5e-4) -> NominalStep:
    """The nominal step with θ*, L* re-integrated through the ALIP (RK4) from its first sample.

    r* (its Bézier fit, :attr:`NominalStep.height`), ṙ*, u* and the step vector are kept, so the
    result has a dynamics defect at the integration-error level.
    """
    height = nominal.height
    T = nominal.step_duration_s
    trajectory = integrate(
        float(nominal.theta_rad[0]),
        float(nominal.L[0]),
        0.0,
        T,
        height=height,
        mass_kg=nominal.mass_kg,
        dt_s=dt_s,
        method=Integrator.RK4,
        torque_nm=lambda t: np.interp(t / T, nominal.s, nominal.u_nm),
        gravity_mps2=nominal.gravity_mps2,
    )
    t = nominal.s * T
    return replace(
        nominal,
        theta_rad=np.interp(t, trajectory.t_s, trajectory.theta_rad),
        L=np.interp(t, trajectory.t_s, trajectory.L),
        r_alpha_m=height.alpha_m,
    )


@dataclass(frozen=True, eq=False)
class PlacementSweep:
    """Lateral footholds from the direct procedure and from the table.

    Attributes:
        t_left_s: Times left in the step [s], shape (n_t,).
        L_offsets: Perturbations δL of the nominal L*(s) [kg·m²/s], shape (n_L,).
        y_direct_m: Direct procedure, shape (n_t, n_L) [m].
        y_table_m: Table query, same shape [m].
    """

    t_left_s: NDArray[np.float64]
    L_offsets: NDArray[np.float64]
    y_direct_m: NDArray[np.float64]
    y_table_m: NDArray[np.float64]

    @property
    def max_error_m(self) -> float:
        """Largest |table − direct| [m]."""
        return float(np.abs(self.y_table_m - self.y_direct_m).max())


def placement_sweep(
    placement,
    table: FootPlacementTable,
    t_left_s: Sequence[float],
    L_offsets: Sequence[float],
) -> PlacementSweep:
    """Footholds for the nominal state plus δL, at each time left, both ways.

    Args:
        placement: The direct procedure (:class:`~gaitlib.alip.LateralFootPlacement`).
        table: Its table (:func:`~gaitlib.alip.build_placement_table`).
        t_left_s: Times left in the step [s].
        L_offsets: Perturbations of L [kg·m²/s].
    """
    nominal = placement.nominal
    T = nominal.step_duration_s
    times = np.asarray(t_left_s, dtype=float)
    offsets = np.asarray(L_offsets, dtype=float)
    direct = np.empty((times.size, offsets.size))
    looked_up = np.empty_like(direct)
    for i, t_left in enumerate(times):
        theta, L, *_ = nominal.at(1.0 - t_left / T)
        for j, delta in enumerate(offsets):
            direct[i, j] = placement.solve(float(t_left), float(theta), float(L + delta)).y_des_m
            looked_up[i, j] = table.query(float(t_left), float(theta), float(L + delta))
    return PlacementSweep(times, offsets, direct, looked_up)


@dataclass(frozen=True, eq=False)
class ClosedLoopResponse:
    """One closed-loop run of the MPC on the nonlinear ALIP after a perturbation.

    Attributes:
        delta_L: The perturbation of L applied at ``start_phase`` [kg·m²/s].
        start_phase: Phase s₀ of the perturbation [-].
        s: Phases of the ticks, from s₀ to 1 [-].
        theta_rad, L: Closed-loop state at the ticks [rad, kg·m²/s].
        u_nm: Torque applied from each tick to the next [N·m] (last entry repeated).
        L_nominal, u_nominal: The nominal at the same phases [kg·m²/s, N·m].
        open_loop_end_L: L at s = 1 with the nominal torque instead (no MPC) [kg·m²/s].
        fallbacks: Number of ticks where the MPC fell back to the nominal torque.
    """

    delta_L: float
    start_phase: float
    s: NDArray[np.float64]
    theta_rad: NDArray[np.float64]
    L: NDArray[np.float64]
    u_nm: NDArray[np.float64]
    L_nominal: NDArray[np.float64]
    u_nominal: NDArray[np.float64]
    open_loop_end_L: float
    fallbacks: int

    @property
    def end_L_error(self) -> float:
        """Closed-loop L(1) − L*(1) [kg·m²/s]."""
        return float(self.L[-1] - self.L_nominal[-1])

    @property
    def open_loop_end_L_error(self) -> float:
        """Open-loop L(1) − L*(1) [kg·m²/s]."""
        return float(self.open_loop_end_L - self.L_nominal[-1])


def mpc_response(
    mpc: AnkleTorqueMPC,
    delta_L: float,
    start_phase: float = 0.25,
    tick_s: float = 2e-3,
    substeps: int = 2,
) -> ClosedLoopResponse:
    """Perturb L at ``start_phase`` and run the (built) MPC in closed loop to the end of step.

    Args:
        mpc: An MPC built on the sagittal nominal (its model is also the plant here).
        delta_L: Perturbation of L [kg·m²/s].
        start_phase: Phase s₀ at which the nominal state is perturbed, in [0, 1).
        tick_s: Controller period [s] (the MPC is re-solved every tick).
        substeps: RK4 steps per tick for the plant.
    """
    nominal = mpc.nominal
    if nominal is None:
        raise ConfigError("mpc", mpc, "an AnkleTorqueMPC after build(nominal)")
    if not 0.0 <= start_phase < 1.0:
        raise ConfigError("start_phase", start_phase, "a phase in [0, 1)")
    T = nominal.step_duration_s
    height, mass, g = nominal.height, nominal.mass_kg, nominal.gravity_mps2
    theta0, L0, *_ = nominal.at(start_phase)
    state = (float(theta0), float(L0) + float(delta_L))
    times = step_times(start_phase * T, T, tick_s)
    mpc.reset_warm_start()
    thetas, Ls, us, fallbacks = [state[0]], [state[1]], [], 0
    for t0, t1 in itertools.pairwise(times):
        result = mpc.solve(state, t0 / T)
        fallbacks += int(result.fallback)
        us.append(result.u_nm)
        state = propagate(
            state[0],
            state[1],
            float(t0),
            float(t1),
            height=height,
            mass_kg=mass,
            dt_s=(t1 - t0) / substeps,
            method=Integrator.RK4,
            torque_nm=result.u_nm,
            gravity_mps2=g,
        )
        state = (float(state[0]), float(state[1]))
        thetas.append(state[0])
        Ls.append(state[1])
    us.append(us[-1])
    _, open_loop_L = propagate(
        float(theta0),
        float(L0) + float(delta_L),
        start_phase * T,
        T,
        height=height,
        mass_kg=mass,
        dt_s=tick_s / substeps,
        method=Integrator.RK4,
        torque_nm=lambda t: np.interp(t / T, nominal.s, nominal.u_nm),
        gravity_mps2=g,
    )
    s = times / T
    _, L_nominal, _, _, u_nominal = nominal.at(s)
    return ClosedLoopResponse(
        delta_L=float(delta_L),
        start_phase=float(start_phase),
        s=s,
        theta_rad=np.array(thetas),
        L=np.array(Ls),
        u_nm=np.array(us),
        L_nominal=np.asarray(L_nominal),
        u_nominal=np.asarray(u_nominal),
        open_loop_end_L=float(open_loop_L),
        fallbacks=fallbacks,
    )
