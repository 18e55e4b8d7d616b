"""Sagittal ankle-torque MPC: optimality, effect, bounds and the never-raise contract."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import lsq_linear

import gaitlib.alip.mpc as mpc_module
from gaitlib.alip import (
    AnkleTorqueMPC,
    BoxQPSolution,
    ImpactMap,
    Integrator,
    MPCConfig,
    MPCStatus,
    NominalStep,
    Plane,
    impact_jacobian,
    impact_map,
    integrate,
    interval_transition,
    propagate,
    solve_box_lowrank_qp,
    synthetic_gait,
)
from gaitlib.errors import ConfigError


def torqued_nominal(amplitude_nm: float = 6.0) -> NominalStep:
    """The synthetic sagittal step re-integrated under u*(s) = amplitude · sin(π s)."""
    base = synthetic_gait().sagittal
    T = base.step_duration_s
    trajectory = integrate(
        float(base.theta_rad[0]),
        float(base.L[0]),
        0.0,
        T,
        height=base.height,
        mass_kg=base.mass_kg,
        dt_s=T / 800,
        method=Integrator.RK4,
        torque_nm=lambda t: amplitude_nm * np.sin(np.pi * t / T),
    )
    s = trajectory.t_s / T
    return NominalStep(
        plane=Plane.SAGITTAL,
        s=s,
        theta_rad=trajectory.theta_rad,
        L=trajectory.L,
        r_m=base.height.r(s),
        rdot_mps=base.height.rdot(s),
        u_nm=amplitude_nm * np.sin(np.pi * s),
        step_duration_s=T,
        mass_kg=base.mass_kg,
        step_vector_m=base.step_vector_m,
        r_alpha_m=base.r_alpha_m,
    )


@pytest.fixture(scope="module")
def nominal() -> NominalStep:
    return torqued_nominal()


def built(nominal: NominalStep, **config) -> AnkleTorqueMPC:
    controller = AnkleTorqueMPC(MPCConfig(**config))
    controller.build(nominal)
    return controller


def bvls(qp) -> np.ndarray:
    """Independent reference: the QP as a bounded linear least-squares problem (SciPy BVLS)."""
    root_w, root_d = np.sqrt(qp.weights), np.sqrt(qp.d)
    matrix = np.vstack([root_w[:, None] * qp.G, np.diag(root_d)])
    target = np.concatenate([-root_w * qp.a, np.zeros(qp.d.size)])
    return lsq_linear(matrix, target, bounds=(qp.lo, qp.hi), method="bvls", tol=1e-13).x


def objective(qp, u) -> float:
    """Primal objective ½ Σ w (a + G u)² + ½ Σ d u²."""
    return 0.5 * float(qp.weights @ (qp.a + qp.G @ u) ** 2) + 0.5 * float(qp.d @ u**2)


def simulate(nominal, theta, L, t0, t1, u_nm):
    """Nonlinear variable-height ALIP with the nominal r(s) and a held torque (RK4)."""
    return propagate(
        theta,
        L,
        t0,
        t1,
        height=nominal.height,
        mass_kg=nominal.mass_kg,
        dt_s=5e-4,
        method=Integrator.RK4,
        torque_nm=u_nm,
    )


def test_config_is_validated_with_field_names():
    """Out-of-range settings raise ConfigError naming the field."""
    for field, value in (
        ("horizon_steps", 3),
        ("torque_bound_nm", 0.0),
        ("dt_s", 1.0),
        ("torque_weight", -1.0),
        ("end_L_weight", float("nan")),
    ):
        with pytest.raises(ConfigError, match=field):
            MPCConfig(**{field: value})
    with pytest.raises(ConfigError, match="terminal"):
        MPCConfig(end_L_weight=0.0, end_theta_weight=0.0)


def test_interval_transition_is_the_matrix_exponential():
    """Φ and Γ equal the exponential of the augmented matrix [[A, B], [0, 0]] · h."""
    alpha, beta, h = 1.0 / (32.0 * 0.86**2), 32.0 * 9.81 * 0.86 * math.cos(0.1), 0.02
    (p00, p01, p10, p11), gamma = interval_transition(alpha, beta, h)
    augmented = np.array([[0.0, alpha, 0.0], [beta, 0.0, 1.0], [0.0, 0.0, 0.0]])
    exact = expm(augmented * h)
    np.testing.assert_allclose([[p00, p01], [p10, p11]], exact[:2, :2], rtol=1e-13)
    np.testing.assert_allclose(gamma, exact[:2, 2], rtol=1e-12)
    (q00, _, _, _), small = interval_transition(alpha, beta, 1e-9)  # series branch
    assert q00 == pytest.approx(1.0) and small[1] == pytest.approx(1e-9, rel=1e-9)


def test_build_refuses_a_lateral_nominal():
    """The ankle-torque MPC is sagittal; a lateral nominal is refused."""
    with pytest.raises(ConfigError, match="nominal"):
        AnkleTorqueMPC().build(synthetic_gait().lateral)


@pytest.mark.parametrize("horizon_steps", [1, 2])
def test_zero_perturbation_returns_the_nominal_torque(nominal, horizon_steps):
    """On the nominal state the MPC returns u*(s) and predicts the nominal end-of-step L."""
    controller = built(nominal, horizon_steps=horizon_steps, end_theta_weight=0.5)
    for s in np.linspace(0.0, 0.99, 23):
        theta, L, u = controller.nominal_at(float(s))
        result = controller.solve((theta, L), float(s))
        assert result.status is MPCStatus.SOLVED and not result.fallback
        assert result.u_nm == pytest.approx(u, abs=1e-9)
        assert u == pytest.approx(6.0 * math.sin(math.pi * s), abs=1e-3)
        assert result.predicted_end_L == pytest.approx(nominal.L[-1], abs=1e-9)


@pytest.mark.parametrize("horizon_steps", [1, 2])
def test_qp_solution_matches_bounded_least_squares(nominal, horizon_steps):
    """The structured solver's minimiser equals SciPy's BVLS on MPC QPs (seeded states)."""
    controller = built(
        nominal, horizon_steps=horizon_steps, end_theta_weight=20.0, next_end_theta_weight=5.0
    )
    rng = np.random.default_rng(0)
    for _ in range(30):
        s = float(rng.uniform(0.0, 0.99))
        theta, L, _ = controller.nominal_at(s)
        qp = controller.condensed_qp((theta + rng.normal(scale=0.05), L + rng.normal(scale=4)), s)
        solution = solve_box_lowrank_qp(qp.G, qp.weights, qp.a, qp.d, qp.lo, qp.hi)
        assert solution.converged
        np.testing.assert_allclose(solution.u, bvls(qp), atol=1e-7)


def test_structured_solver_matches_bounded_least_squares_on_random_problems():
    """Random ranks 1–4, weights, regularisation and boxes (some excluding 0), cold and warm."""
    rng = np.random.default_rng(1)
    for _ in range(60):
        r, n = int(rng.integers(1, 5)), int(rng.integers(1, 45))
        G = rng.normal(size=(r, n)) * rng.uniform(0.01, 1.0)
        weights = rng.uniform(0.1, 10.0, r)
        a = rng.normal(scale=5.0, size=r)
        d = rng.uniform(1e-4, 1e-1, n)
        center = rng.normal(scale=2.0, size=n)
        half = rng.uniform(0.1, 3.0, n)
        lo, hi = center - half, center + half
        solution = solve_box_lowrank_qp(G, weights, a, d, lo, hi)
        problem = type("QP", (), dict(G=G, weights=weights, a=a, d=d, lo=lo, hi=hi))
        reference = bvls(problem)
        assert solution.converged
        np.testing.assert_allclose(solution.u, reference, atol=1e-7)
        warm = solve_box_lowrank_qp(G, weights, a, d, lo, hi, solution.mu)
        assert warm.iterations == 0
        np.testing.assert_array_equal(warm.u, solution.u)


def test_structured_solver_converges_from_arbitrary_warm_starts():
    """Badly scaled problems started from far-off duals still converge to the BVLS optimum."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        r, n = int(rng.integers(1, 5)), int(rng.integers(1, 45))
        G = rng.normal(size=(r, n)) * 10 ** rng.uniform(-3, 0)
        weights, a = 10 ** rng.uniform(-2, 2, r), rng.normal(scale=10.0, size=r)
        d = 10 ** rng.uniform(-5, -1, n)
        center, half = rng.normal(scale=5.0, size=n), rng.uniform(0.01, 5.0, n)
        mu0 = rng.normal(scale=10 ** rng.uniform(-1, 3), size=r)
        solution = solve_box_lowrank_qp(G, weights, a, d, center - half, center + half, mu0)
        assert solution.converged and solution.iterations <= 30
        problem = type(
            "QP", (), dict(G=G, weights=weights, a=a, d=d, lo=center - half, hi=center + half)
        )
        reference = bvls(problem)
        best = objective(problem, reference)
        assert objective(problem, solution.u) <= best + 1e-9 * (1.0 + best)


