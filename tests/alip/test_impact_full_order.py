"""The design model's impact and its linearization in the sagittal ALIP state."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import gaitlib.alip.impact_full_order as full
from gaitlib.alip import impact_jacobian, impact_map
from gaitlib.alip.impact_full_order import (
    contact_rows,
    full_order_impact_jacobian,
    impact_velocity,
)
from gaitlib.model.cassie import internal_constraint_residual

GAITS = (
    "incline_00.0deg_speed_0.50mps",
    "incline_00.0deg_speed_2.00mps",
    "incline_08.0deg_speed_1.00mps",
    "incline_20.0deg_speed_1.50mps",
)


def touchdowns(library, gait_ids=GAITS):
    """(gait id, domain index, pre-impact domain, post-impact domain) of every impact."""
    for gait_id in gait_ids:
        domains = library.gaits[gait_id].domains
        for k, before in enumerate(domains):
            yield gait_id, k, before, domains[(k + 1) % len(domains)]


def test_impact_gives_the_post_impact_velocity_the_optimizer_stored(robot, walking_library):
    """Pinocchio's impact at a stored touchdown reproduces the next domain's first velocity,
    which the optimizer's own (CasADi) impact equations produced."""
    for gait_id, k, before, after in touchdowns(walking_library):
        v_plus = impact_velocity(robot, before.q[-1], before.v[-1], after.contact_frame)
        error = np.abs(v_plus - after.v[0]).max()
        assert error < 1e-6, (gait_id, k, error)


def test_impact_equals_pinocchio_impulse_dynamics(robot, walking_library):
    """The KKT solve equals ``pinocchio.impulseDynamics`` with the same constraint rows, and
    the new foot and the closed chains do not move after it."""
    model = robot.pinocchio
    data = model.createData()
    for _, _, before, after in touchdowns(walking_library, GAITS[1:2]):
        q, v = before.q[-1], before.v[-1]
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = np.vstack(
            [
                contact_rows(model, data, after.contact_frame),
                internal_constraint_residual(robot, q, model, data)[1],
            ]
        )
        reference = pin.impulseDynamics(model, model.createData(), q, v, J, 0.0, 0.0)
        v_plus = impact_velocity(robot, q, v, after.contact_frame)
        np.testing.assert_allclose(v_plus, reference, atol=1e-9)
        assert np.abs(J @ v_plus).max() < 1e-10


def test_with_a_point_impulse_at_the_pivot_the_full_order_map_is_the_reduced_one(
    robot, walking_library
):
    """A point impulse at the new pivot conserves the angular momentum about it, which is the
    reduced map's premise; with the lift holding the centroidal spin k_G, the full-order
    Jacobian is :func:`impact_jacobian` evaluated with the orbital momentum L − k_G.

    The L column agrees to rounding. The θ column to 1e-3: the feet may roll about their sole
    lines, which moves the pivots (5.8 cm above the soles) and with them P by ~2e-4 m/rad,
    which the reduced map holds fixed."""
    for gait_id, k, before, after in touchdowns(walking_library):
        q, v = before.q[-1], before.v[-1]
        result = full_order_impact_jacobian(
            robot, q, v, before.contact_frame, after.contact_frame,
            point_contact=True, hold_spin=True,
        )  # fmt: skip
        theta, L, r, rdot = result.pre
        orbital = L - result.spin_L
        mass = robot.total_mass
        reduced = impact_jacobian(theta, orbital, r, rdot, result.step_vector_m, mass)
        mapped = impact_map(theta, orbital, r, rdot, result.step_vector_m, mass)
        assert result.post[0] == pytest.approx(mapped.theta_rad, abs=1e-10), (gait_id, k)
        assert result.post[1] == pytest.approx(mapped.L + result.spin_L, abs=1e-8), (gait_id, k)
        np.testing.assert_allclose(result.jacobian[:, 1], reduced[:, 1], rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(result.jacobian[:, 0], reduced[:, 0], rtol=1e-3, atol=1e-3)


def test_the_jacobian_does_not_depend_on_the_difference_step(robot, walking_library, monkeypatch):
    """The θ column is a converged central difference: a step 10× smaller changes it by less
    than 1e-6 relative; the L column (exactly linear) not at all."""
    _, _, before, after = next(touchdowns(walking_library, GAITS[1:2]))
    args = (robot, before.q[-1], before.v[-1], before.contact_frame, after.contact_frame)
    coarse = full_order_impact_jacobian(*args).jacobian
    monkeypatch.setattr(full, "THETA_STEP_RAD", full.THETA_STEP_RAD / 10)
    monkeypatch.setattr(full, "L_STEP", full.L_STEP * 10)
    fine = full_order_impact_jacobian(*args).jacobian
    np.testing.assert_allclose(fine, coarse, rtol=1e-6, atol=1e-8)


def test_the_post_impact_angle_depends_on_the_configuration_only(robot, walking_library):
    """∂θ⁺/∂L⁻ = 0 (the CoM does not jump), and the nominal post-impact state is the one the
    optimizer stored (the next domain's first sample about the new pivot)."""
    from gaitlib.alip.reduced_state import reduced_state
    from gaitlib.model.pivot import alip_pivot

    model = robot.pinocchio
    data = model.createData()
    for gait_id, k, before, after in touchdowns(walking_library):
        result = full_order_impact_jacobian(
            robot, before.q[-1], before.v[-1], before.contact_frame, after.contact_frame
        )
        assert result.jacobian[0, 1] == 0.0, (gait_id, k)
        pin.framesForwardKinematics(model, data, before.q[-1])
        A, A_lat = alip_pivot(robot, after.contact_frame).points_of(model, data)
        stored = reduced_state(model, data, before.q[-1], after.v[0], A, lateral_point_world=A_lat)
        assert result.post[1] == pytest.approx(stored.sagittal.L, abs=1e-5), (gait_id, k)
