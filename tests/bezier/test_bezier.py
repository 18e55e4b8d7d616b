"""Properties of gaitlib.bezier, checked against independent references.

References: ``scipy.interpolate.BPoly`` for values and derivatives, central finite differences,
the convex hull of the control polygon, an explicit KKT solve for the constrained fit, and the
binomial formula of the Bernstein polynomials written out here.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import FrozenInstanceError
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import BPoly
from scipy.spatial import ConvexHull

from gaitlib.bezier import (
    BezierCurves,
    BezierFitError,
    bernstein_basis,
    elevate_degree,
    evaluate,
    fit,
    hold_start,
    hold_start_weights,
    mirror,
)
from gaitlib.errors import ConfigError

DEGREES = range(1, 9)
REPO_ROOT = Path(__file__).resolve().parents[2]


def random_alpha(seed: int, n_out: int, degree: int) -> np.ndarray:
    """Control points with entries of order one, reproducible from ``seed``."""
    return np.random.default_rng(seed).normal(size=(n_out, degree + 1))


def reference_design(phases: np.ndarray, degree: int) -> np.ndarray:
    """Bernstein collocation matrix written from the binomial formula (no gaitlib code)."""
    return np.array(
        [
            [math.comb(degree, i) * p**i * (1.0 - p) ** (degree - i) for i in range(degree + 1)]
            for p in phases
        ]
    )


def bpoly(alpha: np.ndarray) -> BPoly:
    """SciPy's Bernstein polynomial on [0, 1] with the same control points, outputs last."""
    return BPoly(alpha.T[:, None, :], [0.0, 1.0])


# --- basis and evaluation --------------------------------------------------------------------


@pytest.mark.parametrize("degree", range(0, 9))
def test_basis_is_a_nonnegative_partition_of_unity_on_the_unit_interval(degree):
    """On [0, 1] every Bernstein polynomial is >= 0 and they sum to 1; derivatives sum to 0."""
    phases = np.random.default_rng(degree).uniform(size=50)
    basis = bernstein_basis(phases, degree)
    assert basis.shape == (50, degree + 1)
    assert (basis >= 0.0).all()
    np.testing.assert_allclose(basis.sum(axis=1), 1.0, atol=1e-14)
    for derivative in (1, 2):
        rows = bernstein_basis(phases, degree, derivative).sum(axis=1)
        np.testing.assert_allclose(rows, 0.0, atol=1e-10)


def test_basis_of_a_scalar_phase_is_one_row_of_the_array_basis():
    """A scalar phase returns shape (M + 1,), equal to the row for that phase in an array."""
    phases = np.array([0.0, 0.3, 1.0])
    for derivative in (0, 1, 2):
        matrix = bernstein_basis(phases, 5, derivative)
        np.testing.assert_array_equal(bernstein_basis(0.3, 5, derivative), matrix[1])


@pytest.mark.parametrize("degree", DEGREES)
def test_evaluate_and_derivatives_match_scipy_bpoly(degree):
    """b, db/ds and d²b/ds² equal scipy's BPoly at random phases to 1e-12 (array and scalar)."""
    rng = np.random.default_rng(100 + degree)
    alpha = random_alpha(degree, 4, degree)
    phases = np.concatenate([[0.0, 1.0], rng.uniform(size=30)])
    reference = bpoly(alpha)
    for derivative in (0, 1, 2):
        expected = reference(phases, nu=derivative).T  # (n_out, n_phases)
        np.testing.assert_allclose(evaluate(alpha, phases, derivative), expected, atol=1e-12)
        for k in (0, 1, 5):
            scalar = evaluate(alpha, float(phases[k]), derivative)
            np.testing.assert_allclose(scalar, expected[:, k], atol=1e-12)


@pytest.mark.parametrize("degree", DEGREES)
def test_scalar_fast_path_agrees_with_vectorised_path(degree):
    """The scalar-phase fast path and the array path give the same values to round-off."""
    alpha = random_alpha(200 + degree, 9, degree)
    for phase in np.random.default_rng(degree).uniform(size=10):
        for derivative in (0, 1, 2):
            vectorised = evaluate(alpha, np.array([phase]), derivative)[:, 0]
            np.testing.assert_allclose(
                evaluate(alpha, phase, derivative), vectorised, rtol=1e-13, atol=1e-13
            )


