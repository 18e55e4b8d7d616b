"""The variable-height ALIP impact map: identities, Cartesian consistency, errors."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlib.alip import (
    ImpactGeometryError,
    impact_jacobian,
    impact_map,
    transfer_angular_momentum,
)
from gaitlib.errors import GaitlibError

MASS_KG = 32.0


def random_pre_impact(rng: np.random.Generator):
    """A plausible pre-impact state (θ of either sign, L of either sign, r, ṙ)."""
    return (
        float(rng.uniform(-0.4, 0.4)),
        float(rng.uniform(-20.0, 20.0)),
        float(rng.uniform(0.75, 0.95)),
        float(rng.uniform(-0.3, 0.3)),
    )


def cartesian(theta, L, r, rdot):
    """CoM offset and velocity in 3-D (plane = sagittal: h = x, z = z, normal = y)."""
    theta_dot = L / (MASS_KG * r * r)
    position = np.array([r * np.sin(theta), 0.0, r * np.cos(theta)])
    velocity = np.array(
        [
            r * np.cos(theta) * theta_dot + rdot * np.sin(theta),
            0.0,
            -r * np.sin(theta) * theta_dot + rdot * np.cos(theta),
        ]
    )
    return position, velocity


def test_zero_step_with_equal_lengths_is_the_identity():
    """P = 0 and r⁺ = r⁻ leave θ and L unchanged, for both signs of θ (seeded states)."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        theta, L, r, rdot = random_pre_impact(rng)
        for r_plus in (None, r):
            after = impact_map(theta, L, r, rdot, (0.0, 0.0), MASS_KG, r_plus_m=r_plus)
            assert after.theta_rad == pytest.approx(theta, abs=1e-7)  # arccos near 1: ~√ε
            assert pytest.approx(L, abs=1e-12) == after.L
            assert after.r_m == pytest.approx(r, abs=1e-15)


def test_post_impact_momentum_equals_the_general_transfer_formula():
    """L⁺ equals the y-component of L_B + m (p_B − p_A) × v_c from Cartesian position/velocity.

    For a point mass the angular momentum about B is m ρ × v (its y-component is L); the new
    contact A is at P from B, including a height difference (stairs, inclines).
    """
    rng = np.random.default_rng(1)
    for _ in range(100):
        theta, L, r, rdot = random_pre_impact(rng)
        step = (float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.15, 0.15)))
        rho, velocity = cartesian(theta, L, r, rdot)
        L_B = MASS_KG * np.cross(rho, velocity)
        assert L_B[1] == pytest.approx(L, rel=1e-12, abs=1e-12)  # L = m r² θ̇ is L_y
        point_A = np.array([step[0], 0.0, step[1]])
        L_A = transfer_angular_momentum(L_B, np.zeros(3), point_A, velocity, MASS_KG)
        # Independent check: the angular momentum about A computed from scratch.
        np.testing.assert_allclose(L_A, MASS_KG * np.cross(rho - point_A, velocity), atol=1e-12)
        after = impact_map(theta, L, r, rdot, step, MASS_KG)
        assert pytest.approx(L_A[1], abs=1e-11) == after.L


def test_post_impact_angle_is_the_angle_of_the_com_seen_from_the_new_contact():
    """With the geometric r⁺, θ⁺ and r⁺ are the polar coordinates of c − p_A (sign included)."""
    rng = np.random.default_rng(2)
    for _ in range(100):
        theta, L, r, rdot = random_pre_impact(rng)
        step = (float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.15, 0.15)))
        rho, _ = cartesian(theta, L, r, rdot)
        offset = rho - np.array([step[0], 0.0, step[1]])
        after = impact_map(theta, L, r, rdot, step, MASS_KG)
        assert after.theta_rad == pytest.approx(np.arctan2(offset[0], offset[2]), abs=1e-7)
        assert after.r_m == pytest.approx(np.hypot(offset[0], offset[2]), abs=1e-15)


def test_forward_step_puts_the_com_behind_the_new_foot():
    """After a forward step the CoM is behind the new contact: θ⁺ < 0 (arccos alone is ≥ 0)."""
    after = impact_map(0.12, 15.0, 0.86, 0.0, (0.2, 0.0), MASS_KG)
    assert after.theta_rad < 0.0


