"""CasADi dynamics and kinematics against Pinocchio at seeded random states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gaitlib.model.cassie import internal_constraint_residual, load_cassie, standing_configuration
from gaitlib.model.symbolic import SymbolicModel, pinocchio_reference

N_STATES = 50
RTOL = 1e-9
FRAMES = ("left-foot-contact", "right-toe", "left-achilles-heel", "right-achilles-hip")


@pytest.fixture(scope="module")
def sym() -> SymbolicModel:
    return SymbolicModel(load_cassie())


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(20261213)
    robot = load_cassie()
    lower, upper = robot.position_limits()
    out = []
    for _ in range(N_STATES):
        q = np.concatenate(
            [rng.uniform(-1, 1, 3), rng.uniform(-0.6, 0.6, 3), rng.uniform(lower, upper)]
        )
        out.append((q, rng.uniform(-2, 2, 20), rng.uniform(-5, 5, 20)))
    return out


def _close(a, b, what):
    b = np.asarray(b, dtype=float)
    a = np.asarray(a, dtype=float).reshape(b.shape)  # CasADi returns column vectors
    scale = max(1.0, float(np.abs(b).max()))
    err = float(np.abs(a - b).max()) / scale
    assert err < RTOL, f"{what}: relative error {err:.2e}"


def test_inverse_dynamics_mass_matrix_and_bias_match_pinocchio(sym, states):
    """RNEA, CRBA (with armature) and the bias term agree with Pinocchio to 1e-9 relative."""
    model, data = pinocchio_reference(sym.robot)
    for q, v, a in states:
        _close(sym.inverse_dynamics(q, v, a), pin.rnea(model, data, q, v, a), "tau")
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        _close(sym.mass_matrix(q), M, "M")
        _close(sym.bias(q, v), pin.nonLinearEffects(model, data, q, v), "h")
        _close(sym.gravity(q), pin.computeGeneralizedGravity(model, data, q), "g")


def test_frame_kinematics_match_pinocchio(sym, states):
    """Position, rotation, world-aligned and local Jacobians and J̇v of contact/anchor frames."""
    model, data = pinocchio_reference(sym.robot)
    for q, v, _ in states[:20]:
        pin.forwardKinematics(model, data, q, v, np.zeros(20))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for name in FRAMES:
            fid = model.getFrameId(name)
            _close(sym.frame_position(name)(q), data.oMf[fid].translation, f"{name} p")
            _close(sym.frame_rotation(name)(q), data.oMf[fid].rotation, f"{name} R")
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            _close(sym.frame_jacobian(name)(q), J, f"{name} J")
            _close(
                sym.frame_jacobian_local(name)(q),
                pin.getFrameJacobian(model, data, fid, pin.LOCAL),
                f"{name} J local",
            )
            acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            _close(sym.frame_jdot_v(name)(q, v), acc.vector, f"{name} J̇v")


def test_local_jdot_v_is_the_time_derivative_of_the_local_jacobian(sym, states):
    """d/dt (J_local(q) v) at constant v equals frame_jdot_v_local (central differences)."""
    name, eps = "left-foot-contact", 1e-6
    J = sym.frame_jacobian_local(name)
    for q, v, _ in states[:10]:
        fd = (np.array(J(q + eps * v)) - np.array(J(q - eps * v))) @ v / (2 * eps)
        np.testing.assert_allclose(
            np.array(sym.frame_jdot_v_local(name)(q, v)).ravel(), fd, atol=1e-6
        )


def test_com_velocity_and_momentum_match_pinocchio(sym, states):
    """CoM, CoM velocity, centroidal momentum and angular momentum about a point."""
    model, data = pinocchio_reference(sym.robot)
    rng = np.random.default_rng(5)
    for q, v, _ in states:
        com = pin.centerOfMass(model, data, q, v)
        _close(sym.com(q), com, "com")
        _close(sym.com_velocity(q, v), data.vcom[0], "vcom")
        hg = pin.computeCentroidalMomentum(model, data, q, v)
        _close(sym.centroidal_momentum(q, v), hg.vector, "hg")
        p = rng.uniform(-1, 1, 3)
        expected = hg.angular + np.cross(com - p, hg.linear)
        _close(sym.angular_momentum_about(q, v, p), expected, "L about p")


def test_constraint_jacobians_match_central_differences(sym, states):
    """The internal-constraint and frame Jacobians equal central finite differences."""
    eps = 1e-6
    h, Jh = sym.internal_constraints, sym.internal_constraint_jacobian
    p, Jp = sym.frame_position("right-toe"), sym.frame_jacobian("right-toe")
    for q, _, _ in states[:10]:
        fd_h = np.zeros((4, 20))
        fd_p = np.zeros((3, 20))
        for j in range(20):
            dq = np.zeros(20)
            dq[j] = eps
            fd_h[:, j] = (np.array(h(q + dq)) - np.array(h(q - dq))).ravel() / (2 * eps)
            fd_p[:, j] = (np.array(p(q + dq)) - np.array(p(q - dq))).ravel() / (2 * eps)
        np.testing.assert_allclose(np.array(Jh(q)), fd_h, atol=1e-7)
        np.testing.assert_allclose(np.array(Jp(q))[:3], fd_p, atol=1e-7)


def test_symbolic_constraints_match_their_pinocchio_twin(sym, states):
    """Spring/closure residual and Jacobian: CasADi and the Pinocchio implementation agree."""
    for q, _, _ in states[:10]:
        r, J = internal_constraint_residual(sym.robot, q)
        _close(sym.internal_constraints(q), r, "h")
        _close(sym.internal_constraint_jacobian(q), J, "J_h")


def test_closure_holds_at_the_projected_standing_pose(sym):
    """The symbolic closure residual is below 1e-9 m at the projected standing pose."""
    q = standing_configuration(sym.robot)
    assert np.abs(np.array(sym.internal_constraints(q))).max() < 1e-9
