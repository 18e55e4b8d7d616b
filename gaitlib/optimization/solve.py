"""Solve a :class:`~gaitlib.optimization.problem.GaitProblem` with IPOPT.

``solve(problem)`` sets the initial guess (the kinematic guess, or a warm start from an existing
solution), runs IPOPT (MUMPS, exact Hessian from CasADi), and returns a
:class:`~gaitlib.optimization.solution.GaitSolution`. A failure raises :class:`GaitSolveError`,
which names IPOPT's status and the constraint group with the largest violation.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable
from dataclasses import replace

import casadi as ca
import numpy as np

from gaitlib.bezier import fit
from gaitlib.errors import ConfigError
from gaitlib.model.cassie import CassieModel, load_cassie
from gaitlib.model.symbolic import GRAVITY
from gaitlib.optimization.compiled_nlp import NlpBuildError, nlp_solver
from gaitlib.optimization.errors import GaitSolveError
from gaitlib.optimization.initial_guess import DomainGuess, kinematic_guess
from gaitlib.optimization.problem import GaitProblem, build_gait_problem
from gaitlib.optimization.solution import DomainSolution, GaitSolution, SolverStats
from gaitlib.optimization.spec import GaitSpec, PhaseKind, Transcription
from gaitlib.optimization.stance import (
    TORQUE_SCALE,
    contact_wrench_from_multipliers,
    stance_functions,
)
from gaitlib.optimization.variables import ACCELERATION_SCALE

SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}


def _guess_from_solution(problem: GaitProblem, solution: GaitSolution) -> list[DomainGuess]:
    """Resample a solution onto this problem's nodes (linear in phase)."""
    phases = problem.phases
    out = []
    for d in solution.domains:
        s_old = (d.t - d.t[0]) / (d.t[-1] - d.t[0])

        def res(x: np.ndarray, s_old: np.ndarray = s_old) -> np.ndarray:
            return np.stack([np.interp(phases, s_old, col) for col in np.asarray(x).T], axis=1)

        out.append(
            DomainGuess(
                q=res(d.q),
                v=res(d.v),
                a=res(d.a),
                tau=res(d.tau),
                multipliers=res(d.contact_multipliers),
                internal=res(d.internal_forces),
                alpha=_alpha_for(problem, d, res),
                duration=d.duration_s,
            )
        )
    return out


def _alpha_for(problem: GaitProblem, d: DomainSolution, resample: Callable) -> np.ndarray:
    """The domain's Bézier coefficients, refitted when the degree changes."""
    degree = problem.spec.bezier_degree
    if d.alpha.shape[1] == degree + 1:
        return d.alpha
    return fit(problem.phases, resample(d.outputs).T, degree)


def _set_initial(problem: GaitProblem, guesses: list[DomainGuess]) -> None:
    opti = problem.opti
    mg = problem.sym.total_mass * GRAVITY
    for k, (dv, g) in enumerate(zip(problem.domains, guesses, strict=True)):
        raw = dv.raw
        opti.set_initial(raw["q"], (g.q if k == 0 else g.q[1:]).T)
        opti.set_initial(raw["v"], g.v.T)
        opti.set_initial(raw["a"], g.a.T / ACCELERATION_SCALE)
        opti.set_initial(raw["u"], g.tau.T / TORQUE_SCALE)
        opti.set_initial(raw["w"], g.multipliers.T / mg)
        opti.set_initial(raw["l"], g.internal.T / TORQUE_SCALE)
        opti.set_initial(raw["alpha"], g.alpha)
        if raw["T"] is not None:
            opti.set_initial(raw["T"], g.duration)


def constraint_violations(problem: GaitProblem, value: Callable) -> dict[str, float]:
    """Worst violation of each constraint group at the values ``value`` returns."""
    out = {}
    for name, group in problem.groups.items():
        if not group.expressions:
            continue
        g, lb, ub = group.stacked()
        val = np.asarray(value(g), dtype=float).ravel()
        viol = np.maximum(lb - val, 0.0) + np.maximum(val - ub, 0.0)
        out[name] = float(viol.max()) if viol.size else 0.0
    return out


def nlp_path_from_environment() -> str:
    """``GAITLIB_NLP``: ``compiled`` (default, decision 0601) or ``expanded``."""
    value = os.environ.get("GAITLIB_NLP", "compiled").strip().lower() or "compiled"
    if value not in ("expanded", "compiled"):
        raise ConfigError("GAITLIB_NLP", value, "'expanded' or 'compiled'")
    return value


