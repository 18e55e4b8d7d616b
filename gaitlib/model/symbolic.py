"""Symbolic (CasADi) rigid-body dynamics and kinematics of the design model.

The PyPI ``pin`` wheel has no ``pinocchio.casadi``, so the recursive algorithms are written here
in CasADi ``SX`` over the Pinocchio model's own data: joint placements, axes and body inertias.
The model is the Euler layout of :mod:`gaitlib.model.cassie` (base as six 1-DoF joints), so
every joint is a 1-DoF revolute or prismatic joint and ``v = dq/dt``.

Every quantity is a named :class:`casadi.Function` built once and cached on the
:class:`SymbolicModel`; callers pass numbers or symbols (``SX``/``MX``) and get the same graph.
Conventions: positions [m] and velocities in the world frame; spatial quantities ``(linear,
angular)``; Jacobians are ``LOCAL_WORLD_ALIGNED`` (frame origin velocity and angular velocity,
both in world axes) unless the name says ``local``.

The choice of writing these algorithms rather than adopting adam-robotics is recorded with its
measurements in ``docs/decisions/0001-symbolic-dynamics.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import pinocchio as pin

from gaitlib.model.cassie import N_BASE, CassieModel
from gaitlib.units import GRAVITY_MPS2

GRAVITY = GRAVITY_MPS2  # [m/s²] (gaitlib.units: Pinocchio's default model.gravity magnitude)


@dataclass(frozen=True)
class _Joint:
    parent: int  # index into the chain, -1 for the world
    rotation: np.ndarray  # placement in the parent body frame at q = 0
    translation: np.ndarray
    axis: np.ndarray  # unit axis in the body frame
    revolute: bool
    mass: float
    com: np.ndarray  # body CoM in the body frame
    inertia: np.ndarray  # rotational inertia about the CoM in the body frame


def _skew(v):
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def _axis_rotation(axis: np.ndarray, angle):
    """Rodrigues' formula for a unit ``axis`` (numbers) and a symbolic ``angle``."""
    K = ca.DM(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.DM.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * (K @ K)


def _chain(robot: CassieModel) -> list[_Joint]:
    """The Euler-layout kinematic chain: six base joints, then the URDF joints."""
    model = robot.pinocchio
    chain: list[_Joint] = []
    zero = np.zeros(3)
    base_axes = [np.eye(3)[i] for i in range(3)] + [np.eye(3)[2], np.eye(3)[1], np.eye(3)[0]]
    for i, axis in enumerate(base_axes):
        last = i == N_BASE - 1
        inertia = model.inertias[1]
        chain.append(
            _Joint(
                parent=i - 1,
                rotation=np.eye(3),
                translation=zero,
                axis=axis,
                revolute=i >= 3,
                mass=float(inertia.mass) if last else 0.0,
                com=np.array(inertia.lever) if last else zero,
                inertia=np.array(inertia.inertia) if last else np.zeros((3, 3)),
            )
        )
    for jid in range(2, model.njoints):
        joint = model.joints[jid]
        shortname = joint.shortname()
        if shortname in ("JointModelRX", "JointModelRY", "JointModelRZ"):
            axis = np.eye(3)["XYZ".index(shortname[-1])]
        elif shortname == "JointModelRevoluteUnaligned":
            axis = np.array(joint.extract().axis, dtype=float)
        else:  # pragma: no cover - the converter emits only revolute joints
            raise NotImplementedError(f"joint type {shortname} is not supported")
        parent_jid = model.parents[jid]
        placement = model.jointPlacements[jid]
        inertia = model.inertias[jid]
        chain.append(
            _Joint(
                parent=N_BASE - 1 if parent_jid == 1 else N_BASE + parent_jid - 2,
                rotation=np.array(placement.rotation),
                translation=np.array(placement.translation),
                axis=axis,
                revolute=True,
                mass=float(inertia.mass),
                com=np.array(inertia.lever),
                inertia=np.array(inertia.inertia),
            )
        )
    return chain


class SymbolicModel:
    """Named CasADi functions of the design model (Euler layout, ``n = 20``).

    All functions are built lazily on first use and cached.
    """

    def __init__(self, robot: CassieModel) -> None:
        self.robot = robot
        self.n = robot.nv
        self.chain = _chain(robot)
        self.armature = ca.DM(robot.armature)
        self._frame_cache: dict[tuple[str, str], ca.Function] = {}
        model = robot.pinocchio
        # Frame -> (chain index of its parent body, placement rotation, translation).
        self._frames: dict[str, tuple[int, np.ndarray, np.ndarray]] = {}
        for frame in model.frames:
            jid = frame.parentJoint
            if jid == 0:
                continue
            body = N_BASE - 1 if jid == 1 else N_BASE + jid - 2
            self._frames[frame.name] = (
                body,
                np.array(frame.placement.rotation),
                np.array(frame.placement.translation),
            )

    # --- building blocks ---------------------------------------------------------------------
    def _forward(self, q, v=None, a=None, gravity: bool = True):
        """Body poses in the world and, if given, body-frame spatial velocity/acceleration.

        With ``gravity`` the base is given the acceleration ``+g`` (the RNEA trick); without it
        the accelerations are the bodies' true spatial accelerations.
        """
        R_w, p_w, vel, acc = [], [], [], []
        gravity_acc = ca.DM([0, 0, GRAVITY]) if gravity else ca.DM.zeros(3)
        for i, joint in enumerate(self.chain):
            if joint.revolute:
                R_j = _axis_rotation(joint.axis, q[i])
                t_j = ca.DM.zeros(3)
            else:
                R_j = ca.DM.eye(3)
                t_j = ca.DM(joint.axis) * q[i]
            R_local = ca.DM(joint.rotation) @ R_j
            t_local = ca.DM(joint.translation) + ca.DM(joint.rotation) @ t_j
            if joint.parent < 0:
                R_parent, p_parent = ca.DM.eye(3), ca.DM.zeros(3)
            else:
                R_parent, p_parent = R_w[joint.parent], p_w[joint.parent]
            R_w.append(R_parent @ R_local)
            p_w.append(p_parent + R_parent @ t_local)
            if v is None:
                continue
            S_lin = ca.DM.zeros(3) if joint.revolute else ca.DM(joint.axis)
            S_ang = ca.DM(joint.axis) if joint.revolute else ca.DM.zeros(3)
            if joint.parent < 0:
                v_lin_p, v_ang_p = ca.DM.zeros(3), ca.DM.zeros(3)
                a_lin_p, a_ang_p = gravity_acc, ca.DM.zeros(3)
            else:
                (v_lin_p, v_ang_p), (a_lin_p, a_ang_p) = vel[joint.parent], acc[joint.parent]
            Rt = R_local.T
            # Motion transform parent -> child: (R^T (v - t x w), R^T w).
            v_lin = Rt @ (v_lin_p - ca.cross(t_local, v_ang_p)) + S_lin * v[i]
            v_ang = Rt @ v_ang_p + S_ang * v[i]
            a_lin = Rt @ (a_lin_p - ca.cross(t_local, a_ang_p))
            a_ang = Rt @ a_ang_p
            if a is not None:
                a_lin = a_lin + S_lin * a[i]
                a_ang = a_ang + S_ang * a[i]
            # + v x (S qdot): spatial cross product of motion vectors.
            sv_lin, sv_ang = S_lin * v[i], S_ang * v[i]
            a_lin = a_lin + ca.cross(v_ang, sv_lin) + ca.cross(v_lin, sv_ang)
            a_ang = a_ang + ca.cross(v_ang, sv_ang)
            vel.append((v_lin, v_ang))
            acc.append((a_lin, a_ang))
        return R_w, p_w, vel, acc

    def frame_motion(self, q, v, a, name: str):
        """Symbolic motion of frame ``name``: position, rotation and their derivatives.

        Computed by forward recursion (no symbolic differentiation), so the expressions stay
        small. Returns ``(p, R, p_dot, omega, p_ddot, omega_dot)``, all in world axes;
        ``p_ddot`` is the classical acceleration of the frame origin.
        """
        body, R_f, t_f = self._frames[name]
        R_w, p_w, vel, acc = self._forward(q, v, a, gravity=False)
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

    def _frame_pose(self, q, name: str):
        body, R_f, t_f = self._frames[name]
        R_w, p_w, _, _ = self._forward(q)
        return R_w[body] @ ca.DM(R_f), p_w[body] + R_w[body] @ ca.DM(t_f)

    def _symbols(self):
        return ca.SX.sym("q", self.n), ca.SX.sym("v", self.n), ca.SX.sym("a", self.n)

    # --- dynamics ----------------------------------------------------------------------------
    @cached_property
    def inverse_dynamics(self) -> ca.Function:
        """``tau = ID(q, v, a)``: joint torques [N·m] (RNEA with gravity and armature)."""
        q, v, a = self._symbols()
        _, _, vel, acc = self._forward(q, v, a)
        forces = []
        for joint, (v_lin, v_ang), (a_lin, a_ang) in zip(self.chain, vel, acc, strict=True):
            m, c, Ic = joint.mass, ca.DM(joint.com), ca.DM(joint.inertia)
            # Momentum about the body origin and its rate (f = I a + v x* I v).
            h_lin = m * (v_lin + ca.cross(v_ang, c))
            h_ang = Ic @ v_ang + ca.cross(c, h_lin)
            f_lin = m * (a_lin + ca.cross(a_ang, c))
            f_ang = Ic @ a_ang + ca.cross(c, f_lin)
            f_lin = f_lin + ca.cross(v_ang, h_lin)
            f_ang = f_ang + ca.cross(v_ang, h_ang) + ca.cross(v_lin, h_lin)
            forces.append([f_lin, f_ang])
        tau = [None] * self.n
        for i in reversed(range(self.n)):
            joint = self.chain[i]
            f_lin, f_ang = forces[i]
            tau[i] = ca.dot(ca.DM(joint.axis), f_ang if joint.revolute else f_lin)
            if joint.parent >= 0:
                if joint.revolute:
                    R_local = ca.DM(joint.rotation) @ _axis_rotation(joint.axis, q[i])
                    t_local = ca.DM(joint.translation)
                else:
                    R_local = ca.DM(joint.rotation)
                    t_local = ca.DM(joint.translation) + ca.DM(joint.rotation) @ (
                        ca.DM(joint.axis) * q[i]
                    )
                pf_lin = R_local @ f_lin
                pf_ang = R_local @ f_ang + ca.cross(t_local, pf_lin)
                forces[joint.parent][0] = forces[joint.parent][0] + pf_lin
                forces[joint.parent][1] = forces[joint.parent][1] + pf_ang
        tau = ca.vertcat(*tau) + self.armature * a
        return ca.Function("inverse_dynamics", [q, v, a], [ca.cse(tau)], ["q", "v", "a"], ["tau"])

    @cached_property
    def bias(self) -> ca.Function:
        """``h(q, v)``: Coriolis, centrifugal and gravity torques [N·m] (``ID(q, v, 0)``)."""
        q, v, _ = self._symbols()
        h = self.inverse_dynamics(q, v, ca.DM.zeros(self.n))
        return ca.Function("bias", [q, v], [ca.cse(h)], ["q", "v"], ["h"])

    @cached_property
    def gravity(self) -> ca.Function:
        """``g(q)``: gravity torques [N·m]."""
        q, _, _ = self._symbols()
        g = self.inverse_dynamics(q, ca.DM.zeros(self.n), ca.DM.zeros(self.n))
        return ca.Function("gravity", [q], [ca.cse(g)], ["q"], ["g"])

    @cached_property
    def mass_matrix(self) -> ca.Function:
        """``M(q)`` (n × n) [kg, kg·m, kg·m²], armature included."""
        q, _, a = self._symbols()
        tau = self.inverse_dynamics(q, ca.DM.zeros(self.n), a) - self.gravity(q)
        M = ca.jacobian(tau, a)
        return ca.Function("mass_matrix", [q], [ca.cse(ca.densify(M))], ["q"], ["M"])

    # --- kinematics --------------------------------------------------------------------------
    def frame_names(self) -> list[str]:
        return list(self._frames)

    def frame_position(self, name: str) -> ca.Function:
        """``p(q)``: origin of frame ``name`` in the world [m]."""
        return self._frame_function(name, "position")

    def frame_rotation(self, name: str) -> ca.Function:
        """``R(q)``: orientation of frame ``name`` in the world (3 × 3)."""
        return self._frame_function(name, "rotation")

    def frame_jacobian(self, name: str) -> ca.Function:
        """``J(q)`` (6 × n), LOCAL_WORLD_ALIGNED: ``(v_origin, omega)`` in world axes."""
        return self._frame_function(name, "jacobian")

    def frame_jacobian_local(self, name: str) -> ca.Function:
        """``J(q)`` (6 × n) in the frame's own axes (Pinocchio's LOCAL)."""
        return self._frame_function(name, "jacobian_local")

    def frame_jdot_v(self, name: str) -> ca.Function:
        """``dJ/dt v`` (6,) of :meth:`frame_jacobian` at ``(q, v)``."""
        return self._frame_function(name, "jdot_v")

    def frame_jdot_v_local(self, name: str) -> ca.Function:
        """``d(J_local)/dt v`` (6,) at ``(q, v)``: the frame's local acceleration drift."""
        return self._frame_function(name, "jdot_v_local")

    def _frame_function(self, name: str, kind: str) -> ca.Function:
        key = (name, kind)
        if key in self._frame_cache:
            return self._frame_cache[key]
        if name not in self._frames:
            from gaitlib.errors import UnknownNameError

            raise UnknownNameError(f"unknown frame {name!r}", self.robot.urdf_path, "frame")
        q, v, _ = self._symbols()
        R, p = self._frame_pose(q, name)
        fname = f"{kind}_{name.replace('-', '_')}"
        if kind == "position":
            f = ca.Function(fname, [q], [ca.cse(p)], ["q"], ["p"])
        elif kind == "rotation":
            f = ca.Function(fname, [q], [ca.cse(R)], ["q"], ["R"])
        else:
            J_lin = ca.jacobian(p, q)
            # omega^ = dR/dt R^T  ->  column j of J_ang = vee(dR/dq_j R^T)
            cols = []
            for j in range(self.n):
                W = ca.jacobian(ca.vec(R), q[j])
                W = ca.reshape(W, 3, 3) @ R.T
                cols.append(ca.vertcat(W[2, 1], W[0, 2], W[1, 0]))
            J_ang = ca.horzcat(*cols)
            J = ca.vertcat(J_lin, J_ang)
            if kind == "jacobian_local":
                J = ca.vertcat(R.T @ J_lin, R.T @ J_ang)
            if kind in ("jacobian", "jacobian_local"):
                f = ca.Function(fname, [q], [ca.cse(ca.densify(J))], ["q"], ["J"])
            else:
                if kind == "jdot_v_local":
                    J = ca.vertcat(R.T @ J_lin, R.T @ J_ang)
                Jv = J @ v
                jdv = ca.jtimes(Jv, q, v)
                f = ca.Function(fname, [q, v], [ca.cse(jdv)], ["q", "v"], ["jdot_v"])
        self._frame_cache[key] = f
        return f

    # --- centre of mass and momentum ---------------------------------------------------------
    def _body_quantities(self, q, v):
        R_w, p_w, vel, _ = self._forward(q, v)
        out = []
        for joint, R, p, (v_lin, v_ang) in zip(self.chain, R_w, p_w, vel, strict=True):
            if joint.mass == 0.0:
                continue
            c_w = p + R @ ca.DM(joint.com)
            omega = R @ v_ang
            v_c = R @ v_lin + ca.cross(omega, R @ ca.DM(joint.com))
            out.append((joint, R, c_w, v_c, omega))
        return out

    @cached_property
    def total_mass(self) -> float:
        return float(sum(j.mass for j in self.chain))

    @cached_property
    def com(self) -> ca.Function:
        """``c(q)``: centre of mass in the world [m]."""
        q, v, _ = self._symbols()
        bodies = self._body_quantities(q, v)
        c = sum((j.mass * c_w for j, _, c_w, _, _ in bodies), ca.DM.zeros(3)) / self.total_mass
        return ca.Function("com", [q], [ca.cse(c)], ["q"], ["c"])

    @cached_property
    def com_velocity(self) -> ca.Function:
        """``dc/dt(q, v)`` [m/s]."""
        q, v, _ = self._symbols()
        bodies = self._body_quantities(q, v)
        vc = sum((j.mass * v_c for j, _, _, v_c, _ in bodies), ca.DM.zeros(3)) / self.total_mass
        return ca.Function("com_velocity", [q, v], [ca.cse(vc)], ["q", "v"], ["vc"])

    @cached_property
    def angular_momentum_about(self) -> ca.Function:
        """``L(q, v, p)``: angular momentum about the world point ``p`` [kg·m²/s], world axes."""
        q, v, _ = self._symbols()
        point = ca.SX.sym("p", 3)
        L = ca.DM.zeros(3)
        for joint, R, c_w, v_c, omega in self._body_quantities(q, v):
            L = L + R @ ca.DM(joint.inertia) @ R.T @ omega + joint.mass * ca.cross(c_w - point, v_c)
        return ca.Function(
            "angular_momentum_about", [q, v, point], [ca.cse(L)], ["q", "v", "p"], ["L"]
        )

    @cached_property
    def centroidal_momentum(self) -> ca.Function:
        """``h_G(q, v)`` (6,): linear momentum [kg·m/s] then angular momentum about the CoM."""
        q, v, _ = self._symbols()
        c = self.com(q)
        lin = self.total_mass * self.com_velocity(q, v)
        ang = self.angular_momentum_about(q, v, c)
        return ca.Function(
            "centroidal_momentum", [q, v], [ca.cse(ca.vertcat(lin, ang))], ["q", "v"], ["hg"]
        )

    # --- holonomic constraints of the design model -------------------------------------------
    @cached_property
    def internal_constraints(self) -> ca.Function:
        """Residual of the spring and closure constraints (4,) [rad, m].

        Per leg, in ``left, right`` order: the knee spring locked (``shin = 0``) and the
        achilles rod length (``|p_a - p_b| - L``).
        """
        q, _, _ = self._symbols()
        rows = []
        description = self.robot.description
        for side in ("left", "right"):
            rows.append(q[self.robot.index(f"{side}-shin")])
            closure = next(c for c in description.closures if c.name.startswith(side))
            _, pa = self._frame_pose(q, closure.frame_a)
            _, pb = self._frame_pose(q, closure.frame_b)
            rows.append(ca.norm_2(pa - pb) - closure.length_m)
        return ca.Function("internal_constraints", [q], [ca.cse(ca.vertcat(*rows))], ["q"], ["h"])

    def internal_constraint_motion(self, q, v, a):
        """``(φ, φ̇, φ̈)`` of the internal constraints (4 each), by forward recursion."""
        rows = ([], [], [])
        for side in ("left", "right"):
            i = self.robot.index(f"{side}-shin")
            rows[0].append(q[i])
            rows[1].append(v[i])
            rows[2].append(a[i])
            closure = next(c for c in self.robot.description.closures if c.name.startswith(side))
            pa, _, va, _, aa, _ = self.frame_motion(q, v, a, closure.frame_a)
            pb, _, vb, _, ab, _ = self.frame_motion(q, v, a, closure.frame_b)
            d, dd, ddd = pa - pb, va - vb, aa - ab
            r = ca.norm_2(d)
            rows[0].append(r - closure.length_m)
            rows[1].append(ca.dot(d, dd) / r)
            rows[2].append((ca.dot(dd, dd) + ca.dot(d, ddd)) / r - ca.dot(d, dd) ** 2 / r**3)
        return tuple(ca.vertcat(*r) for r in rows)

    @cached_property
    def internal_constraint_jacobian(self) -> ca.Function:
        """``J_h(q)`` (4 × n) of :attr:`internal_constraints`."""
        q, _, _ = self._symbols()
        J = ca.jacobian(self.internal_constraints(q), q)
        return ca.Function(
            "internal_constraint_jacobian", [q], [ca.cse(ca.densify(J))], ["q"], ["J"]
        )

    @cached_property
    def internal_constraint_jdot_v(self) -> ca.Function:
        """``dJ_h/dt v`` (4,)."""
        q, v, _ = self._symbols()
        Jv = self.internal_constraint_jacobian(q) @ v
        return ca.Function(
            "internal_constraint_jdot_v",
            [q, v],
            [ca.cse(ca.jtimes(Jv, q, v))],
            ["q", "v"],
            ["jdot_v"],
        )


def pinocchio_reference(robot: CassieModel) -> tuple[pin.Model, pin.Data]:
    """The Euler-layout Pinocchio model and data, the numerical reference for the tests."""
    model = robot.pinocchio_euler
    return model, model.createData()
