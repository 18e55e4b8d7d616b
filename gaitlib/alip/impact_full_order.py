"""The full-order impact of the design model, linearized in the sagittal ALIP state.

The impact is the optimizer's (:mod:`gaitlib.optimization.stance`) and the verifier's
(:mod:`gaitlib.verification`): rigid and plastic, at the new stance foot's flat line contact
(its velocity and the pitch and yaw rates of its sole line vanish), with the closed-chain
holonomic constraints (knee springs locked, achilles rods) holding through it::

    M(q) (v⁺ − v⁻) = Jᵀ Λ,     J v⁺ = 0,     J = [J_new contact (5); J_internal (4)]

:func:`impact_velocity` solves it with Pinocchio (no CasADi, no optimizer).

:func:`full_order_impact_jacobian` is ``∂(θ⁺, L⁺)/∂(θ⁻, L⁻)`` of that impact about a gait's
touchdown (q⁻, v⁻), sagittal, θ and L about the old and the new foot's ALIP pivot
(:mod:`gaitlib.model.pivot`). A 2-D state has many full-order lifts; the one used holds what
the gait's outputs hold through a step and what the reduced map
(:func:`~gaitlib.alip.impact.impact_jacobian`) holds:

* θ⁻ varies at fixed pendulum length r (the MPC's δr = 0) and fixed lateral CoM angle, both
  feet held by their contact rows (so the step vector P is fixed but for the feet's roll about
  their sole lines, which moves the pivots 5.8 cm above them by ~2e-4 m/rad), the pelvis
  orientation fixed, the closed chains closed: 20 rows on the 20 velocity coordinates, so
  the direction is unique;
* L⁻ varies at fixed ṙ and lateral L, with the old foot still, the chains closed, and the
  pelvis angular velocity and the swing foot's velocity (the 5 rows of its contact) fixed:
  again 20 rows, unique.

θ⁺ depends on q only and v⁺ is linear in v⁻, so the L column is exact; the θ column is a
central difference along the lift (q moved by ±ε in its tangent, v re-solved at each end), ε =
1e-4 rad: the map is smooth and its exact derivative would need ∂M/∂q and ∂J/∂q of the closed
chains. The Jacobian is ``ΔX⁺ ΔX⁻⁻¹`` over the two directions with the pre-impact changes as
achieved, so a lift that misses its target by O(ε²) costs nothing at first order.
Measured in ``docs/decisions/0303-full-order-impact-map.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gaitlib.alip.reduced_state import plane_axes, reduced_state
from gaitlib.errors import GaitlibError
from gaitlib.model.cassie import internal_constraint_residual
from gaitlib.model.pivot import alip_pivot

__all__ = [
    "FullOrderImpactJacobian",
    "contact_rows",
    "full_order_impact_jacobian",
    "impact_velocity",
]

THETA_STEP_RAD = 1e-4
"""Central-difference step of the θ column [rad] (truncation ~1e-8 relative, roundoff ~1e-11)."""
L_STEP = 1e-2
"""Step of the L column [kg·m²/s] (the map is linear in L⁻: any step is exact)."""
CONTACT_ROWS = [0, 1, 2, 4, 5]
"""Rows of a contact frame's LOCAL Jacobian that the flat line contact holds (the sole line
may roll about its own x axis), as in the verifier."""


def contact_rows(model: pin.Model, data: pin.Data, frame: str) -> NDArray[np.float64]:
    """The 5 × nv velocity rows of a flat line contact at ``frame`` (after
    ``pin.computeJointJacobians`` and ``pin.updateFramePlacements``)."""
    J = pin.getFrameJacobian(model, data, model.getFrameId(frame), pin.LOCAL)
    return J[CONTACT_ROWS]


def point_rows(model: pin.Model, data: pin.Data, frame: str, point_world) -> NDArray[np.float64]:
    """The 3 × nv rows of the world velocity of a point fixed to ``frame``'s body."""
    fid = model.getFrameId(frame)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    offset = np.asarray(point_world, dtype=float) - data.oMf[fid].translation
    return J[:3] - pin.skew(offset) @ J[3:]