def solve(
    problem: GaitProblem,
    warm_start: GaitSolution | None = None,
    *,
    verbose: bool | None = None,
    compiled: bool | None = None,
) -> GaitSolution:
    """Run IPOPT on ``problem`` and return the solution.

    Args:
        problem: From :func:`~gaitlib.optimization.problem.build_gait_problem`.
        warm_start: A solution (e.g. of a nearby incline or speed) to start from instead of
            the kinematic guess.
        verbose: Print IPOPT's iteration log (default: ``spec.solver.print_level > 0``).
        compiled: Solve the NLP compiled once per problem structure and cached
            (:mod:`gaitlib.optimization.compiled_nlp`: ~0.2 GB instead of 1.8 GB, no
            per-process set-up once cached, ~1-3 min of gcc on the first use of a structure);
            ``False`` solves through CasADi's Opti stack with the graph expanded in memory (the
            reference path, same optimum; 7-15 s of set-up per problem). ``None`` (default):
            ``GAITLIB_NLP`` (``compiled`` unless set to ``expanded``); when unset and no C
            compiler is found, the expanded path with a warning (decision 0601).

    Raises:
        GaitSolveError: IPOPT did not converge.
    """
    implicit = compiled is None and not os.environ.get("GAITLIB_NLP", "").strip()
    if compiled is None:
        compiled = nlp_path_from_environment() == "compiled"
    spec = problem.spec
    opts = spec.solver
    t0 = time.perf_counter()
    guesses = _guess_from_solution(problem, warm_start) if warm_start else kinematic_guess(problem)
    _set_initial(problem, guesses)
    print_level = opts.print_level if verbose is None else (opts.print_level if verbose else 0)
    ipopt = {
        "linear_solver": opts.linear_solver,
        "tol": opts.tol,
        "constr_viol_tol": opts.constraint_tol,
        "acceptable_tol": max(opts.tol * 100, 1e-4),
        "acceptable_constr_viol_tol": opts.constraint_tol * 10,
        "acceptable_iter": 10,
        "max_iter": opts.max_iter,
        "mu_strategy": "adaptive",
        "print_level": print_level,
        "sb": "yes",
    }
    if warm_start is not None:  # start close to the optimum: small barrier, keep the point
        ipopt.update({"mu_init": 1e-4, "warm_start_init_point": "yes", "bound_push": 1e-6})
    if compiled:
        try:
            value, stats, failed, setup_s = _solve_compiled(problem, ipopt)
        except NlpBuildError as err:
            if not implicit:
                raise
            reason = (err.output.strip().splitlines() or ["the C compiler failed"])[-1]
            warnings.warn(
                f"{reason}: solving the expanded NLP instead "
                "(set GAITLIB_NLP=expanded to skip the compiled one)",
                stacklevel=2,
            )
            compiled = False
    if not compiled:
        value, stats, failed = _solve_opti(problem, ipopt)
    wall = time.perf_counter() - t0
    if not compiled:
        setup_s = max(wall - float(stats.get("t_wall_total", wall)), 0.0)
    status = str(stats.get("return_status", "unknown"))
    violations = constraint_violations(problem, value)
    worst_group = max(violations, key=violations.get)
    iterations = int(stats.get("iter_count", -1))
    if failed is not None or status not in SUCCESS:
        raise GaitSolveError(status, worst_group, violations[worst_group], iterations) from failed
    solver_stats = SolverStats(
        status=status,
        success=True,
        iterations=iterations,
        wall_time_s=wall,
        setup_time_s=setup_s,
        objective=float(value(problem.cost)),
        max_constraint_violation=violations[worst_group],
        worst_group=worst_group,
    )
    return _extract(problem, value, solver_stats)


def _solve_opti(problem: GaitProblem, ipopt: dict):
    """The reference path: Opti expands the whole NLP and differentiates it in memory."""
    if problem.solver_options != ipopt:  # set-up (expansion, derivatives) only when needed
        problem.opti.solver(
            "ipopt",
            {
                "expand": True,
                "detect_simple_bounds": True,
                "print_time": False,
                "record_time": True,
            },
            ipopt,
        )
        problem.solver_options = dict(ipopt)
    failed = None
    try:
        sol = problem.opti.solve()
        value = sol.value
    except RuntimeError as err:
        failed = err
        value = problem.opti.debug.value
    return value, problem.opti.stats(), failed


