"""The runtime walking controller (gaitlib.control): isolation, load checks, faults, dynamics.

A structurally complete test gait is built here from the design model: every sample is the
standing pose at rest, the outputs are held at their standing values and the nominal ALIP
quantities come from :func:`gaitlib.alip.synthetic_gait`. It is not a walking gait; it lets
the load checks, the fault handling and the timing be tested without an optimized library.
The dynamics are checked against Pinocchio's own constrained forward dynamics.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from synthetic_gaits import robot_state, single_gait, standing_gait, standing_q

from gaitlib.control.gaits import REQUIRED_EXTRAS, LibraryRefusedError
from gaitlib.control.interface import RobotState
from gaitlib.control.output_dynamics import OutputDynamics
from gaitlib.control.walking import WalkingController, joint_torques
from gaitlib.library import write_library

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def library_path(robot, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("control") / "standing.h5"
    write_library(path, *single_gait(standing_gait(robot)))
    return path


# --- isolation ----------------------------------------------------------------------------------
def test_importing_the_controller_does_not_import_the_optimizer():
    """gaitlib.control and its walking controller load without gaitlib.optimization."""
    code = (
        "import sys, gaitlib.control, gaitlib.control.walking; "
        "from gaitlib.control import WalkingController; "
        "bad = [m for m in sys.modules if m.startswith('gaitlib.optimization')]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


# --- load checks --------------------------------------------------------------------------------
def test_a_library_without_the_nominal_alip_extras_is_refused_naming_them(robot, tmp_path):
    """Loading a gait that lacks alip/* extras raises LibraryRefusedError listing them."""
    path = tmp_path / "bad.h5"
    missing = ("alip/L_sagittal", "alip/theta_lateral")
    write_library(path, *single_gait(standing_gait(robot, drop_extras=missing)))
    with pytest.raises(LibraryRefusedError) as info:
        WalkingController(path)
    message = str(info.value)
    assert all(name in message for name in missing)
    assert info.value.gait_id == "incline_00.0deg_speed_0.50mps"
    assert set(missing) <= set(REQUIRED_EXTRAS)


def test_a_file_that_is_not_a_library_is_refused(tmp_path):
    """A missing or non-HDF5 file raises LibraryRefusedError, not an HDF5 error."""
    path = tmp_path / "not_a_library.h5"
    path.write_text("hello")
    with pytest.raises(LibraryRefusedError):
        WalkingController(path)


# --- faults -------------------------------------------------------------------------------------
def test_the_tick_never_raises_and_stops_with_damping_on_bad_states(robot, library_path):
    """NaN, infinite, missing and absurd states give finite torques and are counted."""
    controller = WalkingController(library_path)
    q = standing_q(robot)
    good = robot_state(robot, q, np.zeros(robot.nv))
    controller.reset(good)
    torques = controller.step(good, 0.0)
    assert set(torques) == set(robot.actuator_names)
    assert all(math.isfinite(x) for x in torques.values())

    nan_joints = dict(good.joint_position_rad, **{"left-knee": float("nan")})
    bad_states = [
        RobotState(0.001, nan_joints, good.joint_velocity_radps),
        RobotState(0.002, good.joint_position_rad, {}),  # rates missing
        RobotState(
            0.003,
            good.joint_position_rad,
            good.joint_velocity_radps,
            pelvis_quaternion_in_world=np.array([np.inf, 0.0, 0.0, 0.0]),
        ),
        RobotState(
            0.004,
            good.joint_position_rad,
            good.joint_velocity_radps,
            pelvis_quaternion_in_world=np.zeros(4),
        ),
    ]
    for state in bad_states:
        torques = controller.step(state, state.time_s)
        assert all(math.isfinite(x) for x in torques.values())
    assert controller.status.fallbacks.get("invalid_state") == len(bad_states)
    # A NaN time is a fault too, and the controller recovers on the next good state.
    assert all(math.isfinite(x) for x in controller.step(good, float("nan")).values())
    assert all(math.isfinite(x) for x in controller.step(good, 0.01).values())


def test_a_state_far_outside_the_model_falls_back_instead_of_raising(robot, library_path):
    """Joint angles of 1e6 rad and rates of 1e9 rad/s still give finite torques."""
    controller = WalkingController(library_path)
    q = standing_q(robot)
    controller.reset(robot_state(robot, q, np.zeros(robot.nv)))
    q_bad = q.copy()
    q_bad[7:] = 1e6
    v_bad = np.full(robot.nv, 1e9)
    torques = controller.step(robot_state(robot, q_bad, v_bad, 0.1), 0.1)
    assert all(math.isfinite(x) for x in torques.values())


# --- dynamics -----------------------------------------------------------------------------------
def _constrained_state(robot, seed: int):
    """Standing pose and a random velocity that respects the stance and internal constraints."""
    rng = np.random.default_rng(seed)
    q = standing_q(robot)
    q[7:] += rng.normal(scale=0.02, size=14)
    dynamics = OutputDynamics(robot)
    out = dynamics.evaluate(q, np.zeros(robot.nv), "right")
    v = out.joint_map @ rng.normal(scale=0.5, size=10)
    return q, v, dynamics


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_output_accelerations_match_pinocchio_constrained_forward_dynamics(robot, seed):
    """ÿ = A u + b equals J_y q̈ + J̇_y q̇ with q̈ from pin.forwardDynamics (KKT) and J̇ by FD."""
    q, v, dynamics = _constrained_state(robot, seed)
    out = dynamics.evaluate(q, v, "right")
    u = np.random.default_rng(10 + seed).normal(scale=20.0, size=10)
    model, data = robot.pinocchio, robot.pinocchio.createData()
    tau = np.zeros(robot.nv)
    tau[robot.actuator_indices] = u
    # Constraint rows and drift by finite differences of the velocity-level constraint.
    Jc = _constraint_rows(robot, q)
    eps = 1e-5
    ahead, behind = pin.integrate(model, q, v * eps), pin.integrate(model, q, -v * eps)
    drift = (_constraint_rows(robot, ahead) @ v - _constraint_rows(robot, behind) @ v) / (2 * eps)
    pin.computeAllTerms(model, data, q, v)
    qdd = pin.forwardDynamics(model, data, q, v, tau, Jc, drift, 1e-12)  # J q̈ + drift = 0
    # Output acceleration by central differences of the output rate along the motion.
    dy_next = dynamics.evaluate(ahead, v + qdd * eps, "right").dy
    dy_prev = dynamics.evaluate(behind, v - qdd * eps, "right").dy
    ydd_fd = (dy_next - dy_prev) / (2 * eps)
    # The pelvis Euler rows leave out d(E⁻¹)/dt·ω: compare them loosely.
    np.testing.assert_allclose((out.A @ u + out.b)[2:], ydd_fd[2:], rtol=1e-3, atol=5e-3)
    np.testing.assert_allclose((out.A @ u + out.b)[:2], ydd_fd[:2], atol=0.2)


def _constraint_rows(robot, q):
    """The 9 single-support constraint rows (right stance), rebuilt here independently."""
    model, data = robot.pinocchio, robot.pinocchio.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    foot = model.getFrameId(robot.description.contact("right").frame)
    J = pin.getFrameJacobian(model, data, foot, pin.ReferenceFrame.LOCAL)[[0, 1, 2, 4, 5]]
    rows = [J]
    for side, closure in zip(("left", "right"), robot.description.closures, strict=True):
        shin = np.zeros((1, robot.nv))
        shin[0, robot.index(f"{side}-shin")] = 1.0
        fa, fb = model.getFrameId(closure.frame_a), model.getFrameId(closure.frame_b)
        d = data.oMf[fa].translation - data.oMf[fb].translation
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        Jab = (
            pin.getFrameJacobian(model, data, fa, world)[:3]
            - pin.getFrameJacobian(model, data, fb, world)[:3]
        )
        rows += [shin, (d @ Jab / np.linalg.norm(d))[None, :]]
    return np.vstack(rows)


def test_solving_for_the_inputs_inverts_the_output_dynamics(robot):
    """solve_inputs returns the torques that produced ÿ, with the stance toe held at its value."""
    q, v, dynamics = _constrained_state(robot, 3)
    out = dynamics.evaluate(q, v, "right")
    u = np.random.default_rng(4).normal(scale=20.0, size=10)
    toe = robot.actuator_names.index("right-foot")
    back = OutputDynamics.solve_inputs(out, out.A @ u + out.b, toe, u[toe])
    np.testing.assert_allclose(back, u, atol=1e-6)


def test_the_joint_correction_cancels_output_errors_to_first_order(robot):
    """Moving the joints by joint_corrections(e) changes the outputs by −e (stance foot fixed)."""
    q, v, dynamics = _constrained_state(robot, 5)
    out = dynamics.evaluate(q, v, "right")
    error = np.random.default_rng(6).normal(scale=0.01, size=9)
    dq, _ = OutputDynamics.joint_corrections(out, error, error)
    assert dq[robot.actuator_names.index("right-foot")] == 0.0  # the stance toe is the MPC's
    eps = 1e-3
    moved = dynamics.evaluate(
        pin.integrate(robot.pinocchio, q, out.joint_map @ dq * eps), v, "right"
    )
    np.testing.assert_allclose((moved.y - out.y) / eps, -error, atol=2e-4)
    # ... and the stance foot does not move.
    np.testing.assert_allclose(moved.stance_point_world_m, out.stance_point_world_m, atol=1e-6)


def test_outputs_of_the_standing_pose_have_the_documented_meaning(robot):
    """Standing: pelvis level, CoM ≈ 0.89 m above the stance sole, feet 0.26 m apart, soles flat."""
    q = standing_q(robot)
    y = OutputDynamics(robot).evaluate(q, np.zeros(robot.nv), "right").y
    assert abs(y[0]) < 1e-2 and abs(y[1]) < 0.05
    assert 0.8 < y[4] < 0.95
    assert abs(y[5]) < 0.02 and 0.2 < y[6] < 0.3 and abs(y[7]) < 1e-6
    assert abs(y[8]) < 1e-3


def test_on_the_gait_state_the_tick_returns_the_gait_torques(robot):
    """At an exact gait sample (zero output error) the torques equal the gait's tau.

    Needs an optimized library: ``library/*.h5`` in the repository (skipped without one).
    """
    from gaitlib.control.config import WalkingConfig

    files = sorted((ROOT / "library").glob("*.h5"))
    if not files:
        pytest.skip("no optimized gait library in library/ (the lead writes them)")
    config = WalkingConfig().replace(
        launch={"duration_s": 0.0},
        ankle={"use_mpc": False},
        placement={"lateral": False, "sagittal_gain": 0.0},
        heading={"gain": 0.0},
    )
    controller = WalkingController(files[0], config=config)
    gait = controller.library.gaits[controller.start_gait.gait_id]
    domain = gait.domains[0]
    k = len(domain.t) // 2
    q, v = np.array(domain.q[k]), np.array(domain.v[k])
    t = float(domain.t[k] - domain.t[0])
    first = robot_state(robot, np.array(domain.q[0]), np.array(domain.v[0]))
    controller.reset(first)
    torques = controller.step(robot_state(robot, q, v, t), t)
    joint = joint_torques(controller, torques)
    assert np.abs(controller.status.output_error).max() < 0.05
    np.testing.assert_allclose(joint, domain.tau[k], atol=0.05 * np.abs(domain.tau).max() + 2.0)
