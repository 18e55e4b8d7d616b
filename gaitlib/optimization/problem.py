"""Transcription of a periodic hybrid gait into a nonlinear program (CasADi Opti + IPOPT).

:func:`build_gait_problem` returns a :class:`GaitProblem` that can be inspected (variables,
constraint groups, sizes) before :func:`gaitlib.optimization.solve.solve` runs IPOPT on it.

Per domain (one stance foot), at every collocation node: configuration ``q``, velocity ``v``,
acceleration ``a`` (Euler layout, ``v = dq/dt``), actuator torques ``tau``, the stance-foot
wrench ``w = (Fx, Fy, Fz, My, Mz)`` in the contact frame (``Mx = 0``: the line contact leaves
roll about the sole free) and the four internal constraint forces. Per domain: Bézier
coefficients ``alpha`` (9 × (degree+1)) and, optionally, the step duration. Per impact: the
post-impact velocity (the next domain's first ``v``) and the impulses.

The holonomic constraints (knee springs locked, achilles closures, stance foot fixed) are
imposed at the acceleration level at every node, with Baumgarte stabilization
``J a + J̇ v + 2 ω J v + ω² φ = 0``; their velocity level holds exactly after each impact (the
impact equations) and their position level at the start of each domain (the guard). Imposing
them at the position level at every node instead makes the NLP's constraint Jacobian nearly
rank deficient under Hermite-Simpson collocation (the knot/midpoint multipliers decouple), which
IPOPT pays for with regularization and hundreds of iterations.

The stance contact is written as ``φ(q) = (p(q) - p0, x(q)·n, x(q)·e_y)``: the contact point
fixed and the sole line kept in the terrain plane with a fixed heading; roll about the sole is
free. Its multipliers ``λ`` map to the physical wrench in the contact frame by
:func:`contact_wrench_from_multipliers`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from math import comb

import casadi as ca
import numpy as np

from gaitlib.model.cassie import CassieModel, load_cassie
from gaitlib.model.outputs import N_OUTPUTS
from gaitlib.model.symbolic import GRAVITY, SymbolicModel
from gaitlib.optimization.hybrid import HybridSystem, Side, walking_cycle
from gaitlib.optimization.outputs import output_function, output_jacobian
from gaitlib.optimization.spec import GaitSpec, PhaseKind, Transcription

TORQUE_SCALE = 100.0  # [N·m] per unit of the scaled torque variables
ACCELERATION_SCALE = 10.0  # [rad/s², m/s²] per unit of the scaled acceleration variables
IMPULSE_SCALE = 10.0  # [N·s]
BAUMGARTE_RAD_PER_S = 20.0  # stabilization frequency of the acceleration-level constraints
N_CONTACT = 5  # line contact: 3 translations, pitch and yaw of the sole line
FOOT_SEPARATION_M = 0.10  # minimum lateral distance between the feet at every node


@dataclass
class ConstraintGroup:
    """A named block of constraints ``lb <= g <= ub`` (for reporting the worst violation)."""

    name: str
    expressions: list = field(default_factory=list)
    lower: list = field(default_factory=list)
    upper: list = field(default_factory=list)

    def add(self, expr, lb=0.0, ub=0.0) -> None:
        n = expr.shape[0] * expr.shape[1]
        self.expressions.append(ca.vec(expr))
        self.lower.append(np.broadcast_to(np.asarray(lb, dtype=float), (n,)).copy())
        self.upper.append(np.broadcast_to(np.asarray(ub, dtype=float), (n,)).copy())

    def stacked(self):
        return ca.vertcat(*self.expressions), np.concatenate(self.lower), np.concatenate(self.upper)

    @property
    def size(self) -> int:
        return int(sum(len(lb) for lb in self.lower))


@dataclass
class DomainVariables:
    """The decision variables of one domain, physical units (scaling applied)."""

    stance: Side
    q: list  # columns (MX), node 0 shared with the previous domain's last node
    v: ca.MX
    a: ca.MX
    tau: ca.MX
    multipliers: ca.MX  # stance contact multipliers λ (wrench via contact_wrench_from_multipliers)
    internal: ca.MX
    alpha: ca.MX
    duration: ca.MX | float
    raw: dict  # the Opti variables themselves, by name


@dataclass
class GaitProblem:
    """A transcribed gait NLP, inspectable before solving."""

    spec: GaitSpec
    system: HybridSystem
    robot: CassieModel
    sym: SymbolicModel
    opti: ca.Opti
    domains: list[DomainVariables]
    impulses: list[tuple[ca.MX, ca.MX]]
    groups: dict[str, ConstraintGroup]
    cost: ca.MX
    nodes_per_domain: int
    phases: np.ndarray  # (nodes,) phase of each node for the time-based phase
    params: dict = field(default_factory=dict)  # operating-point parameters of the NLP
    solver_options: dict | None = None  # set by solve(); a solver is reused while unchanged

    def retarget(self, incline_deg: float, speed_mps: float) -> None:
        """Aim the same NLP at another incline and speed (no rebuild, no solver set-up).

        Raises:
            ConfigError: the new values are outside the allowed ranges.
        """
        self.spec = replace(self.spec, incline_deg=incline_deg, speed_mps=speed_mps)
        beta = self.spec.incline_rad
        self.opti.set_value(self.params["normal"], terrain_normal(beta))
        self.opti.set_value(self.params["slope"], slope_direction(beta))
        self.opti.set_value(self.params["tan_incline"], math.tan(beta))
        self.opti.set_value(self.params["speed"], speed_mps)

    @property
    def n_variables(self) -> int:
        return int(self.opti.nx)

    @property
    def n_constraints(self) -> int:
        return int(self.opti.ng)

    def summary(self) -> str:
        """Sizes of the NLP and of each constraint group."""
        lines = [
            f"gait NLP: {self.n_variables} variables, {self.n_constraints} constraints, "
            f"{len(self.domains)} domains × {self.nodes_per_domain} nodes "
            f"({self.spec.transcription.value})"
        ]
        lines += [f"  {g.name:<28}{g.size:>6}" for g in self.groups.values()]
        return "\n".join(lines)


def bernstein_matrix(degree: int, s: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Bernstein basis (len(s) × degree+1) or its first derivative, numerically."""
    from gaitlib.bezier import bernstein_basis

    return np.atleast_2d(bernstein_basis(np.asarray(s, dtype=float), degree, derivative))