def test_result_shapes_follow_alpha_and_phase_dimensions():
    """2-D alpha gives (n_out, len(s)) or (n_out,); 1-D alpha gives (len(s),) or a float."""
    alpha = random_alpha(1, 3, 4)
    phases = np.linspace(0.0, 1.0, 7)
    assert evaluate(alpha, phases).shape == (3, 7)
    assert evaluate(alpha, 0.5).shape == (3,)
    assert evaluate(alpha, np.float64(0.5), 2).shape == (3,)
    assert evaluate(alpha[0], phases).shape == (7,)
    assert isinstance(evaluate(alpha[0], 0.5), float)
    np.testing.assert_allclose(evaluate(alpha[0], phases), evaluate(alpha, phases)[0], atol=1e-15)


@pytest.mark.parametrize("degree", DEGREES)
def test_derivatives_match_central_finite_differences(degree):
    """db/ds and d²b/ds² match central differences of b (step 1e-5 and 1e-4)."""
    alpha = random_alpha(300 + degree, 3, degree)
    phases = np.random.default_rng(degree).uniform(0.05, 0.95, size=20)
    value = evaluate(alpha, phases)
    h1, h2 = 1e-5, 1e-4
    first = (evaluate(alpha, phases + h1) - evaluate(alpha, phases - h1)) / (2 * h1)
    second = (evaluate(alpha, phases + h2) - 2 * value + evaluate(alpha, phases - h2)) / h2**2
    d1, d2 = evaluate(alpha, phases, 1), evaluate(alpha, phases, 2)
    np.testing.assert_allclose(first, d1, atol=1e-7 * max(1.0, np.abs(d1).max()))
    np.testing.assert_allclose(second, d2, atol=1e-5 * max(1.0, np.abs(d2).max()))


@pytest.mark.parametrize("degree", DEGREES)
def test_curve_stays_within_the_range_of_its_control_points(degree):
    """Each output's samples on [0, 1] lie in [min α, max α] of that output's row."""
    alpha = random_alpha(400 + degree, 5, degree)
    values = evaluate(alpha, np.linspace(0.0, 1.0, 501))
    assert (values >= alpha.min(axis=1, keepdims=True) - 1e-12).all()
    assert (values <= alpha.max(axis=1, keepdims=True) + 1e-12).all()


@pytest.mark.parametrize("degree", range(2, 9))
def test_planar_curve_lies_in_the_convex_hull_of_its_control_polygon(degree):
    """Points (b_x(s), b_y(s)) satisfy every facet inequality of the control points' hull."""
    alpha = random_alpha(500 + degree, 2, degree)
    hull = ConvexHull(alpha.T)
    points = evaluate(alpha, np.linspace(0.0, 1.0, 501)).T  # (n_points, 2)
    signed_distance = points @ hull.equations[:, :2].T + hull.equations[:, 2]
    assert signed_distance.max() <= 1e-12


@pytest.mark.parametrize("degree", DEGREES)
def test_curve_interpolates_end_control_points_with_polygon_end_slopes(degree):
    """b(0) = α_0, b(1) = α_M, b'(0) = M(α_1 − α_0) and b'(1) = M(α_M − α_{M−1})."""
    alpha = random_alpha(600 + degree, 4, degree)
    np.testing.assert_allclose(evaluate(alpha, 0.0), alpha[:, 0], atol=1e-15)
    np.testing.assert_allclose(evaluate(alpha, 1.0), alpha[:, -1], atol=1e-15)
    start_slope = degree * (alpha[:, 1] - alpha[:, 0])
    end_slope = degree * (alpha[:, -1] - alpha[:, -2])
    np.testing.assert_allclose(evaluate(alpha, 0.0, 1), start_slope, atol=1e-13)
    np.testing.assert_allclose(evaluate(alpha, 1.0, 1), end_slope, atol=1e-13)