def impact_velocity(
    robot, q, v_minus, new_contact_frame: str, *, point_world=None
) -> NDArray[np.float64]:
    """v⁺ of the design model's impact at ``new_contact_frame`` (module docstring).

    Args:
        robot: The :class:`~gaitlib.model.cassie.CassieModel`.
        q: Configuration at touchdown, Pinocchio layout (nq,).
        v_minus: Velocity just before, (nv,).
        new_contact_frame: The landing foot's contact frame.
        point_world: Instead of the flat foot, a point contact at this point of the landing
            foot [m] (the limit in which the reduced map's premise holds; for tests).

    Returns:
        v⁺, (nv,).
    """
    model = robot.pinocchio
    data = model.createData()
    q = np.asarray(q, dtype=float)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    if point_world is None:
        rows = contact_rows(model, data, new_contact_frame)
    else:
        rows = point_rows(model, data, new_contact_frame, point_world)
    _, J_int = internal_constraint_residual(robot, q, model, data)
    J = np.vstack([rows, J_int])
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    n, m = M.shape[0], J.shape[0]
    K = np.block([[M, -J.T], [J, np.zeros((m, m))]])
    rhs = np.concatenate([M @ np.asarray(v_minus, dtype=float), np.zeros(m)])
    return np.linalg.solve(K, rhs)[:n]


@dataclass(frozen=True)
class FullOrderImpactJacobian:
    """The linearized full-order impact at one touchdown.

    Attributes:
        jacobian: ``∂(θ⁺, L⁺)/∂(θ⁻, L⁻)``, sagittal, (2, 2).
        pre: Nominal (θ⁻ [rad], L⁻ [kg·m²/s], r⁻ [m], ṙ⁻ [m/s]) about the old pivot.
        post: Nominal (θ⁺, L⁺) about the new pivot after the full-order impact.
        step_vector_m: P = new pivot − old pivot in the plane, (P_h, P_z) [m].
        spin_L: Sagittal centroidal angular momentum k_G·y before the impact [kg·m²/s] (the
            reduced map counts it in the CoM's velocity).
    """

    jacobian: NDArray[np.float64]
    pre: tuple[float, float, float, float]
    post: tuple[float, float]
    step_vector_m: tuple[float, float]
    spin_L: float


class _Touchdown:
    """Kinematics of one touchdown: rows of the lifts and the ALIP states before and after."""

    def __init__(self, robot, old_frame: str, new_frame: str, point_contact: bool) -> None:
        self.robot, self.model = robot, robot.pinocchio
        self.data = self.model.createData()
        self.old, self.new = alip_pivot(robot, old_frame), alip_pivot(robot, new_frame)
        self.forward, self.left, self.up = plane_axes()
        self.point_contact = point_contact

    def kinematics(self, q):
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        B, B_lat = self.old.points_of(model, data)
        A, A_lat = self.new.points_of(model, data)
        return B, B_lat, A, A_lat

    def states(self, q, v):
        """(pre (θ, L) about the old pivot, post (θ, L) about the new one, P, pre state)."""
        B, B_lat, A, A_lat = self.kinematics(q)
        pre = reduced_state(self.model, self.data, q, v, B, lateral_point_world=B_lat)
        point = A if self.point_contact else None
        v_plus = impact_velocity(self.robot, q, v, self.new.contact_frame, point_world=point)
        post = reduced_state(self.model, self.data, q, v_plus, A, lateral_point_world=A_lat)
        P = (float((A - B) @ self.forward), float((A - B) @ self.up))
        return (pre.sagittal, post.sagittal), P, pre

    def rows(self, q):
        """Jacobian rows at q: the feet's contact rows, the internal ones, the old pivot's
        velocity, and those of (θ_s, r_s, θ_lat) and (L_s, ṙ_s, L_lat, k_G)."""
        model, data = self.model, self.data
        B, B_lat, _, _ = self.kinematics(q)
        out = {
            "old": contact_rows(model, data, self.old.contact_frame),
            "new": contact_rows(model, data, self.new.contact_frame),
        }
        J_B = point_rows(model, data, self.old.contact_frame, B)
        out["internal"] = internal_constraint_residual(self.robot, q, model, data)[1]
        J_com = pin.jacobianCenterOfMass(model, data, q)  # after the frame Jacobians: it
        com = data.com[0].copy()  # and the centroidal map below overwrite data's
        mass = float(data.mass[0])
        f, left, up = self.forward, self.left, self.up
        rho, rho_lat = com - B, com - B_lat
        dr = J_com - J_B  # ρ̇ as the pivot moves (only as far as the old foot's rows allow)
        h, z = rho @ f, rho @ up
        r = np.hypot(h, z)
        out["theta"] = (z * f - h * up) @ dr / r**2
        out["r"] = (h * f + z * up) @ dr / r
        y, z_lat = rho_lat @ left, rho_lat @ up
        out["theta_lat"] = (z_lat * left - y * up) @ J_com / (y * y + z_lat * z_lat)
        A_g = pin.computeCentroidalMap(model, data, q)[3:]
        out["L"] = left @ (A_g + mass * pin.skew(rho) @ J_com)
        out["rdot"] = (h * f + z * up) @ J_com / r  # about B as a fixed point (reduced_state)
        out["L_lat"] = -f @ (A_g + mass * pin.skew(rho_lat) @ J_com)
        out["spin"] = A_g
        return out

    def theta_direction(self, q):
        """Tangent of the θ lift at q: unit δθ_s; r_s, θ_lat, the feet, the chains and the
        pelvis orientation held."""
        rows = self.rows(q)
        pelvis = np.eye(self.model.nv)[3:6]
        fixed = [rows[k] for k in ("old", "new", "internal")]
        A = np.vstack([*fixed, pelvis, rows["theta"], rows["r"], rows["theta_lat"]])
        b = np.zeros(A.shape[0])
        b[-3] = 1.0
        return _solve_square(A, b, "θ lift")

    def velocity_rows(self, q, hold_spin: bool):
        """(constraint rows, held rows) of the velocity lift at q (module docstring;
        ``hold_spin`` holds the centroidal angular momentum instead of the pelvis's angular
        velocity). Held rows: the new foot (5), the spin (3), L_s, ṙ_s, L_lat."""
        rows = self.rows(q)
        fixed = np.vstack([rows["old"], rows["internal"]])
        spin = rows["spin"] if hold_spin else np.eye(self.model.nv)[3:6]
        held = np.vstack([rows["new"], spin, rows["L"], rows["rdot"], rows["L_lat"]])
        return fixed, held