def test_perturbation_reduces_predicted_end_of_step_error(nominal):
    """For perturbed states the predicted |L_end − L*_end| is smaller than under u*."""
    controller = built(nominal)
    rng = np.random.default_rng(2)
    for _ in range(40):
        s = float(rng.uniform(0.0, 0.9))
        theta, L, _ = controller.nominal_at(s)
        state = (theta + rng.normal(scale=0.01), L + rng.normal(scale=1.0))
        qp = controller.condensed_qp(state, s)
        error_nominal_torque = abs(qp.end_state_offset[1])
        result = controller.solve(state, s)
        error_mpc = abs(result.predicted_end_L - nominal.L[-1])
        assert error_mpc < error_nominal_torque
        if error_nominal_torque > 0.05:
            assert error_mpc <= 0.5 * error_nominal_torque


def test_linear_prediction_matches_the_nonlinear_model(nominal):
    """Applying the planned torques to the nonlinear model ends near the predicted L."""
    controller = built(nominal)
    T = nominal.step_duration_s
    s0 = 0.23
    theta, L, _ = controller.nominal_at(s0)
    state = (theta + 0.004, L + 0.6)
    qp = controller.condensed_qp(state, s0)
    plan = solve_box_lowrank_qp(qp.G, qp.weights, qp.a, qp.d, qp.lo, qp.hi).u
    predicted = nominal.L[-1] + qp.end_state_offset[1] + qp.end_state_sensitivity[1] @ plan
    starts = np.concatenate([[s0], qp.interval_end_phases[:-1]])
    theta_now, L_now = state
    for start, end, du in zip(starts, qp.interval_end_phases, plan, strict=True):

        def torque(t, du=du):
            return np.interp(t / T, nominal.s, nominal.u_nm) + du

        theta_now, L_now = simulate(nominal, theta_now, L_now, start * T, end * T, torque)
    assert abs(L_now - predicted) < 0.02 * abs(qp.end_state_offset[1])