def test_extrapolation_continues_the_polynomial_outside_the_unit_interval():
    """With extrapolate=True, values outside [0, 1] equal scipy's extrapolated BPoly."""
    alpha = random_alpha(7, 3, 5)
    phases = np.array([-0.2, -0.01, 1.01, 1.3])
    for derivative in (0, 1, 2):
        expected = bpoly(alpha)(phases, nu=derivative).T
        result = evaluate(alpha, phases, derivative, extrapolate=True)
        np.testing.assert_allclose(result, expected, atol=1e-11)
        scalar = evaluate(alpha, 1.3, derivative, extrapolate=True)
        np.testing.assert_allclose(scalar, expected[:, -1], atol=1e-11)


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("times", [0, 1, 3])
def test_degree_elevation_preserves_the_curve_and_its_derivatives(degree, times):
    """elevate_degree adds `times` control points and leaves b, b', b'' unchanged."""
    alpha = random_alpha(700 + degree, 3, degree)
    elevated = elevate_degree(alpha, times)
    assert elevated.shape == (3, degree + 1 + times)
    phases = np.random.default_rng(degree).uniform(size=25)
    for derivative in (0, 1, 2):
        np.testing.assert_allclose(
            evaluate(elevated, phases, derivative), evaluate(alpha, phases, derivative), atol=1e-11
        )
    np.testing.assert_array_equal(elevate_degree(alpha[1], times), elevated[1])


# --- fitting ---------------------------------------------------------------------------------


@pytest.mark.parametrize("degree", DEGREES)
def test_fit_recovers_the_coefficients_of_a_sampled_bezier_curve(degree):
    """Noise-free samples of a degree-M curve give back its control points (also weighted)."""
    alpha = random_alpha(800 + degree, 4, degree)
    rng = np.random.default_rng(degree)
    dense = np.linspace(0.0, 1.0, 3 * degree + 5)
    minimal = np.sort(rng.uniform(size=degree + 1))  # exactly M + 1 samples: interpolation
    for phases in (dense, minimal):
        samples = evaluate(alpha, phases)
        np.testing.assert_allclose(fit(phases, samples, degree), alpha, atol=1e-8)
        weights = rng.uniform(0.1, 10.0, size=phases.size)
        np.testing.assert_allclose(fit(phases, samples, degree, weights=weights), alpha, atol=1e-8)
    recovered = fit(dense, evaluate(alpha, dense), degree, fix_start=True, fix_end=True)
    np.testing.assert_allclose(recovered, alpha, atol=1e-8)
    np.testing.assert_allclose(fit(dense, evaluate(alpha[0], dense), degree), alpha[0], atol=1e-8)


def noisy_samples(seed: int, n_out: int = 3, n_samples: int = 40):
    """A smooth trajectory with noise on [0, 1] (not a polynomial), and its phases."""
    rng = np.random.default_rng(seed)
    phases = np.linspace(0.0, 1.0, n_samples)
    clean = np.sin(2.5 * np.pi * phases + rng.uniform(0, np.pi, size=(n_out, 1)))
    return phases, clean + 0.05 * rng.normal(size=(n_out, n_samples))


def weighted_residual(alpha, phases, samples, weights):
    """Σ_k w_k ‖b(s_k) − y_k‖² summed over outputs."""
    return float((weights * (evaluate(alpha, phases) - samples) ** 2).sum())


@pytest.mark.parametrize(("fix_start", "fix_end"), [(True, False), (False, True), (True, True)])
def test_endpoint_constrained_fit_pins_endpoints_and_solves_the_kkt_system(fix_start, fix_end):
    """Pinned endpoints are hit exactly, and α equals an explicit KKT solution of the problem."""
    phases, samples = noisy_samples(1)
    degree = 5
    weights = np.random.default_rng(2).uniform(0.5, 2.0, size=phases.size)
    alpha = fit(phases, samples, degree, fix_start=fix_start, fix_end=fix_end, weights=weights)
    if fix_start:
        np.testing.assert_array_equal(evaluate(alpha, 0.0), samples[:, 0])
    if fix_end:
        np.testing.assert_array_equal(evaluate(alpha, 1.0), samples[:, -1])

    design = reference_design(phases, degree)
    ends = [p for p, pinned in ((0.0, fix_start), (1.0, fix_end)) if pinned]
    constraint = reference_design(np.array(ends), degree)
    gram = design.T @ (weights[:, None] * design)
    kkt = np.block([[2 * gram, constraint.T], [constraint, np.zeros((len(ends), len(ends)))]])
    for row in range(samples.shape[0]):
        targets = [samples[row, 0] if p == 0.0 else samples[row, -1] for p in ends]
        rhs = np.concatenate([2 * design.T @ (weights * samples[row]), targets])
        expected = np.linalg.solve(kkt, rhs)[: degree + 1]
        np.testing.assert_allclose(alpha[row], expected, atol=1e-9)


