"""The CasADi functions of one stance domain: node residuals, impact, landing, contact wrench.

:class:`StanceFunctions` holds, for one stance foot, the named CasADi functions the
transcription (:mod:`gaitlib.optimization.constraints`) maps over the collocation nodes: the
equations of motion, the Baumgarte-stabilized holonomic constraints, the contact-wrench and
swing-foot inequalities, the running cost and the outputs at one node; the impact that makes this
foot the stance foot; and the swing foot at touchdown. They are built once per
:class:`~gaitlib.model.symbolic.SymbolicModel` (:func:`stance_functions`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from gaitlib.model.symbolic import SymbolicModel
from gaitlib.optimization.hybrid import Side
from gaitlib.optimization.outputs import output_function, output_jacobian

TORQUE_SCALE = 100.0  # [N·m] per unit of the scaled torque variables
N_CONTACT = 5  # line contact: 3 translations, pitch and yaw of the sole line
_EXPAND = {"cse": True}  # shared kinematics once per node after inlining: decision 0601


class StanceFunctions:
    """CasADi functions a domain with a given stance needs (built once per model).

    Constraint kinematics come from forward recursion (:meth:`SymbolicModel.frame_motion`),
    constraint forces from reverse-mode products ``J^T λ = ∂(λ·φ̇)/∂v``: no explicit Jacobians
    or symbolic ``J̇ v`` enter the NLP, which keeps its expressions and Hessian small.
    """

    def __init__(self, sym: SymbolicModel, stance: Side) -> None:
        robot = sym.robot
        st = robot.description.contact(stance.value)
        sw = robot.description.contact(stance.other.value)
        self.stance_frame, self.swing_frame = st.frame, sw.frame
        self.half_length = st.half_length_m
        self.h = output_function(sym, stance)
        self.dh = output_jacobian(sym, stance)
        self.p_st = sym.frame_position(st.frame)
        self.R_st = sym.frame_rotation(st.frame)
        self.p_sw = sym.frame_position(sw.frame)
        self.R_sw = sym.frame_rotation(sw.frame)
        self.p_sw_toe = sym.frame_position(sw.toe_frame)
        self.p_sw_heel = sym.frame_position(sw.heel_frame)
        n, nu = sym.n, len(robot.actuator_names)
        q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
        p0, normal = ca.SX.sym("p0", 3), ca.SX.sym("n", 3)
        lam, lam_int = ca.SX.sym("lam", N_CONTACT), ca.SX.sym("li", 4)
        e_y = ca.DM([0.0, 1.0, 0.0])

        phi, dphi, ddphi = self._constraint_motion(sym, st.frame, q, v, a, p0, normal)
        # J^T λ for the stance contact and the internal constraints together.
        lam_all = ca.vertcat(lam, lam_int)
        generalized_force = ca.gradient(ca.dot(lam_all, dphi), v)
        self.phi = ca.Function(f"phi_{stance.value}", [q, p0, normal], [ca.cse(phi)])
        self.dphi = ca.Function(f"dphi_{stance.value}", [q, v, normal], [ca.cse(dphi)])
        self.J_phi = ca.Function(
            f"J_phi_{stance.value}", [q, normal], [ca.cse(ca.densify(ca.jacobian(dphi, v)))]
        )
        R = self.R_st(q)
        x = R[:, 0]
        force = R.T @ lam[0:3]
        moment = R.T @ (lam[3] * ca.cross(x, normal) + lam[4] * ca.cross(x, e_y))
        self.wrench = ca.Function(
            f"wrench_{stance.value}", [q, lam, normal], [ca.cse(ca.vertcat(force, moment))]
        )
        self.toe_index = robot.index(f"{stance.value}-foot")

        # --- one collocation node
        tau = ca.SX.sym("tau", nu)
        s_sym = ca.SX.sym("s")
        par = ca.SX.sym("par", 7)  # mu, mg, w_ankle, w_tau, w_a, side_sign, baumgarte
        mu, mg, w_ankle, w_tau, w_a, side_sign, wb = (par[i] for i in range(7))
        B = ca.DM(robot.input_matrix())
        dyn = (sym.inverse_dynamics(q, v, a) - B @ tau - generalized_force) / TORQUE_SCALE
        hol = ddphi + 2 * wb * dphi + wb**2 * phi
        wrench = self.wrench(q, lam, normal)
        Fx, Fy, Fz, My, Mz = (wrench[k] for k in (0, 1, 2, 4, 5))
        half, mu_t = self.half_length, mu * self.half_length
        contact = ca.vertcat(
            Fz / mg,
            (mu**2 * Fz**2 - Fx**2 - Fy**2) / mg**2,
            (half * Fz - My) / mg,
            (half * Fz + My) / mg,
            (mu_t * Fz - Mz) / mg,
            (mu_t * Fz + Mz) / mg,
        )
        p_sw = self.p_sw(q)
        swing = ca.vertcat(
            side_sign * (p_sw - self.p_st(q))[1],
            ca.dot(normal, self.p_sw_toe(q)),
            ca.dot(normal, self.p_sw_heel(q)),
            ca.dot(normal, p_sw),
        )
        ankle = tau[list(robot.actuator_names).index(f"{stance.value}-foot")]
        running = w_ankle * ankle**2 + w_tau * ca.sumsqr(tau) + w_a * ca.sumsqr(a)
        self.node = ca.Function(
            f"node_{stance.value}",
            [q, v, a, tau, lam, lam_int, s_sym, p0, normal, par],
            [dyn, hol, contact, swing, running, self.h(q), wrench],
            ["q", "v", "a", "tau", "lam", "lam_int", "s", "p0", "n", "par"],
            ["dyn", "hol", "contact", "swing", "running", "y", "wrench"],
        ).expand(f"node_{stance.value}", _EXPAND)

        # --- the impact that makes this foot the new stance foot
        vm, vp = ca.SX.sym("vm", n), ca.SX.sym("vp", n)
        Lam = ca.SX.sym("Lam", N_CONTACT + 4)
        _, dphi_plus, _ = self._constraint_motion(sym, st.frame, q, vp, a, p0, normal)
        zero = ca.DM.zeros(n)
        momentum_jump = sym.inverse_dynamics(q, zero, vp - vm) - sym.inverse_dynamics(q, zero, zero)
        impulse_force = ca.gradient(ca.dot(Lam, dphi_plus), vp)
        _, _, v_old, _, _, _ = sym.frame_motion(q, vp, a, sw.frame)
        self.impact = ca.Function(
            f"impact_{stance.value}",
            [q, vm, vp, Lam, normal],
            [momentum_jump - impulse_force, dphi_plus, ca.dot(normal, v_old)],
            ["q", "v_minus", "v_plus", "impulse", "n"],
            ["momentum", "velocity", "old_foot_normal_velocity"],
        ).expand(f"impact_{stance.value}", _EXPAND)

        # --- the swing foot at touchdown (end of this domain)
        _, R_sw, v_sw, _, _, _ = sym.frame_motion(q, v, a, sw.frame)
        self.swing_landing = ca.Function(
            f"landing_{stance.value}",
            [q, v, normal],
            [
                ca.dot(normal, p_sw),
                R_sw[:, 0],
                v_sw,
                side_sign_of(stance) * (p_sw - self.p_st(q))[1],
            ],
            ["q", "v", "n"],
            ["height", "x_axis", "velocity", "width"],
        ).expand(f"landing_{stance.value}", _EXPAND)

    @staticmethod
    def _constraint_motion(sym: SymbolicModel, frame: str, q, v, a, p0, normal):
        """(φ, φ̇, φ̈) of the stance contact (5) and internal constraints (4)."""
        e_y = ca.DM([0.0, 1.0, 0.0])
        p, R, dp, w, ddp, dw = sym.frame_motion(q, v, a, frame)
        x = R[:, 0]
        dx = ca.cross(w, x)
        ddx = ca.cross(dw, x) + ca.cross(w, dx)
        phi_c = ca.vertcat(p - p0, ca.dot(x, normal), ca.dot(x, e_y))
        dphi_c = ca.vertcat(dp, ca.dot(dx, normal), ca.dot(dx, e_y))
        ddphi_c = ca.vertcat(ddp, ca.dot(ddx, normal), ca.dot(ddx, e_y))
        phi_i, dphi_i, ddphi_i = sym.internal_constraint_motion(q, v, a)
        return (
            ca.vertcat(phi_c, phi_i),
            ca.vertcat(dphi_c, dphi_i),
            ca.vertcat(ddphi_c, ddphi_i),
        )


def side_sign_of(stance: Side) -> float:
    """+1 when the swing foot is the left one (it lies at +y of the stance foot), else -1."""
    return 1.0 if stance.other is Side.LEFT else -1.0


def contact_wrench_from_multipliers(sym: SymbolicModel, stance: Side, q, lam, incline_rad: float):
    """The stance wrench (Fx, Fy, Fz, Mx, My, Mz) in the contact frame from the multipliers.

    ``Mx`` is zero by construction (roll about the sole is free).
    """
    return stance_functions(sym)[stance].wrench(q, lam, terrain_normal(incline_rad))


def stance_functions(sym: SymbolicModel) -> dict[Side, StanceFunctions]:
    """The :class:`StanceFunctions` of both stances, built once per symbolic model."""
    cache = getattr(sym, "_gait_functions", None)
    if cache is None:
        cache = {side: StanceFunctions(sym, side) for side in Side}
        sym._gait_functions = cache  # type: ignore[attr-defined]
    return cache


def terrain_normal(incline_rad: float) -> np.ndarray:
    """Unit normal of the plane through the origin, inclined uphill in +x."""
    return np.array([-math.sin(incline_rad), 0.0, math.cos(incline_rad)])


def slope_direction(incline_rad: float) -> np.ndarray:
    """Unit vector along the slope, uphill, in the x-z plane."""
    return np.array([math.cos(incline_rad), 0.0, math.sin(incline_rad)])
