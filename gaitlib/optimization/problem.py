"""Transcription of a periodic hybrid gait into a nonlinear program (CasADi Opti + IPOPT).

:func:`build_gait_problem` returns a :class:`GaitProblem` that can be inspected (variables,
constraint groups, sizes) before :func:`gaitlib.optimization.solve.solve` runs IPOPT on it. It
creates the decision variables here and adds one constraint group after another with the
functions of :mod:`gaitlib.optimization.constraints`; the per-node CasADi functions come from
:mod:`gaitlib.optimization.stance`.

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

import casadi as ca
import numpy as np

from gaitlib.model.cassie import CassieModel, load_cassie
from gaitlib.model.symbolic import GRAVITY, SymbolicModel
from gaitlib.optimization import constraints as c
from gaitlib.optimization.constraints import ConstraintGroup
from gaitlib.optimization.hybrid import HybridSystem, Side, walking_cycle
from gaitlib.optimization.spec import GaitSpec, PhaseKind, Transcription
from gaitlib.optimization.stance import (
    N_CONTACT,
    TORQUE_SCALE,
    side_sign_of,
    slope_direction,
    stance_functions,
    terrain_normal,
)
from gaitlib.optimization.variables import ACCELERATION_SCALE, DomainVariables, domain_variables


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
    nlp_solver: object | None = None  # the compiled NLP's solver (solve(compiled=True))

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


def _node_parameters(spec: GaitSpec, mg: float, stance: Side) -> ca.DM:
    """The ``par`` input of the node function: friction, weight, cost weights, side, Baumgarte."""
    return ca.DM(
        [
            spec.friction_coefficient,
            mg,
            spec.weights.stance_ankle,
            spec.weights.torque,
            spec.weights.acceleration,
            side_sign_of(stance),
            c.BAUMGARTE_RAD_PER_S,
        ]
    )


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
    fns = stance_functions(sym)
    opti = ca.Opti()
    n, nu = sym.n, len(robot.actuator_names)
    hs = spec.transcription is Transcription.HERMITE_SIMPSON
    n_nodes = 2 * spec.nodes + 1 if hs else spec.nodes + 1
    phases = np.linspace(0.0, 1.0, n_nodes)
    # The operating point is a set of NLP parameters, so one built (and set-up) solver serves
    # every incline and speed of a library: see GaitProblem.retarget.
    params = {
        "normal": opti.parameter(3),
        "slope": opti.parameter(3),
        "tan_incline": opti.parameter(),
        "speed": opti.parameter(),
    }
    mg = sym.total_mass * GRAVITY
    groups = {name: ConstraintGroup(name) for name in c.GROUP_NAMES}

    domains: list[DomainVariables] = []
    cost = 0
    for domain in system.domains:
        f = fns[domain.stance]
        previous = domains[-1] if domains else None
        dv = domain_variables(opti, spec, domain.stance, n, nu, n_nodes, mg, previous)
        if spec.free_step_duration:
            groups["bounds"].add(dv.duration, *spec.step_duration_bounds_s)
        domains.append(dv)
        h = dv.duration / spec.nodes  # collocation interval
        weights = c.add_collocation(groups["collocation"], dv, spec, h)
        p_st_0 = f.p_st(dv.q[0])
        if spec.phase is PhaseKind.STATE:
            xi = c.state_phase(dv, params["slope"], p_st_0)
            s_row = ca.horzcat(*[(x - xi[0]) / (xi[-1] - xi[0]) for x in xi])
        else:
            xi, s_row = None, ca.DM(phases).T
        par = _node_parameters(spec, mg, domain.stance)
        nodes = c.evaluate_nodes(f, dv, s_row, p_st_0, params["normal"], par)
        c.add_dynamics(groups, nodes)
        c.add_virtual_constraints(
            groups["virtual_constraints"], f, dv, nodes, spec, phases, xi, params["slope"]
        )
        c.add_contact(groups["contact_wrench"], nodes, spec)
        c.add_swing_foot(groups["swing_foot"], nodes, spec)
        cost = cost + c.running_cost(nodes, weights, h)
        c.add_bounds(groups["bounds"], dv, spec, robot, params["tan_incline"], TORQUE_SCALE)
        c.add_guard(groups["guard"], f, dv, spec, params)

    impulses = c.add_impacts(groups["impact"], opti, fns, system, domains, spec, params["normal"])
    c.add_periodicity(groups["periodicity"], fns, system, domains, params)
    c.impose(opti, groups)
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


__all__ = [
    "ACCELERATION_SCALE",
    "N_CONTACT",
    "TORQUE_SCALE",
    "ConstraintGroup",
    "DomainVariables",
    "GaitProblem",
    "build_gait_problem",
]
