"""Symbolic kernels of the controller's tick: the output dynamics and the torque solve.

The numbers :class:`gaitlib.control.output_dynamics.OutputDynamics` computes with Pinocchio,
built once as named :class:`casadi.Function`\\ s so that :mod:`gaitlib.control.compiled` can
generate C code for them. Inputs are the controller's free-flyer state (Pinocchio layout: ``q``
(21,) with the quaternion ``x y z w``, ``v`` (20,) with the base twist in the pelvis frame); the
functions convert to the Euler layout of :mod:`gaitlib.model.symbolic` inside, where the
dynamics are built (``v_e = T v``, ``T = diag(R, E⁻¹, I)``), and return Jacobian rows in the
Pinocchio velocity coordinates again.

The definitions (outputs, the nine contact/spring/closure constraints, the pelvis Euler rows
without their ``d(E⁻¹)/dt ω`` term) are those of the NumPy module's docstring; the tests hold
both paths to 1e-9. The mass matrix is a composite-rigid-body pass in world coordinates; the
constrained elimination uses its sparse ``LᵀDL`` factorization (Featherstone's LTDL: the tree
has no fill-in) through ``P M⁻¹ Q = (L⁻ᵀPᵀ)ᵀ D⁻¹ (L⁻ᵀQ)``, then a dense ``LDLᵀ`` of the 9 × 9
``K = J_c M⁻¹ J_cᵀ``. Why: see ``docs/decisions/0101-compiled-tick.md``.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from gaitlib.model.cassie import N_BASE, CassieModel
from gaitlib.model.outputs import N_OUTPUTS
from gaitlib.model.symbolic import SymbolicModel
from gaitlib.side import SIDES, Side

__all__ = ["OUTPUT_FIELDS", "ControllerKernels"]

# Outputs of ``output_dynamics_<side>`` in order: (name, shape). Matrices are column-major
# (CasADi's layout); the loader reshapes them with order="F".
OUTPUT_FIELDS: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("y", (N_OUTPUTS,)),
    ("dy", (N_OUTPUTS,)),
    ("A", (N_OUTPUTS, 10)),
    ("b", (N_OUTPUTS,)),
    ("J", (N_OUTPUTS, 20)),
    ("drift", (N_OUTPUTS,)),
    ("stance_fixed_rows", (11, 20)),
    ("stance_point_velocity_world_mps", (3,)),
    ("stance_sole_low_m", ()),
    ("swing_sole_low_m", ()),
    ("stance_point_world_m", (3,)),
    ("swing_point_world_m", (3,)),
    ("stance_rotation", (3, 3)),
    ("com_world_m", (3,)),
    ("stance_pitch_rate_radps", ()),
    ("swing_heading_rad", ()),
    ("com_velocity_world_mps", (3,)),
    ("angular_momentum_about_com", (3,)),
)


def _ltdl(M: ca.SX, parent: list[int]) -> tuple[list[list], list]:
    """Featherstone's ``M = Lᵀ D L`` of a tree-structured mass matrix (no fill-in).

    Returns ``(L, D)``: ``L[k][i]`` for each ancestor ``i`` of ``k`` (a dict per row), ``D[k]``.
    """
    n = M.shape[0]
    H = [{j: M[k, j] for j in [*_ancestors(k, parent), k]} for k in range(n)]
    for k in reversed(range(n)):
        i = parent[k]
        while i >= 0:
            a = H[k][i] / H[k][k]
            j = i
            while j >= 0:
                H[i][j] = H[i][j] - H[k][j] * a
                j = parent[j]
            H[k][i] = a
            i = parent[i]
    D = [H[k][k] for k in range(n)]
    L = [{i: H[k][i] for i in _ancestors(k, parent)} for k in range(n)]
    return L, D


def _ancestors(k: int, parent: list[int]) -> list[int]:
    out, i = [], parent[k]
    while i >= 0:
        out.append(i)
        i = parent[i]
    return out


def _ltdl_half_solve(L: list[dict], rhs: list) -> list:
    """``L⁻ᵀ rhs`` for one column (a list of SX scalars), ``L`` from :func:`_ltdl`.

    With ``M = Lᵀ D L``, ``P M⁻¹ Q = (L⁻ᵀ Pᵀ)ᵀ D⁻¹ (L⁻ᵀ Q)``: one triangular pass per column,
    and a column that is zero outside a leg and the base stays so (the tree has no fill-in).
    """
    x = list(rhs)
    for i in reversed(range(len(x))):
        for j, lij in L[i].items():
            x[j] = x[j] - lij * x[i]
    return x


def _spd_solve(K: ca.SX, R: ca.SX) -> ca.SX:
    """``K⁻¹ R`` for a dense symmetric positive definite ``K`` (symbolic ``LDLᵀ``)."""
    n = K.shape[0]
    L = [[None] * n for _ in range(n)]
    D = [None] * n
    for j in range(n):
        D[j] = K[j, j] - sum((L[j][k] ** 2 * D[k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, n):
            s = K[i, j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), ca.SX(0))
            L[i][j] = s / D[j]
    columns = []
    for c in range(R.shape[1]):
        z = [R[i, c] for i in range(n)]
        for i in range(n):
            z[i] = z[i] - sum((L[i][k] * z[k] for k in range(i)), ca.SX(0))
        z = [z[i] / D[i] for i in range(n)]
        for i in reversed(range(n)):
            z[i] = z[i] - sum((L[k][i] * z[k] for k in range(i + 1, n)), ca.SX(0))
        columns.append(ca.vertcat(*z))
    return ca.horzcat(*columns)


class ControllerKernels:
    """Named CasADi functions of the walking controller's tick (built lazily, cached).

    Args:
        robot: The design model.
    """

    def __init__(self, robot: CassieModel) -> None:
        self.robot = robot
        self.symbolic = SymbolicModel(robot)
        self.parent = [joint.parent for joint in self.symbolic.chain]
        model = robot.pinocchio
        desc = robot.description
        self.contact_frames = {s: desc.contact(s.value).frame for s in SIDES}
        self.sole_frames = {
            s: (desc.contact(s.value).toe_frame, desc.contact(s.value).heel_frame) for s in SIDES
        }
        self.closure_frames = [(c.frame_a, c.frame_b) for c in desc.closures]
        self.actuator_indices = np.asarray(robot.actuator_indices, dtype=int)
        self.nq, self.nv = model.nq, model.nv

    # --- state conversion --------------------------------------------------------------------
    @staticmethod
    def _euler_state(q: ca.SX, v: ca.SX):
        """Euler-layout ``(q_e, v_e)``, ``R``, ``E⁻¹``, ``(pitch, roll)``, ``Ṫ v`` of the base."""
        qx, qy, qz, qw = q[3], q[4], q[5], q[6]
        norm = ca.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
        xx, yy, zz, xy, xz, yz = qx * qx, qy * qy, qz * qz, qx * qy, qx * qz, qy * qz
        wx, wy, wz = qw * qx, qw * qy, qw * qz
        R = ca.vertcat(
            ca.horzcat(1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)),
            ca.horzcat(2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)),
            ca.horzcat(2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)),
        )
        yaw = ca.atan2(R[1, 0], R[0, 0])
        pitch = ca.atan2(-R[2, 0], ca.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2))
        roll = ca.atan2(R[2, 1], R[2, 2])
        cp, sp, cr, sr = ca.cos(pitch), ca.sin(pitch), ca.cos(roll), ca.sin(roll)
        # Euler rates (yaw, pitch, roll) from the body angular velocity: E⁻¹ of cassie.py's E.
        E_inv = ca.vertcat(
            ca.horzcat(0, sr / cp, cr / cp),
            ca.horzcat(0, cr, -sr),
            ca.horzcat(1, sp * sr / cp, sp * cr / cp),
        )
        v_lin, omega = v[0:3], v[3:6]
        rates = E_inv @ omega
        q_e = ca.vertcat(q[0:3], yaw, pitch, roll, q[7:])
        v_e = ca.vertcat(R @ v_lin, rates, v[6:])
        # d/dt (E⁻¹) ω = −E⁻¹ Ė (Euler rates), Ė from cassie.to_pinocchio_state.
        dp, dr = rates[1], rates[2]
        dE = ca.vertcat(
            ca.horzcat(-cp * dp, 0, 0),
            ca.horzcat(-sp * sr * dp + cp * cr * dr, -sr * dr, 0),
            ca.horzcat(-sp * cr * dp - cp * sr * dr, -cr * dr, 0),
        )
        dEinv_omega = -E_inv @ (dE @ rates)
        Tdot_v = ca.vertcat(R @ ca.cross(omega, v_lin), dEinv_omega, ca.SX.zeros(14))
        return q_e, v_e, R, E_inv, Tdot_v

    # --- the output dynamics -----------------------------------------------------------------
    def output_dynamics(self, stance: Side | str) -> ca.Function:
        """``output_dynamics_<side>(q, v)`` → the fields of :data:`OUTPUT_FIELDS`."""
        return self._output_functions[Side.of(stance)]

    @cached_property
    def _output_functions(self) -> dict[Side, ca.Function]:
        return {side: self._build_output_dynamics(side) for side in SIDES}

    def _frame(self, forward, name: str):
        """World ``(p, R, v, ω, a, α)`` of a frame; ``a``, ``α`` at zero joint acceleration."""
        R_w, p_w, vel, acc = forward
        body, R_f, t_f = self.symbolic._frames[name]
        R_b, (v_lin, v_ang), (a_lin, a_ang) = R_w[body], vel[body], acc[body]
        t = ca.DM(t_f)
        v_f = v_lin + ca.cross(v_ang, t)
        a_f = a_lin + ca.cross(a_ang, t) + ca.cross(v_ang, v_f)
        return (
            p_w[body] + R_b @ t,
            R_b @ ca.DM(R_f),
            R_b @ v_f,
            R_b @ v_ang,
            R_b @ a_f,
            R_b @ a_ang,
        )

    def _build_output_dynamics(self, side: Side) -> ca.Function:
        robot, sym, n = self.robot, self.symbolic, self.nv
        q_e, v_e = ca.SX.sym("q_e", n), ca.SX.sym("v_e", n)
        forward = sym._forward(q_e, v_e, None, gravity=False)
        stance = self._frame(forward, self.contact_frames[side])
        swing = self._frame(forward, self.contact_frames[side.other])
        p_st, R_st, v_st, w_st, a_st, al_st = stance
        p_sw, R_sw, v_sw, w_sw, a_sw, al_sw = swing

        # Rows (velocity expressions, linear in v_e) and their drifts at zero q̈_e, in the
        # layout of output_dynamics.py's W: roll, 5 contact rows, 2 shins, 2 closures, toe,
        # then the nine outputs.
        rows, drifts = [], []
        local_v, local_w = R_st.T @ v_st, R_st.T @ w_st
        local_a, local_al = R_st.T @ a_st, R_st.T @ al_st
        rows += [local_w[0], local_v[0], local_v[1], local_v[2], local_w[1], local_w[2]]
        drifts += [0, local_a[0], local_a[1], local_a[2], local_al[1], local_al[2]]
        for s in SIDES:
            rows.append(v_e[robot.index(s.joint("shin"))])
            drifts.append(0)
        for fa, fb in self.closure_frames:
            pa, _, va, _, aa, _ = self._frame(forward, fa)
            pb, _, vb, _, ab, _ = self._frame(forward, fb)
            d, dd, ddd = pa - pb, va - vb, aa - ab
            r = ca.norm_2(d)
            rows.append(ca.dot(d, dd) / r)
            drifts.append((ca.dot(d, ddd) + ca.dot(dd, dd) - ca.dot(d, dd) ** 2 / r**2) / r)
        rows.append(v_e[robot.index(side.joint("foot"))])
        drifts.append(0)

        # Outputs. Pelvis roll/pitch: Euler coordinates; their NumPy rows are E⁻¹ ω, whose
        # acceleration leaves out d(E⁻¹)/dt ω: the drift here removes that term likewise.
        pitch, roll = q_e[4], q_e[5]
        com, v_com, a_com, momentum = self._centroidal(forward)
        yaw_st = robot.index(side.joint("hip-yaw"))
        yaw_sw = robot.index(side.other.joint("hip-yaw"))
        x_sw = R_sw[:, 0]
        c_sw = ca.sqrt(x_sw[0] ** 2 + x_sw[1] ** 2)
        swing_pitch = ca.atan2(x_sw[2], c_sw)
        dx_sw = ca.cross(w_sw, x_sw)
        ddx_sw = ca.cross(al_sw, x_sw) + ca.cross(w_sw, dx_sw)
        dpitch_sw = dx_sw[2] / c_sw
        y = ca.vertcat(
            roll,
            pitch,
            q_e[yaw_st],
            q_e[yaw_sw],
            com[2] - p_st[2],
            p_sw - p_st,
            swing_pitch,
        )
        rows += [
            v_e[5],
            v_e[4],
            v_e[yaw_st],
            v_e[yaw_sw],
            v_com[2] - v_st[2],
            v_sw[0] - v_st[0],
            v_sw[1] - v_st[1],
            v_sw[2] - v_st[2],
            dpitch_sw,
        ]
        drifts += [
            0,  # the −d(E⁻¹)/dt ω terms: added below, in free-flyer terms
            0,
            0,
            0,
            a_com[2] - a_st[2],
            a_sw[0] - a_st[0],
            a_sw[1] - a_st[1],
            a_sw[2] - a_st[2],
            (ddx_sw[2] + ca.sin(swing_pitch) * dpitch_sw**2) / c_sw,
        ]
        W_e = ca.jacobian(ca.vertcat(*rows), v_e)  # the rows are linear in v_e
        drift_e = ca.vertcat(*drifts)
        dy = W_e[11:20, :] @ v_e

        # Constrained dynamics in the Euler layout (see output_dynamics.py's docstring).
        Ry = self.constrained(forward, q_e, v_e, W_e[1:10, :], drift_e[1:10], W_e[11:20, :])
        A = Ry[:, 0:-1]
        b = Ry[:, -1] + drift_e[11:20]

        # Sole low points: contact z + the lower of the toe and heel offsets.
        sole = []
        for s, (p, R) in ((side, (p_st, R_st)), (side.other, (p_sw, R_sw))):
            heights = [(R @ ca.DM(self._offset(s, f)))[2] for f in self.sole_frames[s]]
            sole.append(p[2] + ca.fmin(heights[0], heights[1]))
        values = {
            "y": y,
            "dy": dy,
            "A": A,
            "b": b,
            "J": W_e,  # all 20 rows, converted below
            "drift": drift_e,
            "stance_point_velocity_world_mps": v_st,
            "stance_sole_low_m": sole[0],
            "swing_sole_low_m": sole[1],
            "stance_point_world_m": p_st,
            "swing_point_world_m": p_sw,
            "stance_rotation": R_st,
            "com_world_m": com,
            "stance_pitch_rate_radps": local_w[1],
            "swing_heading_rad": ca.atan2(x_sw[1], x_sw[0]),
            "com_velocity_world_mps": v_com,
            "angular_momentum_about_com": momentum,
        }
        names = list(values)
        inner = ca.Function("euler", [q_e, v_e], list(values.values()))

        # Back to the free-flyer state: q_e(q), v_e = T v; rows J_e T, drifts + J_e Ṫ v.
        q = ca.SX.sym("q", self.nq)
        v = ca.SX.sym("v", self.nv)
        q_ff, v_ff, R_base, E_inv, Tdot_v = self._euler_state(q, v)
        values = dict(zip(names, inner(q_ff, v_ff), strict=True))
        W_e, drift_e = values["J"], values["drift"]
        pelvis = ca.SX.zeros(N_OUTPUTS)
        pelvis[0], pelvis[1] = -Tdot_v[5], -Tdot_v[4]
        T = ca.diagcat(R_base, E_inv, ca.SX.eye(n - N_BASE))
        W = W_e @ T
        drift = drift_e + W_e @ Tdot_v
        values["b"] = values["b"] + pelvis
        values["J"], values["drift"] = W[11:20, :], drift[11:20] + pelvis
        values["stance_fixed_rows"] = W[0:11, :]
        names = [name for name, _ in OUTPUT_FIELDS]
        outputs = [ca.densify(ca.SX(values[name])) for name in names]
        return ca.Function(
            f"output_dynamics_{side.value}", [q, v], outputs, ["q", "v"], names, {"cse": True}
        )

    def constrained(self, forward, q_e, v_e, Jc, drift_c, Jy) -> ca.SX:
        """``[A | b − drift_y]`` of ``ÿ = A u + b`` under the constraints ``J_c q̈ + drift_c = 0``
        (Euler layout): ``J_y M⁻¹ [B | −h] − J_y M⁻¹ J_cᵀ K⁻¹ (J_c M⁻¹ [B | −h] + [0 | drift_c])``.
        """
        n = self.nv
        M = self._mass_matrix(forward)
        h = self.symbolic.bias(q_e, v_e)
        B = np.zeros((n, len(self.actuator_indices)))
        B[self.actuator_indices, np.arange(len(self.actuator_indices))] = 1.0
        n_c, n_y = Jc.shape[0], Jy.shape[0]
        Y, D_inv = self._half_solve(M, ca.horzcat(Jc.T, Jy.T, ca.DM(B), -h))
        Yc, Yy, Yu = Y[:, :n_c], Y[:, n_c : n_c + n_y], Y[:, n_c + n_y :]
        Yc_scaled = Yc * ca.repmat(D_inv, 1, n_c)
        Yy_scaled = Yy * ca.repmat(D_inv, 1, n_y)
        Rc = Yc_scaled.T @ Yu + ca.horzcat(ca.SX.zeros(n_c, B.shape[1]), drift_c)
        K, R_sym = ca.SX.sym("K", n_c, n_c), ca.SX.sym("R", n_c, Rc.shape[1])
        Z = ca.Function("spd_solve", [K, R_sym], [_spd_solve(K, R_sym)])(Yc_scaled.T @ Yc, Rc)
        return Yy_scaled.T @ Yu - (Yy_scaled.T @ Yc) @ Z

    def _offset(self, side: Side, frame: str) -> np.ndarray:
        """A sole point in ``side``'s contact frame (both frames on the foot body) [m]."""
        body_c, R_c, t_c = self.symbolic._frames[self.contact_frames[side]]
        body_f, _, t_f = self.symbolic._frames[frame]
        if body_f != body_c:
            raise ValueError(f"sole frame {frame!r} is not on its contact frame's body")
        return R_c.T @ (t_f - t_c)

    def _centroidal(self, forward):
        """CoM, its velocity and acceleration (q̈ = 0) and the angular momentum about it."""
        R_w, p_w, vel, acc = forward
        mass = self.symbolic.total_mass
        com = v_com = a_com = ca.DM.zeros(3)
        bodies = []
        for joint, R, p, (v_lin, v_ang), (a_lin, a_ang) in zip(
            self.symbolic.chain, R_w, p_w, vel, acc, strict=True
        ):
            if joint.mass == 0.0:
                continue
            c = ca.DM(joint.com)
            v_c = v_lin + ca.cross(v_ang, c)
            a_c = a_lin + ca.cross(a_ang, c) + ca.cross(v_ang, v_c)
            c_w, v_w, w_w = p + R @ c, R @ v_c, R @ v_ang
            com = com + joint.mass * c_w
            v_com = v_com + joint.mass * v_w
            a_com = a_com + joint.mass * (R @ a_c)
            bodies.append((joint, R, c_w, v_w, w_w))
        com, v_com, a_com = com / mass, v_com / mass, a_com / mass
        L = ca.DM.zeros(3)
        for joint, R, c_w, v_w, w_w in bodies:
            L = L + R @ ca.DM(joint.inertia) @ (R.T @ w_w)
            L = L + joint.mass * ca.cross(c_w - com, v_w - v_com)
        return com, v_com, a_com, L

    def _mass_matrix(self, forward) -> ca.SX:
        """``M(q)`` by the composite-rigid-body algorithm in world coordinates, armature added.

        Spatial quantities about the world origin: a body's inertia is its mass ``m``, first
        moment ``h = m c`` and rotational inertia ``I_O`` about the origin, and the composite
        inertia of a subtree is their plain sum; ``M_ij = S_jᵀ (I_c,i S_i)`` for ``j`` an
        ancestor of ``i``, with the motion subspace ``S = (axis, p × axis)`` (revolute) or
        ``(0, axis)`` (prismatic) in world axes.
        """
        R_w, p_w, _, _ = forward
        chain, n = self.symbolic.chain, self.nv
        composite = []
        for joint, R, p in zip(chain, R_w, p_w, strict=True):
            if joint.mass == 0.0:
                composite.append((0.0, ca.DM.zeros(3), ca.DM.zeros(3, 3)))
                continue
            c = p + R @ ca.DM(joint.com)
            I_c = R @ ca.DM(joint.inertia) @ R.T
            I_o = I_c + joint.mass * (ca.dot(c, c) * ca.DM.eye(3) - c @ c.T)
            composite.append((joint.mass, joint.mass * c, I_o))
        for i in reversed(range(n)):
            k = chain[i].parent
            if k >= 0:
                m, h, I_o = composite[k]
                composite[k] = (m + composite[i][0], h + composite[i][1], I_o + composite[i][2])
        subspace = []
        for joint, R, p in zip(chain, R_w, p_w, strict=True):
            axis = R @ ca.DM(joint.axis)
            if joint.revolute:
                subspace.append((axis, ca.cross(p, axis)))
            else:
                subspace.append((ca.DM.zeros(3), axis))
        M = ca.SX.zeros(n, n)
        for i in range(n):
            m, h, I_o = composite[i]
            w, v = subspace[i]
            # Force of the composite body moving with S_i: (angular about O, linear).
            f_ang = I_o @ w + ca.cross(h, v)
            f_lin = m * v - ca.cross(h, w)
            j = i
            while j >= 0:
                wj, vj = subspace[j]
                M[i, j] = M[j, i] = ca.dot(wj, f_ang) + ca.dot(vj, f_lin)
                j = chain[j].parent
            M[i, i] = M[i, i] + float(self.robot.armature[i])
        return M

    def _half_solve(self, M: ca.SX, rhs: ca.SX) -> tuple[ca.SX, ca.SX]:
        """``(L⁻ᵀ rhs, D⁻¹)`` of ``M = Lᵀ D L`` (:func:`_ltdl`), column by column."""
        column = self._half_solve_function
        parts = [column(M, rhs[:, c]) for c in range(rhs.shape[1])]
        return ca.horzcat(*(p[0] for p in parts)), parts[0][1]

    @cached_property
    def _half_solve_function(self) -> ca.Function:
        """:meth:`_half_solve` of one column, built on plain symbols (Python-level scalar
        operations on long expressions are slow) and called on the expressions."""
        n = self.nv
        M = ca.SX.sym("M", n, n)
        rhs = ca.SX.sym("rhs", n)
        L, D = _ltdl(M, self.parent)
        y = ca.vertcat(*_ltdl_half_solve(L, [rhs[i] for i in range(n)]))
        return ca.Function("ltdl_half_solve", [M, rhs], [y, 1 / ca.vertcat(*D)])

    # --- the torque solve --------------------------------------------------------------------
    def solve_inputs(self, fixed_index: int) -> ca.Function:
        """``solve_inputs_<k>(A, b, ydd, fixed_value, reference, damping)`` → ``u`` (10,).

        The damped least squares of ``OutputDynamics.solve_inputs`` (λ > 0) with actuator
        ``k`` fixed: ``u_free = u_ref + (AᵀA + λ²I)⁻¹ Aᵀ (r − A u_ref)``.
        """
        n_u = len(self.actuator_indices)
        A = ca.SX.sym("A", N_OUTPUTS, n_u)
        b = ca.SX.sym("b", N_OUTPUTS)
        ydd = ca.SX.sym("ydd", N_OUTPUTS)
        fixed = ca.SX.sym("fixed_value")
        ref = ca.SX.sym("reference", n_u)
        lam = ca.SX.sym("damping")
        free = [i for i in range(n_u) if i != fixed_index]
        Af = A[:, free]
        r = ydd - b - A[:, fixed_index] * fixed
        H = Af.T @ Af + lam**2 * ca.SX.eye(len(free))
        step = _spd_solve(H, Af.T @ (r - Af @ ref[free]))
        u = [None] * n_u
        for k, i in enumerate(free):
            u[i] = ref[i] + step[k]
        u[fixed_index] = fixed
        return ca.Function(
            f"solve_inputs_{fixed_index}",
            [A, b, ydd, fixed, ref, lam],
            [ca.cse(ca.vertcat(*u))],
            ["A", "b", "ydd", "fixed_value", "reference", "damping"],
            ["u"],
        )
