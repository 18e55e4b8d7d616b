"""The compiled, cached NLP is the same NLP as the reference Opti path (same optimum)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlib.optimization import compiled_nlp
from gaitlib.optimization.problem import build_gait_problem
from gaitlib.optimization.solve import solve
from gaitlib.optimization.spec import GaitSpec, SolverOptions
from gaitlib.optimization.stance import TORQUE_SCALE

QUIET = SolverOptions(print_level=0)


def test_structure_key_ignores_the_operating_point_but_not_the_mesh(robot):
    """One library serves every incline and speed; another mesh or cost weight is another key."""
    base = build_gait_problem(GaitSpec(incline_deg=0.0, speed_mps=0.5, nodes=3), robot)
    other_point = build_gait_problem(GaitSpec(incline_deg=15.0, speed_mps=1.5, nodes=3), robot)
    other_mesh = build_gait_problem(GaitSpec(nodes=4), robot)
    key = compiled_nlp.structure_key
    assert key(base) == key(other_point)
    assert key(base) != key(other_mesh)
    base.retarget(12.0, 1.0)
    assert key(base) == key(other_point)


TIGHT = SolverOptions(print_level=0, tol=1e-9)
"""Both paths solved well past IPOPT's default 1e-6: at 1e-6 their different round-off can stop
them ~2e-5 rad apart on a flat direction of the optimum (decision 0601)."""


@pytest.mark.slow
@pytest.mark.parametrize(("incline_deg", "speed_mps"), [(0.0, 0.5), (12.0, 0.8)])
def test_compiled_solve_reaches_the_reference_optimum(robot, incline_deg, speed_mps):
    """Same start, same IPOPT options: the compiled NLP and the expanded Opti NLP agree."""
    spec = GaitSpec(incline_deg=incline_deg, speed_mps=speed_mps, nodes=3, solver=TIGHT)
    reference = solve(build_gait_problem(spec, robot), compiled=False)
    fast = solve(build_gait_problem(spec, robot), compiled=True)
    assert fast.stats.objective == pytest.approx(reference.stats.objective, rel=1e-8)
    for a, b in zip(fast.domains, reference.domains, strict=True):
        np.testing.assert_allclose(a.q, b.q, atol=1e-6)
        np.testing.assert_allclose(a.tau, b.tau, atol=1e-4)
    assert fast.verify().passed


@pytest.mark.slow
def test_joint_and_torque_limits_reach_ipopt_as_variable_bounds_not_constraint_rows(robot):
    """The library's bounds hold the robot's joint and torque limits as lbx/ubx; of the bounds
    group only the rows coupling two variables (pelvis height above the slope) stay in g."""
    import casadi as ca

    problem = build_gait_problem(GaitSpec(incline_deg=10.0, nodes=3, solver=QUIET), robot)
    path, _ = compiled_nlp.compiled_nlp(problem)
    bounds = ca.external(compiled_nlp.BOUNDS_FUNCTION, str(path))
    opti = problem.opti
    lbx, ubx, lbg, _ = (
        np.asarray(b).ravel() for b in bounds(opti.value(opti.p, opti.value_parameters()))
    )
    raw = problem.domains[0].raw
    position = ca.Function("position", [opti.x], [raw["u"], raw["q"]])
    iu, iq = (np.asarray(i, dtype=int) for i in position(np.arange(problem.n_variables)))
    torque = robot.torque_limits() / TORQUE_SCALE
    np.testing.assert_array_equal(ubx[iu], np.repeat(torque[:, None], iu.shape[1], 1))
    np.testing.assert_array_equal(lbx[iu], -ubx[iu])
    lower, upper = robot.position_limits()
    np.testing.assert_array_equal(lbx[iq[6:]], np.repeat(lower[:, None], iq.shape[1], 1))
    np.testing.assert_array_equal(ubx[iq[6:]], np.repeat(upper[:, None], iq.shape[1], 1))
    height_rows = len(problem.domains) * problem.nodes_per_domain
    assert len(lbg) <= problem.n_constraints - (problem.groups["bounds"].size - height_rows)


def test_a_failed_compile_raises_nlp_build_error_and_leaves_no_library(
    robot, tmp_path, monkeypatch
):
    """Without a C compiler: NlpBuildError naming the command, and nothing in the cache."""
    monkeypatch.setenv("GAITLIB_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("PATH", "")  # no gcc
    problem = build_gait_problem(GaitSpec(nodes=3), robot)
    with pytest.raises(compiled_nlp.NlpBuildError, match="gcc"):
        compiled_nlp.compiled_nlp(problem, log=lambda line: None)
    folder = tmp_path / compiled_nlp.KIND
    assert not list(folder.glob("*.so")) and not list(folder.glob(".build-*"))


def test_the_nlp_path_comes_from_gaitlib_nlp(monkeypatch):
    """Unset or `compiled`: the cached NLP; `expanded`: the reference path; else a ConfigError."""
    from gaitlib.errors import ConfigError
    from gaitlib.optimization.solve import nlp_path_from_environment

    monkeypatch.delenv("GAITLIB_NLP", raising=False)
    assert nlp_path_from_environment() == "compiled"
    monkeypatch.setenv("GAITLIB_NLP", " Expanded ")
    assert nlp_path_from_environment() == "expanded"
    monkeypatch.setenv("GAITLIB_NLP", "fast")
    with pytest.raises(ConfigError, match="GAITLIB_NLP"):
        nlp_path_from_environment()


def test_the_default_falls_back_to_the_expanded_nlp_without_a_c_compiler(
    robot, tmp_path, monkeypatch
):
    """GAITLIB_NLP unset and no gcc: one warning, then IPOPT runs on the expanded NLP (here it
    stops at its iteration limit); asked for explicitly, the compiled NLP raises instead."""
    from gaitlib.optimization.errors import GaitSolveError

    monkeypatch.setenv("GAITLIB_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("PATH", "")
    monkeypatch.delenv("GAITLIB_NLP", raising=False)
    spec = GaitSpec(nodes=3, solver=SolverOptions(print_level=0, max_iter=1))
    problem = build_gait_problem(spec, robot)
    with pytest.raises(compiled_nlp.NlpBuildError, match="no C compiler"):
        solve(problem, compiled=True)
    with (
        pytest.warns(UserWarning, match="expanded NLP instead"),
        pytest.raises(GaitSolveError, match="Maximum_Iterations_Exceeded"),
    ):
        solve(problem)


def test_a_compiler_failure_without_output_still_falls_back_with_a_reason(robot, monkeypatch):
    """A compiler killed without a word on stderr (out of memory) leaves an empty output: the
    default path still warns, naming a reason, and solves the expanded NLP."""
    from gaitlib.optimization import solve as solve_module
    from gaitlib.optimization.errors import GaitSolveError

    def silent_failure(problem, ipopt):
        raise compiled_nlp.NlpBuildError(["gcc"], "")

    monkeypatch.delenv("GAITLIB_NLP", raising=False)
    monkeypatch.setattr(solve_module, "_solve_compiled", silent_failure)
    spec = GaitSpec(nodes=3, solver=SolverOptions(print_level=0, max_iter=1))
    with (
        pytest.warns(UserWarning, match="the C compiler failed: solving the expanded NLP"),
        pytest.raises(GaitSolveError, match="Maximum_Iterations_Exceeded"),
    ):
        solve(build_gait_problem(spec, robot))