def test_paper_printed_sign_holds_for_the_opposite_momentum_orientation():
    """The paper's ``L⁺ = L⁻ + m[…]`` is this map with L counted the other way round.

    With L' = −L (L' = m (ρ_h v_z − ρ_z v_h)) the paper's expression, evaluated with
    θ̇ = −L'/(m r²), gives L'⁺ = −L⁺ exactly.
    """
    rng = np.random.default_rng(3)
    for _ in range(50):
        theta, L, r, rdot = random_pre_impact(rng)
        P_h, P_z = float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.15, 0.15))
        L_other = -L
        theta_dot = -L_other / (MASS_KG * r * r)
        bracket = P_z * (r * np.cos(theta) * theta_dot + rdot * np.sin(theta)) - P_h * (
            -r * np.sin(theta) * theta_dot + rdot * np.cos(theta)
        )
        paper = L_other + MASS_KG * bracket
        assert pytest.approx(-paper) == impact_map(theta, L, r, rdot, (P_h, P_z), MASS_KG).L


def test_arccos_argument_outside_unit_interval_raises_with_the_value():
    """An impossible r⁺ raises ImpactGeometryError (a GaitlibError) carrying the argument."""
    with pytest.raises(ImpactGeometryError) as info:
        impact_map(0.05, 10.0, 0.9, 0.0, (0.2, -0.3), MASS_KG, r_plus_m=0.8)
    error = info.value
    assert isinstance(error, GaitlibError)
    expected = (0.9 * np.cos(0.05) + 0.3) / 0.8
    assert error.argument == pytest.approx(expected)
    assert error.r_plus_m == 0.8
    assert "arccos" in str(error)


def test_batch_with_one_bad_entry_raises_instead_of_returning_nan():
    """A batch never comes back with NaN: the first offending argument is reported."""
    thetas = np.array([0.0, 0.1, 0.2])
    r_plus = np.array([0.9, 0.5, 0.9])
    with pytest.raises(ImpactGeometryError) as info:
        impact_map(thetas, 10.0, 0.9, 0.0, (0.1, 0.0), MASS_KG, r_plus_m=r_plus)
    assert info.value.argument == pytest.approx(0.9 * np.cos(0.1) / 0.5)


def test_com_on_the_new_contact_raises():
    """A zero geometric r⁺ (CoM exactly on the new contact) raises, never divides by zero."""
    with pytest.raises(ImpactGeometryError):
        impact_map(0.0, 10.0, 0.9, 0.0, (0.0, 0.9), MASS_KG)


def test_batch_equals_scalar_calls():
    """Arrays broadcast like elementwise scalar calls."""
    rng = np.random.default_rng(4)
    states = [random_pre_impact(rng) for _ in range(6)]
    theta, L, r, rdot = (np.array(column) for column in zip(*states, strict=True))
    steps = rng.uniform(-0.3, 0.3, 6)
    batch = impact_map(theta, L, r, rdot, (steps, 0.02), MASS_KG)
    for i in range(6):
        alone = impact_map(theta[i], L[i], r[i], rdot[i], (steps[i], 0.02), MASS_KG)
        assert batch.theta_rad[i] == pytest.approx(alone.theta_rad)
        assert batch.L[i] == pytest.approx(alone.L)


def test_jacobian_matches_central_finite_differences():
    """impact_jacobian agrees with central differences of impact_map to 1e-7 (relative)."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        theta, L, r, rdot = random_pre_impact(rng)
        step = (float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.1, 0.1)))
        J = impact_jacobian(theta, L, r, rdot, step, MASS_KG)
        numeric = np.zeros((2, 2))
        for column, (dt, dL) in enumerate(((1e-6, 0.0), (0.0, 1e-5))):
            plus = impact_map(theta + dt, L + dL, r, rdot, step, MASS_KG)
            minus = impact_map(theta - dt, L - dL, r, rdot, step, MASS_KG)
            scale = 2.0 * (dt + dL)
            numeric[:, column] = [
                (plus.theta_rad - minus.theta_rad) / scale,
                (plus.L - minus.L) / scale,
            ]
        np.testing.assert_allclose(J, numeric, rtol=1e-6, atol=1e-7)