@pytest.mark.parametrize("degree", [2, 4, 6])
def test_endpoint_constrained_fit_is_no_better_than_the_unconstrained_fit(degree):
    """Pinning endpoints can only raise (never lower) the least-squares residual."""
    phases, samples = noisy_samples(degree)
    weights = np.ones(phases.size)
    free = weighted_residual(fit(phases, samples, degree), phases, samples, weights)
    for fix_start, fix_end in [(True, False), (False, True), (True, True)]:
        pinned = fit(phases, samples, degree, fix_start=fix_start, fix_end=fix_end)
        assert weighted_residual(pinned, phases, samples, weights) >= free - 1e-12


def test_weighted_fit_solves_the_weighted_normal_equations():
    """With weights w, α solves (AᵀWA) α = AᵀW y for the binomial-formula design matrix A."""
    phases, samples = noisy_samples(3)
    weights = np.random.default_rng(4).uniform(0.1, 5.0, size=phases.size)
    alpha = fit(phases, samples, 4, weights=weights)
    design = reference_design(phases, 4)
    expected = np.linalg.solve(
        design.T @ (weights[:, None] * design), design.T @ (weights[:, None] * samples.T)
    ).T
    np.testing.assert_allclose(alpha, expected, atol=1e-10)


def test_fit_refuses_samples_that_do_not_determine_the_curve():
    """Samples crowded near s = 0 cannot fix a degree-30 curve: BezierFitError, with its rank."""
    phases = np.linspace(0.0, 1e-3, 40)
    with pytest.raises(BezierFitError) as err:
        fit(phases, np.sin(phases), 30)
    assert err.value.rank < err.value.n_free == 31
    assert "lower the degree" in str(err.value)


# --- manipulation ----------------------------------------------------------------------------


def test_mirror_twice_is_identity_and_flips_exactly_the_negative_rows():
    """mirror(mirror(α)) = α, and the mirrored curve is signs · b(s)."""
    alpha = random_alpha(9, 4, 5)
    signs = [1, -1, -1, 1]
    mirrored = mirror(alpha, signs)
    np.testing.assert_array_equal(mirror(mirrored, signs), alpha)
    phases = np.linspace(0.0, 1.0, 11)
    expected = np.array(signs)[:, None] * evaluate(alpha, phases)
    np.testing.assert_allclose(evaluate(mirrored, phases), expected, atol=1e-15)
    np.testing.assert_array_equal(mirror(alpha[1], [-1.0]), -alpha[1])


def test_hold_start_weights_are_one_then_taper_to_zero_at_the_endpoint():
    """w = 0 at both endpoints, 1 on the first n_points interior points, then linear to 0."""
    np.testing.assert_allclose(hold_start_weights(5), [0, 1, 1, 1, 1, 0])
    np.testing.assert_allclose(hold_start_weights(5, 1), [0, 1, 0.75, 0.5, 0.25, 0])
    np.testing.assert_allclose(hold_start_weights(6, 3), [0, 1, 1, 1, 2 / 3, 1 / 3, 0])


@pytest.mark.parametrize("n_points", [None, 1, 3])
def test_hold_start_fixes_endpoints_and_pulls_interior_points_toward_the_start(n_points):
    """Endpoints and unselected rows are unchanged; the input array is not modified; each
    interior point of a held row moves toward α_0 (same side, no farther from it)."""
    alpha = random_alpha(10, 4, 6)
    original = alpha.copy()
    held = hold_start(alpha, [0, 2], 0.7, n_points)
    np.testing.assert_array_equal(alpha, original)
    np.testing.assert_array_equal(held[[1, 3]], alpha[[1, 3]])
    np.testing.assert_array_equal(held[:, [0, -1]], alpha[:, [0, -1]])
    before = alpha[[0, 2], 1:-1] - alpha[[0, 2], :1]
    after = held[[0, 2], 1:-1] - held[[0, 2], :1]
    assert (np.abs(after) <= np.abs(before) + 1e-15).all()
    assert (after * before >= 0.0).all()
    assert np.abs(after[:, 0]).max() < np.abs(before[:, 0]).max()  # the first point moved
    np.testing.assert_array_equal(hold_start(alpha, [0, 2], 0.0, n_points), alpha)


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("amount", [0.3, 1.0])
def test_hold_start_never_moves_a_one_signed_curve_farther_from_its_start(direction, amount):
    """For a swing-foot-like row whose control points all lie on one side of α_0 (monotone
    forward or backward), |b_held(s) − α_0| <= |b(s) − α_0| at every phase s in [0, 1], and
    the held curve first covers 10 % of its travel at a later phase."""
    rng = np.random.default_rng(11)
    degree = 6
    steps = rng.uniform(0.05, 0.3, size=degree)
    row = 0.1 + direction * np.concatenate([[0.0], np.cumsum(steps)])  # sagittal position [m]
    alpha = np.vstack([row, rng.normal(size=degree + 1)])
    held = hold_start(alpha, [0], amount)
    phases = np.linspace(0.0, 1.0, 1001)
    distance = np.abs(evaluate(alpha[0], phases) - row[0])
    held_distance = np.abs(evaluate(held[0], phases) - row[0])
    assert (held_distance <= distance + 1e-14).all()
    travel = abs(row[-1] - row[0])
    assert np.argmax(held_distance > 0.1 * travel) > np.argmax(distance > 0.1 * travel)


