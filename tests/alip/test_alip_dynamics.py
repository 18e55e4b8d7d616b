"""Variable-height ALIP dynamics and integrators against independent references."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gaitlib
from gaitlib.alip import (
    STANDARD_GRAVITY_MPS2,
    BezierHeight,
    ConstantHeight,
    ConstantHeightAlip,
    HeightProfile,
    Integrator,
    alip_rates,
    euler_error,
    integrate,
    propagate,
    step_times,
)
from gaitlib.errors import ConfigError

MASS_KG = 32.0
T_S = 0.4
G = STANDARD_GRAVITY_MPS2


def wavy_height() -> BezierHeight:
    """A pendulum length that varies by a few centimetres over the step."""
    return BezierHeight([0.86, 0.84, 0.90, 0.87, 0.88, 0.855], T_S)


def torque(t):
    """A smooth ankle-moment profile [N·m]."""
    return 8.0 * np.sin(2.0 * np.pi * np.asarray(t) / T_S)


def reference_solution(height: HeightProfile, x0, t0, t1, torque_fn, t_eval):
    """solve_ivp at tight tolerances on the same model."""

    def rhs(t, x):
        r = float(height.r_at_time(t))
        return [x[1] / (MASS_KG * r * r), MASS_KG * G * r * math.sin(x[0]) + float(torque_fn(t))]

    sol = solve_ivp(rhs, (t0, t1), x0, rtol=1e-12, atol=1e-12, t_eval=t_eval, method="DOP853")
    return sol.y


def test_rk4_matches_solve_ivp_with_varying_height_and_torque():
    """RK4 with a Bézier r_c(s) and a time-varying torque agrees with solve_ivp to 1e-9."""
    height = wavy_height()
    trajectory = integrate(
        -0.1,
        14.0,
        0.0,
        T_S,
        height=height,
        mass_kg=MASS_KG,
        dt_s=1e-3,
        method=Integrator.RK4,
        torque_nm=torque,
    )
    reference = reference_solution(height, [-0.1, 14.0], 0.0, T_S, torque, trajectory.t_s)
    assert np.max(np.abs(trajectory.theta_rad - reference[0])) < 1e-9
    assert np.max(np.abs(trajectory.L - reference[1])) < 1e-8


def test_rates_are_the_stated_model():
    """alip_rates returns θ̇ = L/(m r²) and L̇ = m g r sin θ + u, elementwise over arrays."""
    rng = np.random.default_rng(1)
    theta, L, r, u = rng.uniform(-0.3, 0.3, 5), rng.normal(size=5), rng.uniform(0.8, 0.9, 5), 3.0
    theta_dot, L_dot = alip_rates(theta, L, r, MASS_KG, u)
    np.testing.assert_allclose(theta_dot, L / (MASS_KG * r**2), rtol=1e-15)
    np.testing.assert_allclose(L_dot, MASS_KG * G * r * np.sin(theta) + u, rtol=1e-15)


def test_euler_error_shrinks_linearly_with_dt():
    """Halving Euler's step halves its end-of-step error (first order), against solve_ivp."""
    height = wavy_height()
    reference = reference_solution(height, [-0.1, 14.0], 0.0, T_S, torque, [T_S])[:, -1]
    errors = []
    for dt in (4e-3, 2e-3, 1e-3, 5e-4):
        end = propagate(
            -0.1, 14.0, 0.0, T_S, height=height, mass_kg=MASS_KG, dt_s=dt, torque_nm=torque
        )
        errors.append(abs(end[1] - reference[1]))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios


def test_euler_error_report_agrees_with_solve_ivp():
    """euler_error's end-of-step error equals |Euler − solve_ivp| to within 1e-9."""
    height = wavy_height()
    report = euler_error(
        -0.1, 14.0, 0.1, T_S, height=height, mass_kg=MASS_KG, dt_s=1e-3, torque_nm=torque
    )
    euler = propagate(
        -0.1, 14.0, 0.1, T_S, height=height, mass_kg=MASS_KG, dt_s=1e-3, torque_nm=torque
    )
    reference = reference_solution(height, [-0.1, 14.0], 0.1, T_S, torque, [T_S])[:, -1]
    assert report.end_L_error == pytest.approx(abs(euler[1] - reference[1]), abs=1e-9)
    assert report.end_theta_error_rad == pytest.approx(abs(euler[0] - reference[0]), abs=1e-10)
    assert report.max_L_error >= report.end_L_error
    assert report.duration_s == pytest.approx(T_S - 0.1)


def test_constant_height_closed_form_solves_the_linear_alip():
    """The cosh/sinh solution agrees with solve_ivp on ẋ = L/(mH), L̇ = m g x."""
    model = ConstantHeightAlip(MASS_KG, 0.85)
    t = np.linspace(0.0, T_S, 9)
    x, L = model.propagate(0.05, 12.0, t)
    sol = solve_ivp(
        lambda _, s: [s[1] / (MASS_KG * 0.85), MASS_KG * G * s[0]],
        (0.0, T_S),
        [0.05, 12.0],
        t_eval=t,
        rtol=1e-12,
        atol=1e-12,
    )
    np.testing.assert_allclose(x, sol.y[0], atol=1e-10)
    np.testing.assert_allclose(L, sol.y[1], atol=1e-9)
    np.testing.assert_allclose(model.transition_matrix(T_S) @ [0.05, 12.0], [x[-1], L[-1]])


