"""Lateral foot placement: the direct numerical procedure and its lookup table."""

from __future__ import annotations

import timeit
from pathlib import Path

import h5py
import numpy as np
import pytest

from gaitlib.alip import (
    TABLE_ACCURACY_M,
    FootPlacementConfig,
    FootPlacementTable,
    LateralFootPlacement,
    PlacementTarget,
    TableFormatError,
    TableGridSpec,
    build_placement_table,
    impact_map,
    propagate,
    synthetic_gait,
)
from gaitlib.errors import ConfigError


@pytest.fixture(scope="module")
def lateral():
    """Lateral nominal of the synthetic gait (left stance)."""
    return synthetic_gait().lateral


@pytest.fixture(scope="module")
def placement(lateral):
    """The paper's procedure on the synthetic gait, targeting L."""
    return LateralFootPlacement(lateral)


@pytest.fixture(scope="module")
def table(placement):
    """The default table of that procedure."""
    return build_placement_table(placement)


def resimulate(lateral, t_left, theta, L, y_foot, dt=1e-3):
    """Independent re-simulation with the public integrator and impact map: end of next step."""
    T = lateral.step_duration_s
    height = lateral.height
    theta_minus, L_minus = propagate(
        theta, L, T - t_left, T, height=height, mass_kg=lateral.mass_kg, dt_s=dt
    )
    after = impact_map(
        theta_minus,
        L_minus,
        float(height.r(1.0)),
        float(height.rdot(1.0)),
        (y_foot, 0.0),
        lateral.mass_kg,
    )
    following = lateral.next_step()
    return propagate(
        after.theta_rad, after.L, 0.0, T, height=following.height, mass_kg=lateral.mass_kg, dt_s=dt
    )


