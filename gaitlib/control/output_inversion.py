"""Inverting the output dynamics: torques for wanted output accelerations, joint corrections.

Both work on an :class:`~gaitlib.control.output_state.OutputState` from either evaluation path
(NumPy or compiled); the compiled path has its own ``solve_inputs`` for the damped case.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.linalg import lapack

from gaitlib.control.output_state import OutputState

__all__ = ["joint_corrections", "solve_inputs"]

_gesv = lapack.dgesv  # LU solve without numpy.linalg.solve's ~8 µs of checks


def joint_corrections(
    out: OutputState, error: np.ndarray, rate_error: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Actuator-joint position and rate changes (10,) that cancel the output errors.

    One Newton step of inverse kinematics with the stance foot fixed: ``δy = J_y N δq_a``
    (9 × 9 on the nine joints other than the stance toe) solved for ``δy = −error``.
    """
    free = out.free_columns
    JN = out.J @ out.joint_map[:, free]
    rhs = np.empty((len(error), 2))
    rhs[:, 0], rhs[:, 1] = error, rate_error
    sol = np.linalg.solve(JN, -rhs)
    dq = np.zeros(out.joint_map.shape[1])
    dv = np.zeros_like(dq)
    dq[free], dv[free] = sol[:, 0], sol[:, 1]
    return dq, dv


def solve_inputs(
    out: OutputState,
    ydd_desired: np.ndarray,
    fixed_index: int,
    fixed_value: float,
    reference: np.ndarray | None = None,
    damping: float = 0.0,
) -> np.ndarray:
    """Actuator torques (10,) [N·m] giving ``ÿ = ydd_desired`` with one input fixed.

    With ``damping`` λ > 0 the nine free torques minimise
    ``|A u − r|² + λ² |u − u_ref|²`` instead (damped least squares about ``reference``,
    default zero): near a singular ``A`` the torques then stay near the reference instead
    of switching between the limits.

    Args:
        out: The state's output dynamics.
        ydd_desired: Desired output accelerations (9,).
        fixed_index: Actuator index (design order) whose torque is given: the stance toe.
        fixed_value: Its joint torque [N·m].
        reference: Torques to stay near when damped (10,) [N·m].
        damping: λ [(output acceleration unit)/(N·m)].
    """
    A_all = out.A
    n = A_all.shape[1]
    free = _other_indices(n, fixed_index)
    rhs = ydd_desired - out.b - A_all[:, fixed_index] * fixed_value
    A = A_all.take(free, axis=1)
    u = np.empty(n)
    if damping > 0.0:
        if reference is None:
            u_ref = np.zeros(len(free))
        else:
            u_ref = np.asarray(reference, dtype=float).take(free)
        H = A.T @ A
        H.flat[:: len(free) + 1] += damping**2
        _, _, step, info = _gesv(H, A.T @ (rhs - A @ u_ref))
        solution = u_ref + step
    else:
        _, _, solution, info = _gesv(A, rhs)
    if info != 0:
        raise np.linalg.LinAlgError("singular output dynamics: no torques give ÿ")
    u[free] = solution
    u[fixed_index] = fixed_value
    return u


@cache
def _other_indices(n: int, index: int) -> np.ndarray:
    """0 … n−1 without ``index`` (read-only; cached per call signature)."""
    others = np.array([i for i in range(n) if i != index])
    others.flags.writeable = False
    return others
