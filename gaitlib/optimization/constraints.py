"""The constraint groups and the cost of the gait NLP, one function per group.

:func:`~gaitlib.optimization.problem.build_gait_problem` calls them in order: per domain the
collocation, the node residuals (dynamics and holonomic constraints), the virtual constraints
(outputs against their Bézier polynomials), the contact wrench, the swing foot, the bounds, the
guard and the running cost; then the impacts and the periodicity of the cycle. Each appends to
its :class:`ConstraintGroup` so that a solve can report its worst group by name; the order of
the groups and of the constraints within them is the order of the NLP's constraint vector.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import comb

import casadi as ca
import numpy as np

from gaitlib.model.cassie import CassieModel
from gaitlib.optimization.hybrid import HybridSystem
from gaitlib.optimization.spec import GaitSpec, PhaseKind, Transcription
from gaitlib.optimization.stance import N_CONTACT, StanceFunctions
from gaitlib.optimization.variables import DomainVariables

IMPULSE_SCALE = 10.0  # [N·s]
BAUMGARTE_RAD_PER_S = 20.0  # stabilization frequency of the acceleration-level constraints
FOOT_SEPARATION_M = 0.10  # minimum lateral distance between the feet at every node
PELVIS_YAW_BOUND_RAD = 0.2

GROUP_NAMES = (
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
)
"""The constraint groups, in the order they enter the NLP."""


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


@dataclass(frozen=True)
class NodeOutputs:
    """The node function of :class:`StanceFunctions` mapped over a domain's nodes (columns)."""

    dynamics: ca.MX
    holonomic: ca.MX
    contact: ca.MX
    swing: ca.MX
    running: ca.MX
    outputs: ca.MX