def test_hold_start_scales_the_initial_slope_of_any_curve():
    """For any control polygon, b'(0) is scaled by (1 − amount · w_1), so near s = 0 the held
    curve is closer to α_0 than the original."""
    alpha = random_alpha(12, 3, 5)
    held = hold_start(alpha, [0, 1, 2], 0.6, n_points=2)
    np.testing.assert_allclose(evaluate(held, 0.0, 1), 0.4 * evaluate(alpha, 0.0, 1), atol=1e-13)
    early = np.abs(evaluate(held, 1e-4) - alpha[:, 0])
    assert (early < np.abs(evaluate(alpha, 1e-4) - alpha[:, 0])).all()


# --- BezierCurves ----------------------------------------------------------------------------


def test_bezier_curves_evaluate_like_their_control_points_and_look_up_rows_by_name():
    """Calling BezierCurves equals evaluate on alpha; row(name) is that name's control points."""
    alpha = random_alpha(13, 3, 5)
    curves = BezierCurves(alpha, ("swing_x", "swing_z", "stance_leg_length"))
    assert curves.degree == 5
    assert curves.n_outputs == 3
    np.testing.assert_array_equal(curves(0.4, 1), evaluate(alpha, 0.4, 1))
    np.testing.assert_array_equal(curves(np.array([0.1, 0.9])), evaluate(alpha, [0.1, 0.9]))
    np.testing.assert_array_equal(curves.row("swing_z"), alpha[1])
    assert curves.index("stance_leg_length") == 2


def test_bezier_curves_are_immutable_and_independent_of_the_input_array():
    """Fields cannot be reassigned, alpha is read-only, and later edits of the input don't leak."""
    alpha = random_alpha(14, 2, 3)
    curves = BezierCurves(alpha, ["a", "b"])
    assert curves.output_names == ("a", "b")
    alpha[0, 0] = 99.0
    assert curves.alpha[0, 0] != 99.0
    with pytest.raises(FrozenInstanceError):
        curves.alpha = alpha  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        curves.alpha[0, 0] = 1.0


def test_bezier_curves_methods_return_renamed_copies_of_the_functional_results():
    """mirror, hold_start (by name) and elevate_degree keep the names and match the functions."""
    alpha = random_alpha(15, 3, 5)
    curves = BezierCurves(alpha, ("x", "y", "z"))
    np.testing.assert_array_equal(curves.mirror([1, -1, 1]).alpha, mirror(alpha, [1, -1, 1]))
    held = curves.hold_start(["x", "z"], 0.5, 2)
    np.testing.assert_array_equal(held.alpha, hold_start(alpha, [0, 2], 0.5, 2))
    np.testing.assert_array_equal(curves.hold_start("y", 0.5).alpha, hold_start(alpha, 1, 0.5))
    assert curves.elevate_degree(2).degree == 7
    assert held.output_names == curves.output_names


# --- validation ------------------------------------------------------------------------------

A = random_alpha(16, 3, 5)
S = np.linspace(0.0, 1.0, 12)
Y = evaluate(A, S)
A_INFINITE = A.copy()
A_INFINITE[0, 1] = np.inf

