"""The ALIP models against the optimized full-order gaits of the repository's library.

Uses the shipped ``library/paper.h5`` next to this test file; skipped only when it is missing.
The bounds below were first measured on a development library of the same gaits (flat, 4, 8,
15, 20° at 0.5 m/s and marching; 21 samples per step) and are about twice the worst value
measured; the shipped library is well inside them (docs/figures, notebook 01).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from gaitlib.alip import AnkleTorqueMPC, LateralFootPlacement, MPCConfig, Plane
from gaitlib.alip.compare import compare_gait
from gaitlib.alip.gait_samples import TorqueSource, domain_samples, nominal_steps
from gaitlib.alip.impact_check import impact_checks
from gaitlib.alip.library_path import LibraryNotFoundError, find_library
from gaitlib.alip.placement_table import TABLE_ACCURACY_M, build_placement_table
from gaitlib.alip.responses import alip_consistent, mpc_response
from gaitlib.library import GaitLibrary
from gaitlib.model.pivot import PIVOT_EXTRA, alip_pivot

REPO = Path(__file__).resolve().parents[2]

ALIP_L_RMS_BOUND = 0.5
"""RMS of L_ALIP − L_full per gait and plane [kg·m²/s] (measured ≤ 0.27, ranges 10–44)."""
ALIP_THETA_RMS_BOUND_RAD = 0.01
"""RMS of θ_ALIP − θ_full per gait and plane [rad] (measured ≤ 4.5 mrad)."""
IMPACT_L_BOUND = 1.0
"""|L⁺ map − L⁺ full order| about the new contact at every impact [kg·m²/s] (measured ≤ 0.45)."""
IMPULSIVE_MOMENT_BOUND = 0.5
"""|L about A after − before| across an impact [kg·m²/s] (measured ≤ 0.16)."""
TOE_U_TOLERANCE_NM = 1.0
"""|ALIP u − toe-motor moment| along the plane normal [N·m]: the toe axis is not exactly along
the normal (the stance foot rolls ~3°), so a share of the contact's yaw moment enters u
(measured ≤ 0.51 on library/paper.h5, ≤ 0.89 on library/walking.h5;
docs/decisions/0301-alip-pivot.md)."""


@pytest.fixture(scope="module")
def library() -> GaitLibrary:
    try:
        path = find_library(root=REPO)
    except LibraryNotFoundError as err:
        pytest.skip(str(err))
    return GaitLibrary.open(path)


@pytest.fixture(scope="module")
def comparisons(library, robot):
    return {gid: compare_gait(gait, robot) for gid, gait in library.gaits.items()}


def test_stored_alip_extras_equal_reduced_state_of_the_samples(library, robot):
    """The ``alip/*`` extras are reduced_state of the stored q, v (same axes and signs)."""
    for gait in library.gaits.values():
        for domain in gait.domains:
            stored = domain_samples(robot, domain)
            recomputed = domain_samples(robot, domain, recompute=True)
            for plane in Plane:
                for name in ("theta_rad", "L", "r_m", "rdot_mps"):
                    np.testing.assert_allclose(
                        getattr(stored, name)[plane],
                        getattr(recomputed, name)[plane],
                        atol=1e-9,
                        err_msg=f"{gait.gait_id} {domain.stance.value} {plane.value} {name}",
                    )


def test_stored_L_has_the_sign_of_the_com_angle_rate(library, robot):
    """L and m r² θ̇ agree in sign and nearly in size (L = m r² θ̇ + the limbs' momentum)."""
    for gait in library.gaits.values():
        for domain in gait.domains:
            samples = domain_samples(robot, domain)
            for plane in Plane:
                r = samples.r_m[plane]
                rate = np.gradient(samples.theta_rad[plane], samples.t_s)
                point_mass = samples.L[plane] / (samples.mass_kg * r * r)
                if np.ptp(samples.L[plane]) < 1.0:  # no pendulum motion (marching, sagittal)
                    continue
                assert np.corrcoef(rate, point_mass)[0, 1] > 0.98, (gait.gait_id, plane)
                same = np.sqrt(np.mean((rate - point_mass) ** 2))
                opposite = np.sqrt(np.mean((rate + point_mass) ** 2))
                assert same < 0.2 * opposite, (gait.gait_id, plane, same, opposite)


def test_alip_reproduces_the_full_order_angular_momentum_and_com_angle(comparisons):
    """Paper Fig. 2: the ALIP driven by the ground moment follows each optimized gait."""
    for gid, comparison in comparisons.items():
        for plane in Plane:
            rms_theta, rms_L = comparison.rms(plane)
            assert rms_L <= ALIP_L_RMS_BOUND, (gid, plane, rms_L)
            assert rms_theta <= ALIP_THETA_RMS_BOUND_RAD, (gid, plane, rms_theta)


def test_about_the_toe_axis_the_alip_input_is_the_toe_motor_torque(library, robot, comparisons):
    """About the sagittal pivot on the toe axis, the ground moment along the axis is the stored
    toe-motor torque less the foot's and rotor's inertia (RNEA without the ground) to 1e-8 N·m;
    the ALIP's u (along the plane normal) is within TOE_U_TOLERANCE_NM of it, where the sole
    midpoint's moment is over 5 N·m away; and the ALIP driven by the toe motor follows the gait
    within the same RMS bound as the one driven by the exact ground moment."""
    for gid, gait in library.gaits.items():
        for domain in gait.domains:
            samples = domain_samples(robot, domain)
            along_axis = np.einsum(
                "ni,ni->n", samples.ground_moment_world_nm, samples.toe_axis_world
            )
            np.testing.assert_allclose(
                along_axis, samples.toe_inertia_nm - samples.toe_torque_nm, atol=1e-8, err_msg=gid
            )
            u = samples.ankle_moment(Plane.SAGITTAL, TorqueSource.GROUND_MOMENT)
            toe = samples.ankle_moment(Plane.SAGITTAL, TorqueSource.TOE_MOTOR)
            assert np.abs(u - toe).max() <= TOE_U_TOLERANCE_NM, (gid, np.abs(u - toe).max())
            sole = samples.ground_moment_about(samples.contact_point_world_m)[:, 1]
            assert np.abs(sole - toe).max() > 5.0, gid
        toe_rms = compare_gait(gait, robot, torque_source=TorqueSource.TOE_MOTOR).rms(
            Plane.SAGITTAL
        )
        assert toe_rms[1] <= ALIP_L_RMS_BOUND, (gid, toe_rms)


def test_stored_alip_state_is_about_the_pivots_by_a_body_by_body_sum(library, robot):
    """θ, r and L of the stored extras about the sagittal pivot and the lateral sole midpoint
    equal an independent sum over Cassie's bodies, Σ m_i (c_i − p) × v_ci + R_i I_i ω_i."""
    model = robot.pinocchio
    data = model.createData()
    for gait in list(library.gaits.values())[:3]:
        for domain in gait.domains:
            pivot = alip_pivot(robot, domain.contact_frame)
            for k in (0, len(domain.t) // 2, len(domain.t) - 1):
                q, v = domain.q[k], domain.v[k]
                pin.forwardKinematics(model, data, q, v)
                pin.updateFramePlacements(model, data)
                points = pivot.points_of(model, data)
                np.testing.assert_allclose(domain.extras[PIVOT_EXTRA][k], points[0], atol=1e-12)
                for plane, point, h, n in (
                    (Plane.SAGITTAL, points[0], 0, (0.0, 1.0, 0.0)),
                    (Plane.LATERAL, points[1], 1, (-1.0, 0.0, 0.0)),
                ):
                    L, com = _momentum_by_bodies(model, data, point)
                    rho = com - point
                    name = plane.value
                    assert domain.extras[f"alip/L_{name}"][k] == pytest.approx(L @ n, abs=1e-9)
                    theta = np.arctan2(rho[h], rho[2])
                    assert domain.extras[f"alip/theta_{name}"][k] == pytest.approx(theta, abs=1e-12)
                    r = np.hypot(rho[h], rho[2])
                    assert domain.extras[f"alip/r_{name}"][k] == pytest.approx(r, abs=1e-12)


def _momentum_by_bodies(model, data, point):
    """Angular momentum about ``point`` and the CoM, body by body (after forwardKinematics)."""
    L, mass, moment = np.zeros(3), 0.0, np.zeros(3)
    for joint in range(1, model.njoints):
        inertia, placement = model.inertias[joint], data.oMi[joint]
        c = placement.act(inertia.lever)
        velocity = data.v[joint]  # body frame
        v_c = placement.rotation @ (velocity.linear + np.cross(velocity.angular, inertia.lever))
        omega = placement.rotation @ velocity.angular
        R = placement.rotation
        L += inertia.mass * np.cross(c - point, v_c) + R @ inertia.inertia @ R.T @ omega
        mass += inertia.mass
        moment += inertia.mass * c
    return L, moment / mass


def test_impact_map_matches_full_order_impacts(library, robot):
    """At every touchdown the map's L⁺ about the new contact is within IMPACT_L_BOUND of the
    full-order post-impact L, θ⁺ is exact, and L about the new contact is nearly conserved."""
    checks = [c for gait in library.gaits.values() for c in impact_checks(gait, robot)]
    assert checks
    for c in checks:
        where = (c.gait_id, c.from_domain, c.plane.value)
        assert abs(c.L_error) <= IMPACT_L_BOUND, (*where, c.L_error)
        assert abs(c.theta_plus_map_rad - c.theta_plus_full_rad) <= 1e-9, where
        assert abs(c.L_plus_full - c.L_minus_about_A) <= IMPULSIVE_MOMENT_BOUND, where


def test_impact_map_sign_beats_the_papers_printed_sign(library, robot):
    """Where the transfer term matters, L⁺ = L⁻ − m[…] (docs/alip.md) is closer to the full
    order than the paper's printed L⁺ = L⁻ + m[…]."""
    checks = [c for gait in library.gaits.values() for c in impact_checks(gait, robot)]
    significant = [c for c in checks if abs(c.L_plus_map - c.L_minus) > 0.5]
    assert significant
    for c in significant:
        printed = 2.0 * c.L_minus - c.L_plus_map  # L⁻ + m[…] with the same bracket
        assert abs(c.L_error) < abs(printed - c.L_plus_full), (c.gait_id, c.plane.value)


def test_nominal_steps_of_a_real_gait_drive_the_controllers(library, robot):
    """From a real gait: the re-integrated nominal satisfies the ALIP, the placement table
    stays within its documented accuracy, and the MPC cuts a 2 kg·m²/s error by > 10×."""
    gait = next(iter(library.gaits.values()))
    sagittal, lateral = (alip_consistent(step) for step in nominal_steps(gait, robot, 0))
    for step in (sagittal, lateral):
        theta_defect, L_defect = step.dynamics_defect()
        assert theta_defect < 1e-6 and L_defect < 1e-4, (step.plane, theta_defect, L_defect)
    placement = LateralFootPlacement(lateral)
    table = build_placement_table(placement)
    assert table.max_error_against(placement, n_samples=100) <= TABLE_ACCURACY_M
    mpc = AnkleTorqueMPC(MPCConfig())
    mpc.build(sagittal)
    for delta in (-2.0, 2.0):
        response = mpc_response(mpc, delta, start_phase=0.25)
        assert response.fallbacks == 0
        assert abs(response.end_L_error) < 0.1 * abs(response.open_loop_end_L_error), delta


def test_sampled_height_reproduces_a_cubic_and_its_rate():
    """Cubic Hermite through r and ṙ samples is exact for a cubic r(s) (no library needed)."""
    from gaitlib.alip.gait_samples import SampledHeight

    T = 0.4
    s = np.linspace(0.0, 1.0, 7)
    coefficients = (0.9, 0.05, -0.08, 0.03)  # r(s) = Σ c_k s^k [m]
    r = sum(c * s**k for k, c in enumerate(coefficients))
    dr_ds = sum(k * c * s ** (k - 1) for k, c in enumerate(coefficients) if k)
    height = SampledHeight(s, r, dr_ds / T, step_duration_s=T)
    fine = np.linspace(0.0, 1.0, 101)
    exact = sum(c * fine**k for k, c in enumerate(coefficients))
    exact_rate = sum(k * c * fine ** (k - 1) for k, c in enumerate(coefficients) if k) / T
    np.testing.assert_allclose(height.r(fine), exact, atol=1e-12)
    np.testing.assert_allclose(height.rdot(fine), exact_rate, atol=1e-10)


def test_order5_bezier_graph_lies_in_the_convex_hull_of_its_control_points():
    """Paper Fig. 3: (s, b(s)) stays inside the hull of (i/5, α_i) and ends on α0 and α5."""
    from gaitlib.alip.figures import EXAMPLE_ORDER5_ALPHA, convex_hull
    from gaitlib.bezier import evaluate

    alpha = np.array(EXAMPLE_ORDER5_ALPHA)
    hull = convex_hull(np.column_stack([np.linspace(0.0, 1.0, 6), alpha]))
    s = np.linspace(0.0, 1.0, 501)
    points = np.column_stack([s, evaluate(alpha, s)])
    edges = np.roll(hull, -1, axis=0) - hull  # counter-clockwise: inside is on the left
    cross = edges[:, 0, None] * (points[:, 1] - hull[:, 1, None]) - edges[:, 1, None] * (
        points[:, 0] - hull[:, 0, None]
    )
    assert np.all(cross >= -1e-12)
    assert evaluate(alpha, 0.0) == pytest.approx(alpha[0])
    assert evaluate(alpha, 1.0) == pytest.approx(alpha[-1])