class ClosedFormLength(HeightProfile):
    """r_c(t) = hypot(x_c(t), H) along a constant-height ALIP solution."""

    def __init__(self, model: ConstantHeightAlip, x0: float, L0: float) -> None:
        self.model, self.x0, self.L0 = model, x0, L0
        self.step_duration_s = T_S

    def r(self, s):
        x, _ = self.model.propagate(self.x0, self.L0, np.asarray(s) * T_S)
        return np.hypot(x, self.model.height_m)

    def dr_ds(self, s):
        x, L = self.model.propagate(self.x0, self.L0, np.asarray(s) * T_S)
        x_dot = L / (self.model.mass_kg * self.model.height_m)
        return x * x_dot / np.hypot(x, self.model.height_m) * T_S


def test_variable_height_model_reduces_to_the_constant_height_closed_form():
    """With r_c = hypot(x_c, H) the variable-height ALIP reproduces the cosh/sinh solution."""
    model = ConstantHeightAlip(MASS_KG, 0.85)
    x0, L0 = -0.1, 13.0
    height = ClosedFormLength(model, x0, L0)
    theta0, _ = model.pendulum(x0)
    trajectory = integrate(
        float(theta0),
        L0,
        0.0,
        T_S,
        height=height,
        mass_kg=MASS_KG,
        dt_s=1e-3,
        method=Integrator.RK4,
    )
    x, L = model.propagate(x0, L0, trajectory.t_s)
    theta, _ = model.pendulum(x)
    assert np.max(np.abs(trajectory.theta_rad - theta)) < 1e-10
    assert np.max(np.abs(trajectory.L - L)) < 1e-8


def test_constant_length_pendulum_approaches_lip_for_small_angles():
    """For a constant length and small angles the two models agree to second order in θ."""
    model = ConstantHeightAlip(MASS_KG, 0.85)
    x0, L0 = 0.005, 0.2  # a small, slow motion near the top
    end = propagate(
        math.atan2(x0, 0.85),
        L0,
        0.0,
        T_S,
        height=ConstantHeight(0.85, T_S),
        mass_kg=MASS_KG,
        dt_s=1e-3,
        method=Integrator.RK4,
    )
    _, L = model.propagate(x0, L0, T_S)
    assert end[1] == pytest.approx(float(L), rel=2e-3)


def test_batch_integration_equals_one_by_one():
    """A batch of initial states integrates exactly like each state alone (both schemes)."""
    height = wavy_height()
    thetas, Ls = np.array([-0.1, 0.0, 0.05]), np.array([12.0, 14.0, 15.0])
    for method in Integrator:
        batch = propagate(
            thetas, Ls, 0.05, T_S, height=height, mass_kg=MASS_KG, dt_s=2e-3, method=method
        )
        for i in range(3):
            alone = propagate(
                float(thetas[i]),
                float(Ls[i]),
                0.05,
                T_S,
                height=height,
                mass_kg=MASS_KG,
                dt_s=2e-3,
                method=method,
            )
            assert batch[0][i] == pytest.approx(alone[0], abs=1e-14)
            assert batch[1][i] == pytest.approx(alone[1], abs=1e-12)


def test_step_times_take_whole_steps_then_end_exactly():
    """The grid steps by dt from t0, ends exactly on t1, and never steps more than dt."""
    times = step_times(0.0123, 0.4, 1e-3)
    assert times[0] == 0.0123 and times[-1] == 0.4
    steps = np.diff(times)
    assert np.all(steps > 0.0) and np.all(steps <= 1e-3 + 1e-15)
    np.testing.assert_allclose(steps[:-1], 1e-3, rtol=1e-9)
    assert step_times(0.4, 0.4, 1e-3).tolist() == [0.4]
    with pytest.raises(ConfigError, match="dt_s"):
        step_times(0.0, 0.4, 0.0)


def test_bezier_height_rate_is_phase_derivative_over_duration():
    """BezierHeight.rdot equals a central finite difference of r(t) in time."""
    height = wavy_height()
    t, eps = 0.17, 1e-6
    finite_difference = (height.r_at_time(t + eps) - height.r_at_time(t - eps)) / (2 * eps)
    assert float(height.rdot(t / T_S)) == pytest.approx(float(finite_difference), rel=1e-7)


def test_height_profiles_refuse_bad_values():
    """Non-positive lengths or durations raise ConfigError naming the field."""
    with pytest.raises(ConfigError, match=r"alpha_m\[1\]"):
        BezierHeight([0.8, -0.1, 0.8], T_S)
    with pytest.raises(ConfigError, match="step_duration_s"):
        ConstantHeight(0.85, 0.0)


def test_model_modules_import_no_solver():
    """Importing gaitlib.alip pulls in neither CasADi nor SciPy's optimizers or integrators."""
    code = (
        "import sys, gaitlib.alip;"
        "bad = [m for m in ('casadi', 'scipy.optimize', 'scipy.integrate') if m in sys.modules];"
        "print(','.join(bad))"
    )
    root = str(Path(gaitlib.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == ""