def bernstein_matrix(degree: int, s: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Bernstein basis (len(s) × degree+1) or its first derivative, numerically."""
    from gaitlib.bezier import bernstein_basis

    return np.atleast_2d(bernstein_basis(np.asarray(s, dtype=float), degree, derivative))


def _bernstein_symbolic(degree: int, s) -> ca.MX:
    return ca.vertcat(
        *[comb(degree, i) * s**i * (1 - s) ** (degree - i) for i in range(degree + 1)]
    )


def add_collocation(group: ConstraintGroup, dv: DomainVariables, spec: GaitSpec, h) -> np.ndarray:
    """Hermite-Simpson or trapezoidal collocation of ``q`` and ``v`` over one domain.

    Args:
        h: The collocation interval [s] (a number, or an MX of the free step duration).

    Returns:
        The quadrature weights of the nodes (sum 1 per interval) for the running cost.
    """
    q, V, A = dv.q, dv.v, dv.a
    n_nodes = len(q)
    if spec.transcription is Transcription.HERMITE_SIMPSON:
        for i in range(spec.nodes):
            j0, jm, j1 = 2 * i, 2 * i + 1, 2 * i + 2
            q0, qm, q1 = q[j0], q[jm], q[j1]
            group.add(qm - (q0 + q1) / 2 - h / 8 * (V[:, j0] - V[:, j1]))
            group.add(V[:, jm] - (V[:, j0] + V[:, j1]) / 2 - h / 8 * (A[:, j0] - A[:, j1]))
            group.add(q1 - q0 - h / 6 * (V[:, j0] + 4 * V[:, jm] + V[:, j1]))
            group.add(V[:, j1] - V[:, j0] - h / 6 * (A[:, j0] + 4 * A[:, jm] + A[:, j1]))
        weights = np.zeros(n_nodes)
        for i in range(spec.nodes):
            weights[2 * i : 2 * i + 3] += np.array([1.0, 4.0, 1.0]) / 6.0
        return weights
    for i in range(spec.nodes):
        group.add(q[i + 1] - q[i] - h / 2 * (V[:, i] + V[:, i + 1]))
        group.add(V[:, i + 1] - V[:, i] - h / 2 * (A[:, i] + A[:, i + 1]))
    weights = np.ones(n_nodes)
    weights[1:-1] = 2.0
    return weights / 2.0


def state_phase(dv: DomainVariables, slope, p_st_0) -> list:
    """The state-based phase ``s`` of every node: pelvis progression along the slope.

    Returns:
        ``xi``, the progression [m] of each node, from which ``s = (xi - xi_0) / (xi_N - xi_0)``.
    """
    return [ca.dot(slope, q[:3] - p_st_0) for q in dv.q]


def evaluate_nodes(
    f: StanceFunctions, dv: DomainVariables, s_row, p_st_0, normal, par
) -> NodeOutputs:
    """Maps the node function over the domain's nodes."""
    n_nodes = len(dv.q)
    rep = lambda x: ca.repmat(x, 1, n_nodes)  # noqa: E731
    dyn, hol, contact, swing, running, y, _ = f.node.map(n_nodes)(
        ca.horzcat(*dv.q),
        dv.v,
        dv.a,
        dv.tau,
        dv.multipliers,
        dv.internal,
        s_row,
        rep(p_st_0),
        rep(normal),
        rep(par),
    )
    return NodeOutputs(dyn, hol, contact, swing, running, y)


def add_dynamics(groups: dict[str, ConstraintGroup], nodes: NodeOutputs) -> None:
    """Equations of motion and the acceleration-level holonomic constraints at every node."""
    groups["dynamics"].add(nodes.dynamics)
    groups["holonomic"].add(nodes.holonomic)


def add_virtual_constraints(
    group: ConstraintGroup,
    f: StanceFunctions,
    dv: DomainVariables,
    nodes: NodeOutputs,
    spec: GaitSpec,
    phases: np.ndarray,
    xi: list | None,
    slope,
) -> None:
    """Outputs ``y(q)`` equal their Bézier polynomials ``b(s)``; ``ẏ = ḃ`` at the domain start.

    Args:
        xi: The state-based progression of the nodes (:func:`state_phase`), ``None`` for the
            time-based phase.
    """
    degree, alpha, V = spec.bezier_degree, dv.alpha, dv.v
    if spec.phase is PhaseKind.STATE:
        s_nodes = [(x - xi[0]) / (xi[-1] - xi[0]) for x in xi]
        b = ca.horzcat(*[alpha @ _bernstein_symbolic(degree, s) for s in s_nodes])
    else:
        b = alpha @ ca.DM(bernstein_matrix(degree, phases).T)
    group.add(nodes.outputs - b)
    # ẏ = 0 at the domain start (FROST style)
    if spec.phase is PhaseKind.STATE:
        dxi0 = ca.dot(slope, V[:3, 0])
        ds_dt = dxi0 / (xi[-1] - xi[0])
    else:
        ds_dt = 1.0 / dv.duration
    dB0 = bernstein_matrix(degree, np.array([0.0]), 1)[0]
    group.add(f.dh(dv.q[0]) @ V[:, 0] - (alpha @ ca.DM(dB0)) * ds_dt)


def add_contact(group: ConstraintGroup, nodes: NodeOutputs, spec: GaitSpec) -> None:
    """Unilateral normal force, friction cone and centre of pressure on the sole."""
    n_nodes = nodes.contact.shape[1]
    lo = np.array([spec.min_normal_force_fraction, 0, 0, 0, 0, 0])
    group.add(nodes.contact, np.repeat(lo[:, None], n_nodes, 1).ravel("F"), np.inf)


def add_swing_foot(group: ConstraintGroup, nodes: NodeOutputs, spec: GaitSpec) -> None:
    """Feet apart, swing toe and heel above the ground in flight, clearance at mid-step."""
    n_nodes = nodes.swing.shape[1]
    sw_lo = np.full((4, n_nodes), -np.inf)
    sw_lo[0, :] = FOOT_SEPARATION_M
    sw_lo[1:3, 1:-1] = 0.0  # toe and heel above the plane between lift-off and touchdown
    sw_lo[3, (n_nodes - 1) // 2] = spec.clearance_m
    group.add(nodes.swing, sw_lo.ravel("F"), np.inf)


def add_bounds(
    group: ConstraintGroup,
    dv: DomainVariables,
    spec: GaitSpec,
    robot: CassieModel,
    tan_incline,
    torque_scale: float,
) -> None:
    """Joint limits, pelvis attitude and height above the slope, actuator torque limits."""
    Qm = ca.horzcat(*dv.q)
    n_nodes = len(dv.q)
    lower, upper = robot.position_limits()
    group.add(
        Qm[6:, :],
        np.repeat(lower[:, None], n_nodes, 1).ravel("F"),
        np.repeat(upper[:, None], n_nodes, 1).ravel("F"),
    )
    rp = spec.pelvis_roll_pitch_bound_rad
    group.add(Qm[4:6, :], -rp, rp)
    group.add(Qm[3, :], -PELVIS_YAW_BOUND_RAD, PELVIS_YAW_BOUND_RAD)
    group.add(Qm[2, :] - Qm[0, :] * tan_incline, *spec.pelvis_height_bounds_m)
    tl = np.repeat((robot.torque_limits() / torque_scale)[:, None], n_nodes, 1).ravel("F")
    group.add(dv.raw["u"], -tl, tl)


def add_guard(
    group: ConstraintGroup, f: StanceFunctions, dv: DomainVariables, spec: GaitSpec, params: dict
) -> None:
    """The swing foot lands flat and straight on the plane, one step length ahead."""
    normal = params["normal"]
    e_y = np.array([0.0, 1.0, 0.0])
    q_end = dv.q[-1]
    height, x_sw, v_sw, width = f.swing_landing(q_end, dv.v[:, -1], normal)
    group.add(height)
    group.add(ca.vertcat(ca.dot(x_sw, normal), ca.dot(x_sw, ca.DM(e_y))))
    v_n = ca.dot(normal, v_sw)
    group.add(v_n, *spec.landing_velocity_bounds_mps)
    group.add(ca.sumsqr(v_sw - v_n * normal), 0.0, spec.landing_tangential_speed_mps**2)
    group.add(width, *spec.step_width_bounds_m)
    # Equal steps: each touchdown one step length ahead of the stance foot along the slope.
    # Periodicity alone fixes only the stride (the sum of two steps) and admits gaits with
    # one foot always in front.
    step = f.p_sw(q_end) - f.p_st(q_end)
    group.add(ca.dot(params["slope"], step) - params["speed"] * dv.duration)


def running_cost(nodes: NodeOutputs, weights: np.ndarray, h):
    """The domain's share of the cost: quadrature of the running cost over its nodes."""
    return h * (nodes.running @ ca.DM(weights))


def add_impacts(
    group: ConstraintGroup,
    opti: ca.Opti,
    fns: dict,
    system: HybridSystem,
    domains: list[DomainVariables],
    spec: GaitSpec,
    normal,
) -> list[tuple[ca.MX, ca.MX]]:
    """Impulse equations, unilateral and friction-cone impulses, the old foot lifting off.

    Returns:
        Per impact, the (internal, contact) impulses [N·s] (new decision variables).
    """
    impulses = []
    for i, impact in enumerate(system.impacts):
        pre, post = domains[i], domains[(i + 1) % len(domains)]
        impulse = IMPULSE_SCALE * opti.variable(N_CONTACT + 4)
        impulses.append((impulse[N_CONTACT:], impulse[:N_CONTACT]))
        momentum, velocity, old_vn = fns[impact.new_stance].impact(
            pre.q[-1], pre.v[:, -1], post.v[:, 0], impulse, normal
        )
        group.add(momentum / IMPULSE_SCALE)
        group.add(velocity)
        impulse_n = ca.dot(normal, impulse[0:3])
        impulse_t = impulse[0:3] - impulse_n * normal
        group.add(impulse_n / IMPULSE_SCALE, 0.0, ca.inf)
        group.add(
            (spec.friction_coefficient**2 * impulse_n**2 - ca.sumsqr(impulse_t)) / IMPULSE_SCALE**2,
            0.0,
            ca.inf,
        )
        group.add(old_vn, 0.0, ca.inf)
    return impulses


def add_periodicity(
    group: ConstraintGroup,
    fns: dict,
    system: HybridSystem,
    domains: list[DomainVariables],
    params: dict,
) -> None:
    """The cycle ends where it started, one stride up the slope; the translation symmetry fixed."""
    total_time = sum(dv.duration for dv in domains)
    shift = params["speed"] * total_time * params["slope"]
    q_start, q_end = domains[0].q[0], domains[-1].q[-1]
    group.add(q_start[:3] - (q_end[:3] - shift))
    group.add(q_start[3:] - q_end[3:])
    # Remove the translation symmetry: first stance foot at x = 0, feet centred on y = 0.
    second = 1 % len(domains)
    f0, f1 = fns[system.domains[0].stance], fns[system.domains[second].stance]
    group.add(f0.p_st(q_start)[0])
    group.add((f0.p_st(q_start)[1] + f1.p_st(domains[second].q[0])[1]) / 2)


def impose(opti: ca.Opti, groups: dict[str, ConstraintGroup]) -> None:
    """Hands the groups to the Opti stack, in order (equalities as such)."""
    for group in groups.values():
        if not group.expressions:
            continue
        g, lb, ub = group.stacked()
        if np.isclose(lb, ub).all():
            opti.subject_to(g - lb == 0)
        else:
            opti.subject_to(opti.bounded(lb, g, ub))
