"""Gait optimization: specification, transcription, solve, independent verification, export."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from gaitlib.errors import ConfigError
from gaitlib.generation.records import UnverifiedGaitError, export_gait, solution_from_record
from gaitlib.library import GaitLibrary
from gaitlib.model.cassie import load_cassie
from gaitlib.optimization.hybrid import Domain, HybridSystem, Impact, Side, walking_cycle
from gaitlib.optimization.problem import build_gait_problem
from gaitlib.optimization.solve import solve
from gaitlib.optimization.spec import GaitSpec, SolverOptions
from gaitlib.verification import verify_gait

COARSE_NODES = 5


def coarse(incline_deg: float, speed_mps: float = 0.5) -> GaitSpec:
    return GaitSpec(
        incline_deg=incline_deg,
        speed_mps=speed_mps,
        nodes=COARSE_NODES,
        solver=SolverOptions(print_level=0),
    )


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("incline_deg", 25.0),
        ("incline_deg", -1.0),
        ("speed_mps", -0.1),
        ("speed_mps", float("nan")),
        ("nodes", 1),
        ("bezier_degree", 1),
        ("friction_coefficient", 0.0),
        ("step_duration_s", 5.0),
    ],
)
def test_spec_refuses_out_of_range_values_naming_the_field(field, value):
    """Every bad setting raises ConfigError naming the field before anything is built."""
    with pytest.raises(ConfigError, match=field):
        GaitSpec(**{field: value})


def test_hybrid_system_refuses_an_impact_that_does_not_lead_to_the_next_domain():
    """A cycle whose impact lands the wrong foot is rejected as data, not at solve time."""
    with pytest.raises(ConfigError, match="new_stance"):
        HybridSystem(
            domains=(Domain("a", Side.RIGHT), Domain("b", Side.LEFT)),
            impacts=(Impact("x", Side.RIGHT), Impact("y", Side.RIGHT)),
        )


def test_problem_can_be_inspected_before_solving():
    """The NLP reports its size and constraint groups; the walking cycle has two domains."""
    problem = build_gait_problem(coarse(0.0))
    assert len(problem.domains) == len(walking_cycle().domains) == 2
    assert problem.nodes_per_domain == 2 * COARSE_NODES + 1
    assert problem.n_variables > 1000 and problem.n_constraints > problem.n_variables / 2
    for group in ("dynamics", "collocation", "impact", "periodicity", "virtual_constraints"):
        assert problem.groups[group].size > 0
    assert "dynamics" in problem.summary()


@pytest.fixture(scope="module")
def flat_solution():
    return solve(build_gait_problem(coarse(0.0)))


@pytest.fixture(scope="module")
def steep_solution():
    return solve(build_gait_problem(coarse(20.0)))


@pytest.mark.slow
def test_coarse_flat_gait_converges_and_passes_independent_verification(flat_solution):
    """IPOPT converges and Pinocchio, from the samples only, finds the physics consistent."""
    report = flat_solution.verify()
    assert flat_solution.stats.success
    assert report.passed, report.table()
    assert report["dynamics_node"].value < 1e-2
    assert report["stance_slip"].value < 1e-3


@pytest.mark.slow
def test_coarse_twenty_degree_gait_converges_and_verifies(steep_solution):
    """A 20° incline gait lands each foot on the slope and walks uphill at the set speed."""
    report = steep_solution.verify()
    assert report.passed, report.table()
    incline = np.radians(20.0)
    for d in steep_solution.domains:
        p = d.q[0, :3]
        assert p[2] > p[0] * np.tan(incline), "the pelvis stays above the slope"
    dx = steep_solution.domains[-1].q[-1, 0] - steep_solution.domains[0].q[0, 0]
    assert dx > 0, "walks uphill (+x)"


@pytest.mark.slow
def test_gait_is_periodic_symmetric_and_the_ankle_cost_keeps_ankle_torque_small(flat_solution):
    """After two impacts the state repeats; both steps have the nominal length; the stance
    ankle motor barely works."""
    d0, d1 = flat_solution.domains
    shift = flat_solution.spec.speed_mps * (d0.duration_s + d1.duration_s)
    np.testing.assert_allclose(d1.q[-1, 0] - d0.q[0, 0], shift, atol=1e-6)
    np.testing.assert_allclose(d1.q[-1, 3:], d0.q[0, 3:], atol=1e-6)
    for d in flat_solution.domains:
        step = d.outputs[-1, 5]  # swing_foot_x at touchdown: swing - stance contact point
        assert step == pytest.approx(flat_solution.spec.step_length_m, abs=1e-6), d.stance
        assert d.outputs[-1, 6] * (1 if d.stance is Side.RIGHT else -1) > 0.1, "feet apart"
    assert flat_solution.peak_stance_ankle_torque_Nm < 5.0
    assert flat_solution.peak_torque_ratio <= 1.0 + 1e-6


@pytest.mark.slow
def test_verifier_catches_a_gait_whose_torques_were_tampered_with(flat_solution):
    """Scaling the stored torques by 10 % breaks the recomputed equations of motion."""
    domains = [
        replace(d, tau=d.tau * 1.1) if i == 0 else d
        for i, d in enumerate(flat_solution.pinocchio_domains)
    ]
    report = verify_gait(
        load_cassie(),
        domains,
        incline_deg=0.0,
        speed_mps=0.5,
        friction_coefficient=0.6,
    )
    assert not report.passed
    assert not report["dynamics_node"].passed


@pytest.mark.slow
def test_exported_gait_reverifies_from_the_file_alone(flat_solution, tmp_path):
    """Written, read back and checked again from the HDF5 samples: still verified."""
    path = export_gait(tmp_path / "flat.h5", flat_solution)
    library = GaitLibrary.open(path)
    (record,) = library.gaits.values()
    assert record.verification["verified"] is True
    report = verify_gait(
        load_cassie(),
        record.domains,
        incline_deg=record.incline_deg,
        speed_mps=record.speed_mps,
        friction_coefficient=record.friction_coefficient,
    )
    assert report.passed, report.table()
    warm = solution_from_record(record, load_cassie())
    np.testing.assert_allclose(warm.domains[0].q, flat_solution.domains[0].q)


@pytest.mark.slow
def test_failed_verification_writes_nothing(flat_solution, tmp_path):
    """An unverified gait is refused before any file is created."""
    from gaitlib.verification import VerifyTolerances

    strict = VerifyTolerances(dynamics_midpoint_N=1e-9)
    with pytest.raises(UnverifiedGaitError, match="dynamics_midpoint"):
        export_gait(tmp_path / "x.h5", flat_solution, flat_solution.verify(strict))
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize(
    "args",
    [
        ["--incline", "25"],
        ["--incline", "abc"],
        ["--speed", "-1"],
        ["--speed", "nan"],
        ["--incline", "5", "--nodes", "0"],
    ],
)
def test_generate_refuses_bad_input_with_exit_code_two(args, tmp_path):
    """Bad input is refused before any solving: exit code 2, one-line reason, no file."""
    out = tmp_path / "g.h5"
    result = subprocess.run(
        [sys.executable, "-m", "gaitlib.cli", "generate", *args, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.slow
def test_generate_solver_failure_exits_one_names_the_status_and_writes_nothing(tmp_path):
    """An iteration limit too small to converge: exit 1, IPOPT status and worst group named."""
    out = tmp_path / "g.h5"
    result = subprocess.run(
        [
            *(sys.executable, "-m", "gaitlib.cli", "generate", "--nodes", "3"),
            *("--max-iter", "2", "--quiet", "--out", str(out)),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 1, result.stdout + result.stderr
    assert "Maximum_Iterations_Exceeded" in result.stderr
    assert "group '" in result.stderr
    assert not out.exists()