def test_closed_loop_mpc_reduces_end_of_step_error_in_the_nonlinear_model(nominal):
    """Re-solving every 2 ms on the nonlinear model cuts the end-of-step L error by 10×."""
    controller = built(nominal)
    T, tick = nominal.step_duration_s, 0.002
    theta0, L0, _ = controller.nominal_at(0.1)
    start = (theta0 + 0.01, L0 - 1.5)

    def run(use_mpc: bool) -> float:
        theta, L = start
        for k in range(round(0.9 * T / tick)):
            t = 0.1 * T + k * tick
            if use_mpc:
                u = controller.solve((theta, L), t / T).u_nm
            else:
                u = float(np.interp(t / T, nominal.s, nominal.u_nm))
            theta, L = simulate(nominal, theta, L, t, min(t + tick, T), u)
        return abs(L - nominal.L[-1])

    open_loop, closed_loop = run(False), run(True)
    assert open_loop > 0.5
    assert closed_loop < 0.1 * open_loop


@pytest.mark.parametrize("bound_nm", [5.0, 23.0])
def test_torque_bound_always_holds_at_random_states(nominal, bound_nm):
    """|u| ≤ bound for wild states and phases; every planned δu lies in its box."""
    controller = built(nominal, torque_bound_nm=bound_nm, horizon_steps=2)
    rng = np.random.default_rng(3)
    for _ in range(300):
        s = float(rng.uniform(0.0, 1.0))
        theta, L, _ = controller.nominal_at(s)
        state = (theta + rng.uniform(-0.4, 0.4), L + rng.uniform(-30.0, 30.0))
        result = controller.solve(state, s)
        assert abs(result.u_nm) <= bound_nm
        assert not result.fallback
        qp = controller.condensed_qp(state, s)
        plan = solve_box_lowrank_qp(qp.G, qp.weights, qp.a, qp.d, qp.lo, qp.hi).u
        assert np.all(plan >= qp.lo) and np.all(plan <= qp.hi)


