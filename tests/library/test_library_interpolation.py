"""Properties of GaitLibrary.gait_at: exact at stored points, exact for (bi)linear data."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitlib.library import (
    GaitLibrary,
    IncompatibleGaitsError,
    InterpolationMethod,
    OutsideLibraryRange,
)
from gaitlib.library.synthetic import synthetic_gait, synthetic_model

MODEL = synthetic_model()
N_OUT, DEGREE = 9, 5
COEFFICIENTS = np.random.default_rng(1).normal(size=(4, 2, N_OUT, DEGREE + 1))
"""alpha(i, s) = C0 + C1 i + C2 s + C3 i s per domain, for incline i [deg] and speed s [m/s]."""


def bilinear_alpha(incline_deg, speed_mps, *, cross=True):
    c0, c1, c2, c3 = COEFFICIENTS
    return c0 + c1 * incline_deg + c2 * speed_mps + (c3 * incline_deg * speed_mps if cross else 0)


def library_at(points, *, cross=True, **gait_options):
    """A library with one synthetic gait per point, alpha following bilinear_alpha."""
    gaits = [
        synthetic_gait(
            i,
            s,
            model=MODEL,
            seed=k,
            alpha=bilinear_alpha(i, s, cross=cross),
            step_duration_s=0.3 + 0.1 * s,
            **gait_options,
        )
        for k, (i, s) in enumerate(points)
    ]
    return GaitLibrary(MODEL, gaits)


GRID = [(i, s) for i in (-5.0, 0.0, 5.0) for s in (0.25, 0.5, 1.0)]


def assert_alpha(gait, expected):
    for k, domain in enumerate(gait.domains):
        np.testing.assert_allclose(domain.alpha, expected[k], rtol=0, atol=1e-12)


def test_gait_at_a_stored_point_returns_the_stored_gait():
    """At a stored point (within 1e-9) the result is that gait, unchanged and still verified."""
    library = library_at(GRID)
    stored = library.gait(library.gait_ids[3])
    gait = library.gait_at(stored.incline_deg + 1e-10, stored.speed_mps)
    assert gait.method is InterpolationMethod.EXACT and gait.is_stored
    assert gait.source_ids == (stored.gait_id,) and list(gait.weights) == [1.0]
    assert gait.verified and not gait.clamped
    assert (gait.incline_deg, gait.speed_mps) == stored.point
    for got, want in zip(gait.domains, stored.domains, strict=True):
        assert got.alpha is want.alpha and got.q is want.q
    assert gait.tables == stored.tables


def test_bilinear_interpolation_of_affine_alpha_is_exact_at_the_midpoint():
    """At a cell midpoint the four corners weigh 1/4 each and affine alpha is reproduced."""
    library = library_at(GRID, cross=False)
    gait = library.gait_at(2.5, 0.75)
    assert gait.method is InterpolationMethod.BILINEAR
    np.testing.assert_allclose(gait.weights, [0.25] * 4, rtol=0, atol=1e-15)
    assert_alpha(gait, bilinear_alpha(2.5, 0.75, cross=False))
    assert not gait.verified


def test_bilinear_interpolation_reproduces_bilinear_alpha_anywhere_in_the_grid():
    """Inside a full grid, alpha = C0 + C1 i + C2 s + C3 i s is reproduced exactly."""
    library = library_at(GRID)
    rng = np.random.default_rng(2)
    for incline, speed in zip(rng.uniform(-5, 5, 20), rng.uniform(0.25, 1.0, 20), strict=True):
        gait = library.gait_at(incline, speed)
        assert gait.method is InterpolationMethod.BILINEAR
        assert_alpha(gait, bilinear_alpha(incline, speed))
        assert gait.step_duration_s == pytest.approx(0.3 + 0.1 * speed, abs=1e-12)


@pytest.mark.parametrize(
    "points",
    [GRID, [(0.0, 0.5), (4.0, 0.3), (2.0, 1.0), (-3.0, 0.8), (1.0, 0.6)]],
    ids=["grid", "scattered"],
)
def test_weights_are_non_negative_and_sum_to_one(points):
    """Wherever the library covers, weights are >= 0, sum to 1 and name distinct sources."""
    library = library_at(points)
    rng = np.random.default_rng(3)
    inclines, speeds = np.array(points).T
    tried = 0
    for incline, speed in zip(
        rng.uniform(inclines.min(), inclines.max(), 50),
        rng.uniform(speeds.min(), speeds.max(), 50),
        strict=True,
    ):
        try:
            gait = library.gait_at(incline, speed)
        except OutsideLibraryRange:
            continue
        tried += 1
        assert np.all(gait.weights >= 0) and gait.weights.sum() == pytest.approx(1, abs=1e-14)
        assert len(set(gait.source_ids)) == len(gait.source_ids) == len(gait.weights)
    assert tried > 20


def test_scattered_library_uses_barycentric_weights_exact_for_affine_alpha():
    """Without a full grid cell, Delaunay barycentric weights reproduce affine alpha."""
    library = library_at([(0.0, 0.5), (4.0, 0.3), (2.0, 1.0), (-3.0, 0.8)], cross=False)
    gait = library.gait_at(1.0, 0.6)
    assert gait.method is InterpolationMethod.BARYCENTRIC and len(gait.source_ids) == 3
    assert_alpha(gait, bilinear_alpha(1.0, 0.6, cross=False))


@pytest.mark.parametrize("axis", ["speed", "incline"])
def test_one_dimensional_library_interpolates_linearly(axis):
    """When all gaits share one incline (or speed), the other is interpolated linearly."""
    values = [0.25, 0.5, 1.0] if axis == "speed" else [-4.0, 0.0, 6.0]
    points = [(2.0, v) if axis == "speed" else (v, 0.5) for v in values]
    library = library_at(points)
    query = (2.0, 0.6) if axis == "speed" else (3.0, 0.5)
    gait = library.gait_at(*query)
    assert gait.method is InterpolationMethod.LINEAR
    t = 0.2 if axis == "speed" else 0.5  # 0.6 between 0.5 and 1.0; 3 between 0 and 6
    np.testing.assert_allclose(gait.weights, [1 - t, t], rtol=0, atol=1e-12)
    assert_alpha(gait, bilinear_alpha(*query))
    with pytest.raises(OutsideLibraryRange):
        library.gait_at(query[0] + 1.0, query[1] + 0.1)  # off the line


def test_outside_the_range_raises_with_the_request_and_the_range():
    """A query beyond the grid raises OutsideLibraryRange carrying the point and the range."""
    library = library_at(GRID)
    with pytest.raises(OutsideLibraryRange) as excinfo:
        library.gait_at(8.0, 0.5)
    error = excinfo.value
    assert (error.incline_deg, error.speed_mps) == (8.0, 0.5)
    assert error.incline_range_deg == (-5.0, 5.0) and error.speed_range_mps == (0.25, 1.0)
    assert "clamp=True" in str(error)


def test_clamp_uses_the_nearest_covered_point_and_records_it():
    """clamp=True moves an outside query to the nearest covered point and says so."""
    library = library_at(GRID)
    gait = library.gait_at(8.0, 0.75, clamp=True)
    assert gait.clamped and (gait.incline_deg, gait.speed_mps) == (5.0, 0.75)
    assert (gait.requested_incline_deg, gait.requested_speed_mps) == (8.0, 0.75)
    assert_alpha(gait, bilinear_alpha(5.0, 0.75))
    corner = library.gait_at(9.0, 2.0, clamp=True)
    assert corner.is_stored and corner.clamped and (corner.incline_deg, corner.speed_mps) == (5, 1)


def test_clamping_measures_distance_with_one_degree_as_a_tenth_of_a_metre_per_second():
    """The nearest point on a slanted hull edge is found in normalised axes (1 deg ~ 0.1 m/s)."""
    library = library_at([(0.0, 0.0), (10.0, 0.0), (0.0, 1.0)], cross=False)
    gait = library.gait_at(10.0, 1.0, clamp=True)
    assert gait.incline_deg == pytest.approx(5.0) and gait.speed_mps == pytest.approx(0.5)
    assert_alpha(gait, bilinear_alpha(5.0, 0.5, cross=False))


def test_single_gait_and_empty_libraries():
    """One gait covers only its point (clamp returns it); an empty library covers nothing."""
    library = library_at([(1.0, 0.5)])
    with pytest.raises(OutsideLibraryRange):
        library.gait_at(1.0, 0.6)
    assert library.gait_at(3.0, 0.9, clamp=True).source_ids == library.gait_ids
    with pytest.raises(OutsideLibraryRange, match="empty"):
        GaitLibrary(MODEL, []).gait_at(0.0, 0.5, clamp=True)


def test_interpolated_samples_have_unit_quaternions_and_increasing_times():
    """Blended samples keep unit base quaternions, even from sign-flipped sources."""
    library = library_at([(0.0, 0.5), (0.0, 1.0)])
    first = library.gait(library.gait_ids[0])
    flipped_domains = []
    for domain in first.domains:
        q = np.array(domain.q)
        q[:, 3:7] *= -1.0  # the same orientations
        flipped_domains.append(dataclasses.replace(domain, q=q))
    twin = dataclasses.replace(first, gait_id="twin", speed_mps=1.0, domains=tuple(flipped_domains))
    gait = GaitLibrary(MODEL, [first, twin]).gait_at(0.0, 0.75)
    for got, want in zip(gait.domains, first.domains, strict=True):
        assert got.has_samples and np.all(np.diff(got.t) > 0)
        np.testing.assert_allclose(np.linalg.norm(got.q[:, 3:7], axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(got.q[:, 3:7], want.q[:, 3:7], atol=1e-12)


def test_samples_are_left_out_when_sources_have_different_sizes():
    """Sources with different sample counts still blend alpha but give no samples."""
    coarse = synthetic_gait(0.0, 0.5, model=MODEL, n_samples=11, alpha=bilinear_alpha(0, 0.5))
    fine = synthetic_gait(0.0, 1.0, model=MODEL, n_samples=21, alpha=bilinear_alpha(0, 1.0))
    gait = GaitLibrary(MODEL, [coarse, fine]).gait_at(0.0, 0.75)
    assert not any(domain.has_samples for domain in gait.domains)
    assert_alpha(gait, bilinear_alpha(0.0, 0.75))


def test_gaits_of_different_structure_refuse_to_blend():
    """Neighbours with different Bezier degrees raise IncompatibleGaitsError naming both."""
    low = synthetic_gait(0.0, 0.5, model=MODEL, degree=4)
    high = synthetic_gait(0.0, 1.0, model=MODEL, degree=5)
    with pytest.raises(IncompatibleGaitsError) as excinfo:
        GaitLibrary(MODEL, [low, high]).gait_at(0.0, 0.75)
    assert excinfo.value.field == "bezier_degree"
    assert set(excinfo.value.gait_ids) == {low.gait_id, high.gait_id}


def test_interpolation_works_on_a_library_read_from_file(tmp_path):
    """gait_at on a library read back from disk gives the same blend as in memory."""
    from gaitlib.library import write_library

    library = library_at(GRID)
    path = write_library(tmp_path / "grid.h5", MODEL, list(library))
    from_file = GaitLibrary.open(path).gait_at(1.0, 0.4)
    in_memory = library.gait_at(1.0, 0.4)
    assert from_file == in_memory