def _solve_compiled(problem: GaitProblem, ipopt: dict):
    """IPOPT on the cached compiled NLP, fed the Opti problem's guess and parameters."""
    setup_s = 0.0
    if problem.nlp_solver is None or problem.solver_options != ipopt:
        started = time.perf_counter()
        problem.nlp_solver, _ = nlp_solver(problem, ipopt)
        problem.solver_options = dict(ipopt)
        setup_s = time.perf_counter() - started
    opti = problem.opti
    parameters = opti.value_parameters()
    failed = None
    try:
        result = problem.nlp_solver(
            opti.value(opti.x, opti.initial()), opti.value(opti.p, parameters)
        )
    except RuntimeError as err:
        failed, result = err, None
    stats = problem.nlp_solver.stats()
    x = result["x"] if result is not None else opti.value(opti.x, opti.initial())
    p = opti.value(opti.p, parameters)

    def value(expr):
        out = ca.Function("value", [opti.x, opti.p], [expr])(x, p)
        return float(out) if out.numel() == 1 else out.full()

    return value, stats, failed, setup_s


def _extract(problem: GaitProblem, value: Callable, stats: SolverStats) -> GaitSolution:
    robot, sym, spec = problem.robot, problem.sym, problem.spec
    domains = []
    t_start = 0.0
    for dv in problem.domains:
        q = np.array(value(ca.horzcat(*dv.q))).T
        lam = np.array(value(dv.multipliers)).T
        wrench = np.array(
            [
                np.array(
                    contact_wrench_from_multipliers(sym, dv.stance, qk, lk, spec.incline_rad)
                ).ravel()
                for qk, lk in zip(q, lam, strict=True)
            ]
        )
        duration = float(value(dv.duration)) if not isinstance(dv.duration, float) else dv.duration
        t = t_start + problem.phases * duration
        t_start = t[-1]
        h = stance_functions(sym)[dv.stance].h
        outputs = np.array([np.array(h(qk)).ravel() for qk in q])
        dom = DomainSolution(
            stance=dv.stance,
            contact_frame=robot.description.contact(dv.stance.value).frame,
            t=t,
            q=q,
            v=np.array(value(dv.v)).T,
            a=np.array(value(dv.a)).T,
            tau=np.array(value(dv.tau)).T,
            wrench=wrench,
            internal_forces=np.array(value(dv.internal)).T,
            contact_multipliers=lam,
            alpha=np.array(value(dv.alpha)),
            outputs=outputs,
        )
        domains.append(dom)
    return GaitSolution(spec=spec, robot=robot, domains=tuple(domains), stats=stats)


COARSE_NODES = 5


def optimize_gait(
    spec: GaitSpec,
    warm_start: GaitSolution | None = None,
    *,
    robot: CassieModel | None = None,
    coarse_nodes: int = COARSE_NODES,
    verbose: bool | None = None,
) -> GaitSolution:
    """Build and solve ``spec``; without a warm start, solve a coarse mesh first.

    A cold start at 10 intervals per step took IPOPT 774 iterations; solving at
    ``coarse_nodes`` first and refining took 59 + 20. Trapezoidal and state-phase
    problems start from a coarse Hermite-Simpson, time-phase solution.
    """
    robot = robot or load_cassie()
    show = spec.solver.print_level > 0 if verbose is None else verbose
    # The coarse stage is always Hermite-Simpson with a time phase: cold trapezoidal and
    # state-phase solves converge poorly from the kinematic guess (1000 iterations without
    # convergence measured for trapezoidal), but well from a Hermite-Simpson solution.
    coarse = replace(
        spec, nodes=coarse_nodes, transcription=Transcription.HERMITE_SIMPSON, phase=PhaseKind.TIME
    )
    needs_coarse = warm_start is None and (spec.nodes > coarse_nodes or coarse != spec)
    stages = [coarse] if needs_coarse else []
    for stage in [*stages, spec]:
        problem = build_gait_problem(stage, robot)
        if show:
            print(problem.summary(), flush=True)
        warm_start = solve(problem, warm_start=warm_start, verbose=verbose)
    return warm_start