BAD_INPUTS = {
    "phase above one": (lambda: bernstein_basis([0.5, 1.2], 3), "s[1]"),
    "negative degree": (lambda: bernstein_basis(0.5, -1), "degree"),
    "float degree": (lambda: bernstein_basis(0.5, 2.0), "degree"),
    "third derivative": (lambda: bernstein_basis(0.5, 3, derivative=3), "derivative"),
    "scalar phase below zero": (lambda: evaluate(A, -0.1), "s"),
    "NaN phase": (lambda: evaluate(A, float("nan")), "s"),
    "infinite phase with extrapolation": (lambda: evaluate(A, [np.inf], extrapolate=True), "s[0]"),
    "2-D phases": (lambda: evaluate(A, [[0.1, 0.2]]), "s.shape"),
    "3-D alpha": (lambda: evaluate(np.zeros((2, 3, 4)), 0.5), "alpha.shape"),
    "empty alpha": (lambda: evaluate(np.zeros((3, 0)), 0.5), "alpha.shape"),
    "boolean derivative": (lambda: evaluate(A, 0.5, derivative=True), "derivative"),
    "negative elevation": (lambda: elevate_degree(A, -1), "times"),
    "NaN control point": (lambda: elevate_degree([[0.0, np.nan, 1.0]]), "alpha[0, 1]"),
    "too few samples": (lambda: fit(S[:4], Y[:, :4], 5), "len(s)"),
    "phases not increasing": (lambda: fit(S[[0, 2, 1, *range(3, 12)]], Y, 3), "s[2]"),
    "phases out of range": (lambda: fit(S + 0.5, Y, 3), "s[6]"),
    "scalar sample phase": (lambda: fit(0.5, Y, 3), "s.shape"),
    "samples do not match phases": (lambda: fit(S, Y[:, :-1], 3), "y.shape"),
    "NaN sample": (lambda: fit(S, np.where(S > 0.5, np.nan, S), 3), "y[6]"),
    "pinned start not at zero": (lambda: fit(S[1:], Y[:, 1:], 3, fix_start=True), "s[0]"),
    "pinned end not at one": (lambda: fit(S[:-1], Y[:, :-1], 3, fix_end=True), "s[-1]"),
    "degree zero with both ends": (
        lambda: fit(S, Y, 0, fix_start=True, fix_end=True),
        "degree",
    ),
    "negative weight": (lambda: fit(S, Y, 3, weights=np.where(S > 0.95, -1.0, 1.0)), "weights[11]"),
    "weights do not match": (lambda: fit(S, Y, 3, weights=np.ones(3)), "weights.shape"),
    "too few signs": (lambda: mirror(A, [1, -1]), "signs.shape"),
    "sign not unit": (lambda: mirror(A, [1, 0.5, -1]), "signs[1]"),
    "amount above one": (lambda: hold_start(A, [0], 1.5), "amount"),
    "row out of range": (lambda: hold_start(A, [3], 0.5), "rows[0]"),
    "repeated row": (lambda: hold_start(A, [1, 1], 0.5), "rows"),
    "n_points zero": (lambda: hold_start(A, [0], 0.5, n_points=0), "n_points"),
    "n_points past interior": (lambda: hold_start(A, [0], 0.5, n_points=5), "n_points"),
    "linear curve has nothing to hold": (lambda: hold_start(A[:, :2], [0], 0.5), "degree"),
    "repeated names": (lambda: BezierCurves(A, ("x", "y", "x")), "output_names"),
    "too few names": (lambda: BezierCurves(A, ("x", "y")), "output_names"),
    "names as one string": (lambda: BezierCurves(A, "xyz"), "output_names"),
    "empty name": (lambda: BezierCurves(A, ("x", "", "z")), "output_names[1]"),
    "infinite alpha": (lambda: BezierCurves(A_INFINITE, ("x", "y", "z")), "alpha[0, 1]"),
    "1-D alpha in curves": (lambda: BezierCurves(A[0], ("x",)), "alpha.shape"),
    "unknown output name": (lambda: BezierCurves(A, ("x", "y", "z")).row("w"), "name"),
}


@pytest.mark.parametrize("case", BAD_INPUTS.values(), ids=BAD_INPUTS.keys())
def test_bad_inputs_raise_config_error_naming_the_field(case):
    """Each malformed input raises ConfigError whose field (and message) names the culprit."""
    call, field = case
    with pytest.raises(ConfigError) as err:
        call()
    assert err.value.field == field
    assert str(err.value).startswith(field)


def test_importing_gaitlib_bezier_imports_no_solver():
    """gaitlib.bezier is NumPy only: importing it loads neither casadi nor pinocchio."""
    code = (
        "import sys, gaitlib.bezier; "
        "print([m for m in ('casadi', 'pinocchio', 'scipy') if m in sys.modules])"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), *sys.path])}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert result.stdout.strip() == "[]"