def _bernstein_symbolic(degree: int, s) -> ca.MX:
    return ca.vertcat(
        *[comb(degree, i) * s**i * (1 - s) ** (degree - i) for i in range(degree + 1)]
    )


class _StanceFunctions:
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
        ).expand()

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
        ).expand()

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
        ).expand()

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
    return _functions(sym)[stance].wrench(q, lam, terrain_normal(incline_rad))


def _functions(sym: SymbolicModel) -> dict[Side, _StanceFunctions]:
    cache = getattr(sym, "_gait_functions", None)
    if cache is None:
        cache = {side: _StanceFunctions(sym, side) for side in Side}
        sym._gait_functions = cache  # type: ignore[attr-defined]
    return cache


def terrain_normal(incline_rad: float) -> np.ndarray:
    """Unit normal of the plane through the origin, inclined uphill in +x."""
    return np.array([-math.sin(incline_rad), 0.0, math.cos(incline_rad)])


def slope_direction(incline_rad: float) -> np.ndarray:
    """Unit vector along the slope, uphill, in the x-z plane."""
    return np.array([math.cos(incline_rad), 0.0, math.sin(incline_rad)])


def build_gait_problem(
    spec: GaitSpec,
    robot: CassieModel | None = None,
    system: HybridSystem | None = None,
    sym: SymbolicModel | None = None,
) -> GaitProblem:
    """Transcribe ``spec`` into an NLP (nothing is solved here)."""
    robot = robot or load_cassie()
    system = system or walking_cycle()
    sym = sym or SymbolicModel(robot)
    fns = _functions(sym)
    opti = ca.Opti()
    n, nu = sym.n, len(robot.actuator_names)
    hs = spec.transcription is Transcription.HERMITE_SIMPSON
    n_nodes = 2 * spec.nodes + 1 if hs else spec.nodes + 1
    phases = np.linspace(0.0, 1.0, n_nodes)
    degree = spec.bezier_degree
    B = bernstein_matrix(degree, phases)  # (nodes, degree+1)
    dB0 = bernstein_matrix(degree, np.array([0.0]), 1)[0]
    # The operating point is a set of NLP parameters, so one built (and set-up) solver serves
    # every incline and speed of a library: see GaitProblem.retarget.
    params = {
        "normal": opti.parameter(3),
        "slope": opti.parameter(3),
        "tan_incline": opti.parameter(),
        "speed": opti.parameter(),
    }
    normal = params["normal"]
    e_y = np.array([0.0, 1.0, 0.0])
    mg = sym.total_mass * GRAVITY
    tau_limit = robot.torque_limits()
    lower, upper = robot.position_limits()

    names = [
        "dynamics",
        "collocation",
        "holonomic",
        "virtual_constraints",
        "impact",
        "guard",
        "periodicity",
        "contact_wrench",
        "swing_foot",
        "bounds",
    ]
    groups = {name: ConstraintGroup(name) for name in names}

    domains: list[DomainVariables] = []
    impulses: list[tuple[ca.MX, ca.MX]] = []
    cost = 0
    for d, domain in enumerate(system.domains):
        f = fns[domain.stance]
        n_new = n_nodes if d == 0 else n_nodes - 1
        Qn = opti.variable(n, n_new)
        q_cols = [Qn[:, j] for j in range(n_new)]
        if d > 0:
            q_cols = [domains[d - 1].q[-1], *q_cols]
        V = opti.variable(n, n_nodes)
        A_scaled = opti.variable(n, n_nodes)
        A = ACCELERATION_SCALE * A_scaled
        U = opti.variable(nu, n_nodes)
        W = opti.variable(N_CONTACT, n_nodes)
        L = opti.variable(4, n_nodes)
        alpha = opti.variable(N_OUTPUTS, degree + 1)
        if spec.free_step_duration:
            T = opti.variable()
            groups["bounds"].add(T, *spec.step_duration_bounds_s)
            T_raw = T
        else:
            T = float(spec.step_duration_s)
            T_raw = None
        tau, lam_c, internal = TORQUE_SCALE * U, mg * W, TORQUE_SCALE * L
        domains.append(
            DomainVariables(
                domain.stance,
                q_cols,
                V,
                A,
                tau,
                lam_c,
                internal,
                alpha,
                T,
                {
                    "q": Qn,
                    "v": V,
                    "a": A_scaled,
                    "u": U,
                    "w": W,
                    "l": L,
                    "alpha": alpha,
                    "T": T_raw,
                },
            )
        )
        h = T / spec.nodes  # collocation interval
        # --- collocation
        col = groups["collocation"]
        if hs:
            for i in range(spec.nodes):
                j0, jm, j1 = 2 * i, 2 * i + 1, 2 * i + 2
                q0, qm, q1 = q_cols[j0], q_cols[jm], q_cols[j1]
                col.add(qm - (q0 + q1) / 2 - h / 8 * (V[:, j0] - V[:, j1]))
                col.add(V[:, jm] - (V[:, j0] + V[:, j1]) / 2 - h / 8 * (A[:, j0] - A[:, j1]))
                col.add(q1 - q0 - h / 6 * (V[:, j0] + 4 * V[:, jm] + V[:, j1]))
                col.add(V[:, j1] - V[:, j0] - h / 6 * (A[:, j0] + 4 * A[:, jm] + A[:, j1]))
            weights = np.zeros(n_nodes)
            for i in range(spec.nodes):
                weights[2 * i : 2 * i + 3] += np.array([1.0, 4.0, 1.0]) / 6.0
        else:
            for i in range(spec.nodes):
                col.add(q_cols[i + 1] - q_cols[i] - h / 2 * (V[:, i] + V[:, i + 1]))
                col.add(V[:, i + 1] - V[:, i] - h / 2 * (A[:, i] + A[:, i + 1]))
            weights = np.ones(n_nodes)
            weights[1:-1] = 2.0
            weights /= 2.0
        # --- per node
        p_st_0 = f.p_st(q_cols[0])
        n_dm = normal
        wb = BAUMGARTE_RAD_PER_S
        side_sign = side_sign_of(domain.stance)
        if spec.phase is PhaseKind.STATE:
            xi = [ca.dot(params["slope"], q[:3] - p_st_0) for q in q_cols]
            s_nodes = [(x - xi[0]) / (xi[-1] - xi[0]) for x in xi]
        Qm = ca.horzcat(*q_cols)
        s_row = ca.horzcat(*s_nodes) if spec.phase is PhaseKind.STATE else ca.DM(phases).T
        par = ca.DM(
            [
                spec.friction_coefficient,
                mg,
                spec.weights.stance_ankle,
                spec.weights.torque,
                spec.weights.acceleration,
                side_sign,
                wb,
            ]
        )
        rep = lambda x: ca.repmat(x, 1, n_nodes)  # noqa: E731
        dyn, hol, contact, swing, running, y, _ = f.node.map(n_nodes)(
            Qm, V, A, tau, lam_c, internal, s_row, rep(p_st_0), rep(n_dm), rep(par)
        )
        groups["dynamics"].add(dyn)
        groups["holonomic"].add(hol)
        if spec.phase is PhaseKind.STATE:
            b = ca.horzcat(
                *[alpha @ _bernstein_symbolic(degree, s_nodes[j]) for j in range(n_nodes)]
            )
        else:
            b = alpha @ ca.DM(B.T)
        groups["virtual_constraints"].add(y - b)
        inf = np.inf
        lo = np.array([spec.min_normal_force_fraction, 0, 0, 0, 0, 0])
        groups["contact_wrench"].add(contact, np.repeat(lo[:, None], n_nodes, 1).ravel("F"), inf)
        sw_lo = np.full((4, n_nodes), -inf)
        sw_lo[0, :] = FOOT_SEPARATION_M
        sw_lo[1:3, 1:-1] = 0.0  # toe and heel above the plane between lift-off and touchdown
        sw_lo[3, (n_nodes - 1) // 2] = spec.clearance_m
        groups["swing_foot"].add(swing, sw_lo.ravel("F"), inf)
        cost = cost + h * (running @ ca.DM(weights))
        bd = groups["bounds"]
        bd.add(
            Qm[6:, :],
            np.repeat(lower[:, None], n_nodes, 1).ravel("F"),
            np.repeat(upper[:, None], n_nodes, 1).ravel("F"),
        )
        rp = spec.pelvis_roll_pitch_bound_rad
        bd.add(Qm[4:6, :], -rp, rp)
        bd.add(Qm[3, :], -0.2, 0.2)
        bd.add(Qm[2, :] - Qm[0, :] * params["tan_incline"], *spec.pelvis_height_bounds_m)
        tl = np.repeat((tau_limit / TORQUE_SCALE)[:, None], n_nodes, 1).ravel("F")
        bd.add(U, -tl, tl)
        # ẏ = 0 at the domain start (FROST style)
        if spec.phase is PhaseKind.STATE:
            dxi0 = ca.dot(params["slope"], V[:3, 0])
            ds_dt = dxi0 / (xi[-1] - xi[0])
        else:
            ds_dt = 1.0 / T
        groups["virtual_constraints"].add(f.dh(q_cols[0]) @ V[:, 0] - (alpha @ ca.DM(dB0)) * ds_dt)
        # guard at the end of the domain: the swing foot lands flat and straight on the plane
        height, x_sw, v_sw, width = f.swing_landing(q_cols[-1], V[:, -1], n_dm)
        g = groups["guard"]
        g.add(height)
        g.add(ca.vertcat(ca.dot(x_sw, n_dm), ca.dot(x_sw, ca.DM(e_y))))
        v_n = ca.dot(n_dm, v_sw)
        g.add(v_n, *spec.landing_velocity_bounds_mps)
        g.add(ca.sumsqr(v_sw - v_n * n_dm), 0.0, spec.landing_tangential_speed_mps**2)
        g.add(width, *spec.step_width_bounds_m)
        # Equal steps: each touchdown one step length ahead of the stance foot along the slope.
        # Periodicity alone fixes only the stride (the sum of two steps) and admits gaits with
        # one foot always in front.
        step = f.p_sw(q_cols[-1]) - f.p_st(q_cols[-1])
        g.add(ca.dot(params["slope"], step) - params["speed"] * T)

    # --- impacts and periodicity
    total_time = sum(dv.duration for dv in domains)
    shift = params["speed"] * total_time * params["slope"]
    n_dm = normal
    for i, impact in enumerate(system.impacts):
        pre, post = domains[i], domains[(i + 1) % len(domains)]
        impulse = IMPULSE_SCALE * opti.variable(N_CONTACT + 4)
        impulses.append((impulse[N_CONTACT:], impulse[:N_CONTACT]))
        momentum, velocity, old_vn = fns[impact.new_stance].impact(
            pre.q[-1], pre.v[:, -1], post.v[:, 0], impulse, n_dm
        )
        im = groups["impact"]
        im.add(momentum / IMPULSE_SCALE)
        im.add(velocity)
        impulse_n = ca.dot(n_dm, impulse[0:3])
        impulse_t = impulse[0:3] - impulse_n * n_dm
        im.add(impulse_n / IMPULSE_SCALE, 0.0, ca.inf)
        im.add(
            (spec.friction_coefficient**2 * impulse_n**2 - ca.sumsqr(impulse_t)) / IMPULSE_SCALE**2,
            0.0,
            ca.inf,
        )
        im.add(old_vn, 0.0, ca.inf)
    q_start, q_end = domains[0].q[0], domains[-1].q[-1]
    per = groups["periodicity"]
    per.add(q_start[:3] - (q_end[:3] - shift))
    per.add(q_start[3:] - q_end[3:])
    # Remove the translation symmetry: first stance foot at x = 0, feet centred on y = 0.
    f0, f1 = fns[system.domains[0].stance], fns[system.domains[1 % len(domains)].stance]
    per.add(f0.p_st(q_start)[0])
    per.add((f0.p_st(q_start)[1] + f1.p_st(domains[1 % len(domains)].q[0])[1]) / 2)

    for group in groups.values():
        if not group.expressions:
            continue
        g, lb, ub = group.stacked()
        eq = np.isclose(lb, ub)
        if eq.all():
            opti.subject_to(g - lb == 0)
        else:
            opti.subject_to(opti.bounded(lb, g, ub))
    opti.minimize(cost)
    problem = GaitProblem(
        spec=spec,
        system=system,
        robot=robot,
        sym=sym,
        opti=opti,
        domains=domains,
        impulses=impulses,
        groups=groups,
        cost=cost,
        nodes_per_domain=n_nodes,
        phases=phases,
        params=params,
    )
    problem.retarget(spec.incline_deg, spec.speed_mps)
    return problem