def _solve_square(A, b, what: str):
    if A.shape[0] != A.shape[1] or np.linalg.cond(A) > 1e10:
        raise GaitlibError(f"full-order impact Jacobian: the {what} is singular at this touchdown")
    return np.linalg.solve(A, b)


def full_order_impact_jacobian(
    robot,
    q_minus,
    v_minus,
    old_contact_frame: str,
    new_contact_frame: str,
    *,
    point_contact: bool = False,
    hold_spin: bool = False,
) -> FullOrderImpactJacobian:
    """``∂(θ⁺, L⁺)/∂(θ⁻, L⁻)`` of the full-order impact about a touchdown (module docstring).

    Args:
        robot: The :class:`~gaitlib.model.cassie.CassieModel`.
        q_minus: Configuration at touchdown (the end of the domain), Pinocchio layout.
        v_minus: Velocity just before the impact.
        old_contact_frame: The stance foot that lifts off.
        new_contact_frame: The foot that lands.
        point_contact: A point impulse at the new pivot instead of the flat foot, and
        hold_spin: the lift holds the centroidal angular momentum instead of the pelvis
            angular velocity: with both, the full-order map is the reduced one (tests).

    Raises:
        GaitlibError: A lift is singular at this touchdown.
    """
    q0 = np.asarray(q_minus, dtype=float)
    v0 = np.asarray(v_minus, dtype=float)
    touchdown = _Touchdown(robot, old_contact_frame, new_contact_frame, point_contact)
    model = touchdown.model

    def lifted_velocity(q, targets):
        fixed, held = touchdown.velocity_rows(q, hold_spin)
        A = np.vstack([fixed, held])
        return _solve_square(A, np.concatenate([np.zeros(fixed.shape[0]), targets]), "L lift")

    _, held0 = touchdown.velocity_rows(q0, hold_spin)
    targets = held0 @ v0
    L_index = held0.shape[0] - 3  # rows: swing (5), spin (3), L, ṙ, L_lat
    t = touchdown.theta_direction(q0)
    columns = []
    for direction in ("theta", "L"):
        ends = []
        for sign in (1.0, -1.0):
            if direction == "theta":
                q = pin.integrate(model, q0, sign * THETA_STEP_RAD * t)
                v = lifted_velocity(q, targets)
            else:
                q = q0
                shifted = targets.copy()
                shifted[L_index] += sign * L_STEP
                v = lifted_velocity(q, shifted)
            (pre, post), _, _ = touchdown.states(q, v)
            ends.append(np.array([pre.theta_rad, pre.L, post.theta_rad, post.L]))
        columns.append(ends[0] - ends[1])
    delta = np.array(columns).T  # rows θ⁻, L⁻, θ⁺, L⁺; one column per direction
    jacobian = delta[2:] @ np.linalg.inv(delta[:2])
    (pre, post), P, _ = touchdown.states(q0, v0)
    momentum = pin.computeCentroidalMomentum(model, touchdown.data, q0, v0)
    return FullOrderImpactJacobian(
        jacobian=jacobian,
        pre=(pre.theta_rad, pre.L, pre.r_m, pre.rdot_mps),
        post=(post.theta_rad, post.L),
        step_vector_m=P,
        spin_L=float(np.asarray(momentum.angular) @ touchdown.left),
    )