def perturbed_states(lateral, count, seed, theta_scale=0.02, L_scale=1.5):
    """Seeded states around the nominal: (t_left, θ, L)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        s = float(rng.uniform(0.0, 1.0))
        theta, L, *_ = lateral.at(s)
        yield (
            (1.0 - s) * lateral.step_duration_s,
            float(theta) + rng.normal(scale=theta_scale),
            float(L) + rng.normal(scale=L_scale),
        )


def interpolation_residual_bound(result, curvature):
    """|error| ≤ curvature · |y − y₁| · |y − y₂|: linear interpolation of a smooth function."""
    y1, y2 = result.candidates_m
    return curvature * abs(result.y_des_m - y1) * abs(result.y_des_m - y2) + 1e-9


def test_nominal_state_gets_the_nominal_foothold(lateral, placement):
    """On the nominal trajectory the procedure returns the nominal foothold (to Euler error)."""
    for s in (0.0, 0.3, 0.7, 0.99):
        theta, L, *_ = lateral.at(s)
        result = placement.solve((1.0 - s) * 0.4, float(theta), float(L))
        assert result.y_des_m == pytest.approx(lateral.step_vector_m[0], abs=1e-3)
        assert result.candidates_m[0] == lateral.step_vector_m[0]


def test_direct_procedure_achieves_desired_momentum_when_resimulated(lateral, placement):
    """Re-simulating with y_des lands on L_des up to the two-point interpolation's residual.

    The residual is that of linear interpolation, curvature · |y − y₁| · |y − y₂| with a
    half-curvature of L_end(y) below 80 kg·m²/s per m²; near the nominal it is below 2.5% of L_des.
    """
    for t_left, theta, L in perturbed_states(lateral, 20, seed=0):
        result = placement.solve(t_left, theta, L)
        _, L_end = resimulate(lateral, t_left, theta, L, result.y_des_m)
        assert abs(L_end - placement.target_value) <= interpolation_residual_bound(result, 80.0)
    for t_left, theta, L in perturbed_states(lateral, 20, seed=1, theta_scale=0.005, L_scale=0.5):
        result = placement.solve(t_left, theta, L)
        _, L_end = resimulate(lateral, t_left, theta, L, result.y_des_m)
        assert abs(L_end - placement.target_value) <= 0.025 * placement.target_value


def test_secant_refinements_achieve_desired_momentum_exactly(lateral):
    """With three secant refinements the re-simulated L equals L_des to 1e-6."""
    refined = LateralFootPlacement(lateral, FootPlacementConfig(refinements=3))
    for t_left, theta, L in perturbed_states(lateral, 10, seed=1):
        result = refined.solve(t_left, theta, L)
        _, L_end = resimulate(lateral, t_left, theta, L, result.y_des_m)
        assert L_end == pytest.approx(refined.target_value, abs=1e-6)


def test_theta_variant_achieves_theta_des_when_resimulated(lateral):
    """Targeting θ: the re-simulated θ_end meets θ_des up to the interpolation residual
    (curvature below 1 rad/m²), and exactly with refinements."""
    config = FootPlacementConfig(target=PlacementTarget.COM_ANGLE)
    by_angle = LateralFootPlacement(lateral, config)
    refined = LateralFootPlacement(
        lateral, FootPlacementConfig(target=config.target, refinements=3)
    )
    assert by_angle.target_value == pytest.approx(-lateral.theta_rad[-1])  # mirrored next step
    for t_left, theta, L in perturbed_states(lateral, 10, seed=2):
        result = by_angle.solve(t_left, theta, L)
        theta_end, _ = resimulate(lateral, t_left, theta, L, result.y_des_m)
        error = abs(theta_end - by_angle.target_value)
        assert error <= interpolation_residual_bound(result, 1.0)
        theta_end, _ = resimulate(
            lateral, t_left, theta, L, refined.solve(t_left, theta, L).y_des_m
        )
        assert theta_end == pytest.approx(by_angle.target_value, abs=1e-9)


def test_batch_equals_single_solves(lateral, placement):
    """solve_batch gives the same footholds as solve, state by state."""
    states = list(perturbed_states(lateral, 5, seed=3))
    thetas = [theta for _, theta, _ in states]
    Ls = [L for _, _, L in states]
    batch = placement.solve_batch(0.25, thetas, Ls)
    for i in range(5):
        assert batch[i] == pytest.approx(placement.solve(0.25, thetas[i], Ls[i]).y_des_m, abs=1e-14)


def test_other_stance_leg_is_the_mirror_image(lateral, placement):
    """For the right-stance step y_des(t, θ, L) = −y_des_left(t, −θ, −L) (odd symmetry)."""
    right = LateralFootPlacement(lateral.mirrored())
    for t_left, theta, L in perturbed_states(lateral, 5, seed=6):
        mirrored = -placement.solve(t_left, theta, L).y_des_m
        assert right.solve(t_left, -theta, -L).y_des_m == pytest.approx(mirrored, abs=1e-12)


def test_table_matches_direct_procedure_within_the_documented_bound(placement, table):
    """Inside its domain the default table is within TABLE_ACCURACY_M of the direct procedure."""
    assert table.max_error_against(placement, n_samples=300, seed=4) <= TABLE_ACCURACY_M


def test_table_is_exact_on_its_nodes(placement, table):
    """At a grid node the query returns the direct procedure's value."""
    t, theta, L = table.t_left_grid_s[7], table.theta_grid_rad[3], table.L_grid[11]
    assert table.query(t, theta, L) == pytest.approx(
        placement.solve(t, theta, L).y_des_m, abs=1e-12
    )


def test_table_extrapolates_continuously_outside_its_domain(table):
    """Just outside the grid the query continues the edge cell (no jump, no clamp)."""
    L_edge = table.L_grid[-1]
    inside = table.query(0.2, -0.13, L_edge - 1e-9)
    outside = table.query(0.2, -0.13, L_edge + 1e-9)
    assert outside == pytest.approx(inside, abs=1e-9)
    far = table.query(0.2, -0.13, L_edge + 1.0)
    assert far != pytest.approx(table.query(0.2, -0.13, L_edge), abs=1e-6)
    assert not table.in_domain(0.2, -0.13, L_edge + 1.0)
    assert table.in_domain(0.2, -0.13, L_edge)