def test_invalid_inputs_fall_back_to_the_clamped_nominal_torque():
    """NaN state or phase, or a phase past the end, return clamped u* with fallback=True."""
    controller = built(torqued_nominal(amplitude_nm=30.0), torque_bound_nm=23.0)
    theta, L, u = controller.nominal_at(0.5)
    assert u > 23.0
    for state, s, status in (
        ((math.nan, L), 0.5, MPCStatus.INVALID_INPUT),
        ((theta, math.inf), 0.5, MPCStatus.INVALID_INPUT),
        ((theta, L), 1.0, MPCStatus.NO_TIME_LEFT),
        ((theta, L), -0.2, MPCStatus.INVALID_INPUT),
    ):
        result = controller.solve(state, s)
        assert result.fallback and result.status is status
        assert abs(result.u_nm) <= 23.0
    assert controller.solve((math.nan, L), 0.5).u_nm == 23.0  # u*(0.5) = 30, clamped
    nan_phase = controller.solve((theta, L), math.nan)
    assert nan_phase.fallback and nan_phase.u_nm == 0.0
    garbage = controller.solve("not a state", 0.5)  # type: ignore[arg-type]
    assert garbage.fallback and garbage.status is MPCStatus.INVALID_INPUT


def test_solver_failure_falls_back_and_never_raises(nominal, monkeypatch):
    """A raising or non-converging QP solver gives the clamped nominal torque and a status."""
    controller = built(nominal)
    theta, L, u = controller.nominal_at(0.4)

    def broken(*args, **kwargs):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(mpc_module, "solve_box_lowrank_qp", broken)
    result = controller.solve((theta + 0.01, L), 0.4)
    assert result.fallback and result.status is MPCStatus.SOLVER_ERROR
    assert result.u_nm == pytest.approx(u)

    def stuck(G, weights, a, d, lo, hi, mu0=None, **kwargs):
        return BoxQPSolution(np.zeros(d.size), np.zeros(a.size), 30, False, 1.0)

    monkeypatch.setattr(mpc_module, "solve_box_lowrank_qp", stuck)
    result = controller.solve((theta + 0.01, L), 0.4)
    assert result.fallback and result.status is MPCStatus.NOT_CONVERGED


def test_solve_before_build_reports_instead_of_raising():
    """An unbuilt MPC answers with a fallback rather than an exception."""
    result = AnkleTorqueMPC().solve((0.0, 10.0), 0.5)
    assert result.fallback and result.status is MPCStatus.SOLVER_ERROR and result.u_nm == 0.0


def test_warm_start_reuses_the_previous_solution(nominal):
    """Solving the same tick twice takes no Newton iteration the second time."""
    controller = built(nominal)
    theta, L, _ = controller.nominal_at(0.3)
    first = controller.solve((theta + 0.02, L + 2.0), 0.3)
    second = controller.solve((theta + 0.02, L + 2.0), 0.3)
    assert first.iterations >= 1 and second.iterations == 0
    assert second.u_nm == pytest.approx(first.u_nm, abs=1e-12)
    controller.reset_warm_start()
    assert controller.solve((theta + 0.02, L + 2.0), 0.3).iterations >= 1


def test_an_external_impact_jacobian_replaces_the_reduced_one(nominal):
    """build() accepts a 2 × 2 impact Jacobian (e.g. from the full-order impact) and checks it."""
    default = built(nominal, horizon_steps=2)
    J = impact_jacobian(
        nominal.theta_rad[-1],
        nominal.L[-1],
        nominal.r_m[-1],
        nominal.rdot_mps[-1],
        nominal.step_vector_m,
        nominal.mass_kg,
    )
    explicit = AnkleTorqueMPC(MPCConfig(horizon_steps=2))
    explicit.build(nominal, impact_jacobian_2x2=J)
    theta, L, _ = default.nominal_at(0.5)
    state = (theta + 0.01, L + 1.0)
    assert explicit.solve(state, 0.5).u_nm == pytest.approx(default.solve(state, 0.5).u_nm)
    with pytest.raises(ConfigError, match="impact_jacobian_2x2"):
        explicit.build(nominal, impact_jacobian_2x2=np.eye(3))


