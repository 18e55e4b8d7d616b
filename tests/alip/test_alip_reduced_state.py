"""ALIP coordinates from a full-order Pinocchio state, against independent computations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gaitlib.alip import plane_axes, reduced_state, world_planes
from gaitlib.errors import ConfigError


@pytest.fixture(scope="module")
def humanoid():
    """Pinocchio's sample humanoid with a free-flyer, finite limits on the base translation."""
    model = pin.buildSampleModelHumanoid(True)
    model.lowerPositionLimit[:3] = -1.0
    model.upperPositionLimit[:3] = 1.0
    return model


def random_states(model, count, seed):
    """Seeded random (q, v, contact point) triples."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        quaternion = rng.normal(size=4)
        q[3:7] = quaternion / np.linalg.norm(quaternion)  # free-flyer orientation (x, y, z, w)
        v = rng.normal(size=model.nv)
        contact = rng.uniform(-0.5, 0.5, 3)
        yield q, v, contact


def momentum_by_bodies(model, q, v, point):
    """Σ_i m_i (c_i − p) × v_ci + R_i I_i ω_i, mass, CoM and CoM velocity, body by body."""
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    total = np.zeros(3)
    mass, moment, linear = 0.0, np.zeros(3), np.zeros(3)
    for joint in range(1, model.njoints):
        inertia = model.inertias[joint]
        placement = data.oMi[joint]
        velocity = data.v[joint]  # body velocity in the joint frame
        rotation = placement.rotation
        com_world = placement.act(inertia.lever)
        com_velocity = rotation @ (velocity.linear + np.cross(velocity.angular, inertia.lever))
        spin = rotation @ (inertia.inertia @ velocity.angular)
        total += inertia.mass * np.cross(com_world - point, com_velocity) + spin
        mass += inertia.mass
        moment += inertia.mass * com_world
        linear += inertia.mass * com_velocity
    return total, mass, moment / mass, linear / mass


def test_momentum_about_contact_matches_sum_over_bodies(humanoid):
    """L about the contact equals Σ m_i (c_i − p) × v_ci + R_i I_i ω_i to 1e-9 (seeded)."""
    data = humanoid.createData()
    for q, v, contact in random_states(humanoid, 20, seed=0):
        state = reduced_state(humanoid, data, q, v, contact)
        expected, mass, com, com_velocity = momentum_by_bodies(humanoid, q, v, contact)
        np.testing.assert_allclose(
            state.angular_momentum_about_contact_world, expected, atol=1e-9, rtol=0
        )
        assert state.mass_kg == pytest.approx(mass, abs=1e-12)
        np.testing.assert_allclose(state.com_position_world_m, com, atol=1e-12)
        np.testing.assert_allclose(state.com_velocity_world_mps, com_velocity, atol=1e-12)
        # Plane components: sagittal L = L_y, lateral L = −L_x with the default axes.
        assert pytest.approx(expected[1], abs=1e-9) == state.sagittal.L
        assert pytest.approx(-expected[0], abs=1e-9) == state.lateral.L


def test_angles_lengths_and_rates_follow_the_com(humanoid):
    """θ, r per plane are the polar coordinates of c − p; ṙ and θ̇ match finite differences.

    The point-mass part of L, (c − p) × m v_c along the plane normal, equals m r² θ̇ in both
    planes: the signs of θ and L agree.
    """
    data = humanoid.createData()
    eps = 1e-6
    for q, v, contact in random_states(humanoid, 10, seed=1):
        state = reduced_state(humanoid, data, q, v, contact)
        later = reduced_state(humanoid, data, pin.integrate(humanoid, q, v * eps), v, contact)
        earlier = reduced_state(humanoid, data, pin.integrate(humanoid, q, -v * eps), v, contact)
        rho = state.com_position_world_m - contact
        m, velocity = state.mass_kg, state.com_velocity_world_mps
        for name, h_axis, normal in (
            ("sagittal", 0, np.array([0.0, 1.0, 0.0])),
            ("lateral", 1, np.array([-1.0, 0.0, 0.0])),
        ):
            plane = getattr(state, name)
            assert plane.theta_rad == pytest.approx(np.arctan2(rho[h_axis], rho[2]), abs=1e-14)
            assert plane.r_m == pytest.approx(np.hypot(rho[h_axis], rho[2]), abs=1e-14)
            theta_dot = (getattr(later, name).theta_rad - getattr(earlier, name).theta_rad) / (
                2 * eps
            )
            r_dot = (getattr(later, name).r_m - getattr(earlier, name).r_m) / (2 * eps)
            assert plane.rdot_mps == pytest.approx(r_dot, rel=1e-6, abs=1e-7)
            point_mass_L = float(np.cross(rho, m * velocity) @ normal)
            assert point_mass_L == pytest.approx(m * plane.r_m**2 * theta_dot, rel=1e-6, abs=1e-6)


def test_reduced_state_is_invariant_under_a_rotation_of_the_world(humanoid):
    """Rotating robot, contact, gravity and heading together leaves every ALIP quantity unchanged.

    This is what makes θ measured from gravity's direction hold on inclines.
    """
    data = humanoid.createData()
    rotation = pin.rpy.rpyToMatrix(0.2, -0.35, 0.7)
    for q, v, contact in random_states(humanoid, 5, seed=2):
        base = pin.XYZQUATToSE3(q[:7])
        rotated_base = pin.SE3(rotation, np.zeros(3)) * base
        q_rotated = q.copy()
        q_rotated[:7] = pin.SE3ToXYZQUAT(rotated_base)
        upright = reduced_state(humanoid, data, q, v, contact)
        tilted = reduced_state(
            humanoid,
            data,
            q_rotated,
            v,
            rotation @ contact,
            gravity_dir=rotation @ [0.0, 0.0, -1.0],
            forward_dir=rotation @ [1.0, 0.0, 0.0],
        )
        for name in ("sagittal", "lateral"):
            a, b = getattr(upright, name), getattr(tilted, name)
            assert b.theta_rad == pytest.approx(a.theta_rad, abs=1e-12)
            assert pytest.approx(a.L, abs=1e-10) == b.L
            assert b.r_m == pytest.approx(a.r_m, abs=1e-12)
            assert b.rdot_mps == pytest.approx(a.rdot_mps, abs=1e-12)


def test_plane_axes_are_right_handed_and_ignore_the_vertical_part_of_heading():
    """forward × left = up, and a heading with a vertical component is projected."""
    forward, left, up = plane_axes((0.0, 0.0, -9.81), (2.0, 0.0, 1.0))
    np.testing.assert_allclose(forward, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(left, [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(np.cross(forward, left), up, atol=1e-15)
    with pytest.raises(ConfigError, match="forward_dir"):
        plane_axes((0.0, 0.0, -1.0), (0.0, 0.0, 1.0))


def test_wrong_sizes_raise_config_error(humanoid):
    """A q of the wrong size is refused with the expected shape in the message."""
    data = humanoid.createData()
    with pytest.raises(ConfigError, match=r"q\.shape"):
        reduced_state(humanoid, data, np.zeros(3), np.zeros(humanoid.nv), np.zeros(3))


def test_the_controller_s_world_planes_equal_reduced_state(humanoid):
    """world_planes (the tick's unchecked form, from the centroidal momentum) gives the θ, L, r
    of reduced_state for a contact at rest; with a moving contact, L is about a point moving
    with it (the CoM velocity relative to the contact's)."""
    data = humanoid.createData()
    for q, v, contact in random_states(humanoid, 5, seed=7):
        reference = reduced_state(humanoid, data, q, v, contact)
        momentum = pin.computeCentroidalMomentum(humanoid, data, q, v)
        mass = float(data.mass[0])
        planes = world_planes(
            mass, data.com[0], momentum.linear / mass, momentum.angular, contact, np.zeros(3)
        )
        for ours, theirs in (
            (planes.theta_sagittal_rad, reference.sagittal.theta_rad),
            (planes.L_sagittal, reference.sagittal.L),
            (planes.r_sagittal_m, reference.sagittal.r_m),
            (planes.theta_lateral_rad, reference.lateral.theta_rad),
            (planes.L_lateral, reference.lateral.L),
            (planes.r_lateral_m, reference.lateral.r_m),
        ):
            assert ours == pytest.approx(theirs, rel=1e-12, abs=1e-12)
        belt = np.array([0.7, 0.0, 0.0])
        moving = world_planes(
            mass, data.com[0], momentum.linear / mass, momentum.angular, contact, belt
        )
        rho = data.com[0] - contact
        assert moving.L_sagittal - planes.L_sagittal == pytest.approx(mass * rho[2] * -0.7)


def test_a_lateral_point_of_its_own_changes_only_the_lateral_plane(humanoid):
    """With ``lateral_point_world`` the lateral plane is reduced_state about that point and the
    sagittal plane about the contact point, in reduced_state and in world_planes alike."""
    data = humanoid.createData()
    rng = np.random.default_rng(11)
    for q, v, contact in random_states(humanoid, 5, seed=13):
        other = contact + rng.uniform(-0.1, 0.1, 3)
        both = reduced_state(humanoid, data, q, v, contact, lateral_point_world=other)
        about_contact = reduced_state(humanoid, data, q, v, contact)
        about_other = reduced_state(humanoid, data, q, v, other)
        assert both.sagittal == about_contact.sagittal
        for name in ("theta_rad", "L", "r_m", "rdot_mps"):
            assert getattr(both.lateral, name) == pytest.approx(
                getattr(about_other.lateral, name), rel=1e-12, abs=1e-12
            )
        momentum = pin.computeCentroidalMomentum(humanoid, data, q, v)
        mass = float(data.mass[0])
        planes = world_planes(
            mass, data.com[0], momentum.linear / mass, momentum.angular, contact, np.zeros(3),
            other,
        )  # fmt: skip
        assert planes.L_sagittal == pytest.approx(about_contact.sagittal.L, rel=1e-12, abs=1e-12)
        assert planes.L_lateral == pytest.approx(about_other.lateral.L, rel=1e-12, abs=1e-12)
        assert planes.theta_lateral_rad == pytest.approx(about_other.lateral.theta_rad, abs=1e-12)
        assert planes.r_lateral_m == pytest.approx(about_other.lateral.r_m, abs=1e-12)
    with pytest.raises(ConfigError, match="lateral_point_world"):
        reduced_state(humanoid, data, q, v, contact, lateral_point_world=(0.0, np.nan, 0.0))