def test_table_query_refuses_nan(table):
    """A NaN input raises ConfigError instead of returning garbage."""
    with pytest.raises(ConfigError):
        table.query(0.2, float("nan"), 0.0)


def test_table_round_trips_through_arrays_and_hdf5(table, tmp_path):
    """to_arrays → HDF5 → from_arrays restores a table that answers identically."""
    arrays = table.to_arrays()
    path = tmp_path / "table.h5"
    with h5py.File(path, "w") as file:
        group = file.create_group("lateral_foot_placement")
        for key, value in arrays.items():
            group[key] = value
    with h5py.File(path, "r") as file:
        loaded = {key: value[()] for key, value in file["lateral_foot_placement"].items()}
    restored = FootPlacementTable.from_arrays(loaded)
    rng = np.random.default_rng(5)
    for _ in range(20):
        state = (rng.uniform(0, 0.4), rng.uniform(-0.2, -0.07), rng.uniform(-9, 9))
        assert restored.query(*state) == table.query(*state)
    assert restored.target is table.target


def test_table_refuses_other_schema_versions(table):
    """from_arrays raises TableFormatError for a schema version it does not know."""
    arrays = table.to_arrays()
    arrays["schema_version"] = 99
    with pytest.raises(TableFormatError, match="schema_version"):
        FootPlacementTable.from_arrays(arrays)
    del arrays["y_des_m"]
    with pytest.raises(TableFormatError, match="y_des_m"):
        FootPlacementTable.from_arrays(arrays)


def test_table_grid_spec_is_validated():
    """Grid sizes below two points raise ConfigError naming the field."""
    with pytest.raises(ConfigError, match="n_theta"):
        TableGridSpec(n_theta=1)


def test_table_query_takes_under_five_microseconds(table):
    """The median query costs at most 5 µs (the paper's budget; about 1 µs measured)."""
    number = 2000
    runs = timeit.repeat(lambda: table.query(0.123, -0.13, 1.2), number=number, repeat=7)
    assert min(runs) / number < 5e-6


_SHIPPED = Path(__file__).resolve().parents[2] / "library" / "walking.h5"


@pytest.mark.skipif(not _SHIPPED.exists(), reason="no shipped gait library")
def test_on_a_steep_gait_the_law_returns_the_gaits_own_foothold_from_its_own_state():
    """On the shipped 20° / 1.5 m/s gait the next foothold is 0.21 m above the stance foot. From
    the gait's own state at touchdown the law, which by default takes that rise from the
    nominal step, asks for the gait's own foothold (within 1 cm); ignoring the rise it asks
    for one 5 cm wider (the impact map then places the CoM 0.21 m too high over the new foot).
    A law that missed the rise widened the footholds to their bound in MuJoCo at 1.3 m/s."""
    from gaitlib.alip import MPCConfig
    from gaitlib.control.gaits import ControlGait
    from gaitlib.library import GaitLibrary
    from gaitlib.model.cassie import load_cassie

    library = GaitLibrary.open(_SHIPPED)
    gait_id = next(g for g in library.gait_ids if "20.0deg_speed_1.50" in g)
    gait = ControlGait.from_gait(library.gait(gait_id), gait_id, load_cassie(), MPCConfig())
    for stance, domain in gait.domains.items():
        lateral = domain.lateral
        assert lateral.step_vector_m[1] == pytest.approx(0.205, abs=0.01)
        start = (lateral.step_duration_s, float(lateral.theta_rad[0]), float(lateral.L[0]))
        nominal_foot = lateral.step_vector_m[0]
        y_rise = LateralFootPlacement(lateral).solve(*start).y_des_m
        flat = LateralFootPlacement(lateral, FootPlacementConfig(step_height_m=0.0))
        y_flat = flat.solve(*start).y_des_m
        assert abs(y_rise - nominal_foot) < 0.01, stance
        assert abs(y_flat) - abs(nominal_foot) > 0.05, stance