def test_two_step_horizon_predicts_through_the_impact(nominal):
    """The linearized next-step prediction matches the nonlinear model through the impact map."""
    controller = built(nominal, horizon_steps=2, end_L_weight=0.0, next_end_theta_weight=1.0)
    T = nominal.step_duration_s
    s0, delta = 0.6, (0.002, 0.3)
    theta, L, _ = controller.nominal_at(s0)
    qp = controller.condensed_qp((theta + delta[0], L + delta[1]), s0)
    nominal_torque = lambda t: np.interp(t / T, nominal.s, nominal.u_nm)  # noqa: E731

    def through_next_step(theta_start, L_start):
        end = simulate(nominal, theta_start, L_start, s0 * T, T, nominal_torque)
        after = impact_map(
            *end, nominal.r_m[-1], nominal.rdot_mps[-1], nominal.step_vector_m, nominal.mass_kg
        )
        return simulate(nominal, after.theta_rad, after.L, 0.0, T, nominal_torque)

    perturbed = np.array(through_next_step(theta + delta[0], L + delta[1]))
    unperturbed = np.array(through_next_step(theta, L))
    # rows kept: next-end θ (row 2) then next-end L (row 3)
    np.testing.assert_allclose(qp.a, perturbed - unperturbed, rtol=0.02, atol=1e-4)


@pytest.mark.parametrize("horizon_steps", [1, 2])
def test_a_sole_lever_bounds_the_moment_about_the_sole_too(nominal, horizon_steps):
    """With λ*(s) given, u stays within ±ū and u + λ*(s) within ±s̄ at wild states, and the
    planned moments of every interval respect both; without it only ±ū applies."""
    from dataclasses import replace

    lever = 15.0 * np.cos(np.pi * nominal.s)  # +15 N·m at touchdown, −15 at lift-off
    levered = replace(nominal, sole_lever_nm=lever)
    controller = built(levered, torque_bound_nm=23.0, sole_moment_bound_nm=20.0,
                       horizon_steps=horizon_steps)  # fmt: skip
    rng = np.random.default_rng(5)
    pushed_to_a_sole_bound = 0
    for _ in range(300):
        s = float(rng.uniform(0.0, 0.999))
        c = float(np.interp(s, levered.s, lever))
        assert controller.bounds_at(s) == pytest.approx(
            (max(-23.0, -20.0 - c), min(23.0, 20.0 - c))
        )
        theta, L, _ = controller.nominal_at(s)
        result = controller.solve((theta + rng.uniform(-0.4, 0.4), L + rng.uniform(-30, 30)), s)
        assert not result.fallback
        assert abs(result.u_nm) <= 23.0 + 1e-9
        assert abs(result.u_nm + c) <= 20.0 + 1e-9
        pushed_to_a_sole_bound += abs(abs(result.u_nm + c) - 20.0) < 1e-9 and abs(c) > 3.0
    assert pushed_to_a_sole_bound > 10  # the sole's bound is the active one in those states
    assert built(nominal, sole_moment_bound_nm=1.0).bounds_at(0.3) == (-23.0, 23.0)
    step = mpc_module.LinearizedStep(levered, 20, 23.0, 20.0)
    midpoints = (np.arange(20) + 0.5) / 20
    c = np.interp(midpoints, levered.s, lever)
    u = np.interp(midpoints, levered.s, levered.u_nm)
    np.testing.assert_allclose(step.lo + u, np.maximum(-23.0, -20.0 - c))
    np.testing.assert_allclose(step.hi + u, np.minimum(23.0, 20.0 - c))


def test_the_impact_map_is_a_validated_setting_and_full_order_needs_its_jacobian(nominal):
    """``impact_map`` takes the enum or its value and names itself when refused; a two-step
    MPC told to use the full-order map refuses to build without that map's Jacobian (a
    one-step MPC needs none)."""
    assert MPCConfig(impact_map="full_order").impact_map is ImpactMap.FULL_ORDER
    assert MPCConfig().impact_map is ImpactMap.REDUCED
    with pytest.raises(ConfigError, match="impact_map"):
        MPCConfig(impact_map="exact")
    two_step = AnkleTorqueMPC(MPCConfig(horizon_steps=2, impact_map=ImpactMap.FULL_ORDER))
    with pytest.raises(ConfigError, match="impact_jacobian_2x2"):
        two_step.build(nominal)
    two_step.build(nominal, impact_jacobian_2x2=np.eye(2))
    AnkleTorqueMPC(MPCConfig(impact_map="full_order")).build(nominal)
