"""The synthetic Cassie-like nominal step and the NominalStep container."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlib.alip import (
    NominalStep,
    Plane,
    SyntheticGaitSpec,
    synthetic_gait,
)
from gaitlib.errors import ConfigError


def test_synthetic_nominal_satisfies_the_variable_height_alip():
    """Re-integrating the model (RK4) from the first sample reproduces θ*, L* (both planes)."""
    gait = synthetic_gait()
    for step in (gait.sagittal, gait.lateral):
        theta_defect, L_defect = step.dynamics_defect()
        assert theta_defect < 1e-8
        assert L_defect < 1e-7


def test_synthetic_nominal_is_periodic_under_the_impact_map():
    """The impact map sends the end of a step to the start of the next one (to fit accuracy)."""
    gait = synthetic_gait()
    for step in (gait.sagittal, gait.lateral):
        theta_defect, L_defect = step.impact_defect()
        assert abs(theta_defect) < 1e-9
        assert abs(L_defect) < 5e-3  # the Bézier fit leaves ż ≈ 1e-4 m/s at touchdown


def test_synthetic_nominal_has_cassie_numbers():
    """m = 32 kg, r_c within 0.85–0.9 m, speed 0.5 m/s, L ≈ m H v, step width 0.25 m."""
    spec = SyntheticGaitSpec()
    gait = synthetic_gait(spec)
    sagittal, lateral = gait.sagittal, gait.lateral
    assert sagittal.mass_kg == 32.0 and sagittal.step_duration_s == 0.4
    for step in (sagittal, lateral):
        assert step.r_m.min() >= 0.85 and step.r_m.max() <= 0.9
    assert sagittal.step_vector_m[0] / 0.4 == pytest.approx(0.5, rel=1e-5)
    assert lateral.step_vector_m[0] == pytest.approx(-0.25, rel=1e-5)  # left stance: swing to −y
    mean_L = float(np.mean(sagittal.L))
    assert mean_L == pytest.approx(32.0 * 0.85 * 0.5, rel=0.1)


def test_synthetic_step_is_symmetric_about_mid_step():
    """Sagittal θ is odd and L even about s = 1/2; laterally θ is even and L odd."""
    gait = synthetic_gait()
    np.testing.assert_allclose(gait.sagittal.theta_rad, -gait.sagittal.theta_rad[::-1], atol=1e-15)
    np.testing.assert_allclose(gait.sagittal.L, gait.sagittal.L[::-1], atol=1e-12)
    np.testing.assert_allclose(gait.lateral.theta_rad, gait.lateral.theta_rad[::-1], atol=1e-15)
    np.testing.assert_allclose(gait.lateral.L, -gait.lateral.L[::-1], atol=1e-12)


def test_rdot_samples_are_the_time_derivative_of_r():
    """ṙ* equals the finite-difference rate of r* over the samples."""
    step = synthetic_gait().sagittal
    dt = np.diff(step.s) * step.step_duration_s
    midpoint_rate = np.diff(step.r_m) / dt
    midpoints = 0.5 * (step.s[1:] + step.s[:-1])
    np.testing.assert_allclose(midpoint_rate, step.height.rdot(midpoints), atol=1e-5)
    np.testing.assert_allclose(step.height.rdot(step.s), step.rdot_mps, atol=1e-15)


def test_next_lateral_step_is_the_mirror_image():
    """The next lateral nominal flips θ, L and the foothold side; sagittally it is the same."""
    gait = synthetic_gait()
    following = gait.lateral.next_step()
    np.testing.assert_array_equal(following.theta_rad, -gait.lateral.theta_rad)
    np.testing.assert_array_equal(following.L, -gait.lateral.L)
    assert following.step_vector_m[0] == -gait.lateral.step_vector_m[0]
    assert gait.sagittal.next_step() is gait.sagittal


def test_nominal_samples_are_read_only():
    """A NominalStep cannot be edited in place (it is shared by the controllers)."""
    step = synthetic_gait().sagittal
    with pytest.raises(ValueError, match="read-only"):
        step.L[0] = 0.0


def test_nominal_step_refuses_bad_input():
    """Wrong phases, shapes or lengths raise ConfigError naming the field."""
    s = np.linspace(0.0, 1.0, 5)
    good = dict(
        plane=Plane.SAGITTAL,
        s=s,
        theta_rad=np.zeros(5),
        L=np.ones(5),
        r_m=np.full(5, 0.85),
        rdot_mps=np.zeros(5),
        u_nm=np.zeros(5),
        step_duration_s=0.4,
        mass_kg=32.0,
        step_vector_m=(0.2, 0.0),
    )
    NominalStep(**good)
    with pytest.raises(ConfigError, match=r"L\.shape"):
        NominalStep(**{**good, "L": np.ones(4)})
    with pytest.raises(ConfigError, match=r"^s "):
        NominalStep(**{**good, "s": np.linspace(0.0, 0.9, 5)})
    with pytest.raises(ConfigError, match="r_m"):
        NominalStep(**{**good, "r_m": np.zeros(5)})
    with pytest.raises(ConfigError, match="n_samples"):
        SyntheticGaitSpec(n_samples=200)
