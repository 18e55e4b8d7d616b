"""Benchmark of the lateral foot placement: direct procedure, lookup table, accuracy, speed.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_foot_placement.py [--samples 2000] [--queries 10000]

On the synthetic gait (:func:`gaitlib.alip.synthetic_gait`, left stance):

1. builds the default table (:class:`gaitlib.alip.TableGridSpec`) and times it;
2. compares table and direct procedure at seeded random states, uniformly over the table's
   domain and near the nominal trajectory;
3. times single queries (median and p99 of individually timed calls) and the direct procedure;
4. reports Euler's error at the procedure's Δt on the predicted end-of-next-step L.

Prints a table and, as the last line, one JSON object with the figures (units in the keys).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import timeit

import numpy as np

from gaitlib.alip import (
    TABLE_ACCURACY_M,
    FootPlacementConfig,
    LateralFootPlacement,
    TableGridSpec,
    build_placement_table,
    synthetic_gait,
)


def accuracy(table, placement, states) -> np.ndarray:
    """|table − direct| [m] at the given (t_left, θ, L) states."""
    return np.array(
        [abs(table.query(*state) - placement.solve(*state).y_des_m) for state in states]
    )


def uniform_states(table, count, rng):
    """States uniform over the table's domain."""
    return [
        (
            rng.uniform(table.t_left_grid_s[0], table.t_left_grid_s[-1]),
            rng.uniform(table.theta_grid_rad[0], table.theta_grid_rad[-1]),
            rng.uniform(table.L_grid[0], table.L_grid[-1]),
        )
        for _ in range(count)
    ]


def near_nominal_states(nominal, count, rng):
    """States near the nominal trajectory: δθ ~ N(0, 0.01 rad), δL ~ N(0, 1 kg·m²/s)."""
    states = []
    for _ in range(count):
        s = rng.uniform(0.0, 1.0)
        theta, L, *_ = nominal.at(s)
        t_left = (1.0 - s) * nominal.step_duration_s
        states.append((t_left, theta + rng.normal(scale=0.01), L + rng.normal(scale=1.0)))
    return states


def time_queries(table, count, rng) -> np.ndarray:
    """Individually timed queries [µs] (includes ~0.05 µs of timer overhead)."""
    states = uniform_states(table, count, rng)
    clock = time.perf_counter_ns
    query = table.query
    times = np.empty(count)
    for index, (t_left, theta, L) in enumerate(states):
        start = clock()
        query(t_left, theta, L)
        times[index] = clock() - start
    return times / 1e3


def euler_prediction_error(placement, states) -> float:
    """Largest |L_end(Euler, Δt) − L_end(Euler, Δt/20)| at the nominal foothold [kg·m²/s]."""
    fine = LateralFootPlacement(
        placement.nominal, FootPlacementConfig(dt_s=placement.config.dt_s / 20)
    )
    worst = 0.0
    for t_left, theta, L in states:
        coarse_L = placement.predict(t_left, theta, L, placement.nominal_foot_m)[1]
        fine_L = fine.predict(t_left, theta, L, placement.nominal_foot_m)[1]
        worst = max(worst, abs(coarse_L - fine_L))
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2000, help="states for accuracy")
    parser.add_argument("--queries", type=int, default=10_000, help="timed table queries")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    nominal = synthetic_gait().lateral
    placement = LateralFootPlacement(nominal)
    grid = TableGridSpec()

    start = time.perf_counter()
    table = build_placement_table(placement, grid)
    build_s = time.perf_counter() - start

    uniform = accuracy(table, placement, uniform_states(table, args.samples, rng))
    near = accuracy(table, placement, near_nominal_states(nominal, args.samples, rng))
    query_us = time_queries(table, args.queries, rng)
    timeit_us = min(timeit.repeat(lambda: table.query(0.2, -0.13, 1.0), number=10_000, repeat=5))
    timeit_us *= 1e6 / 10_000
    direct_us = min(timeit.repeat(lambda: placement.solve(0.2, -0.13, 1.0), number=50, repeat=5))
    direct_us *= 1e6 / 50
    euler_L = euler_prediction_error(placement, near_nominal_states(nominal, 50, rng))

    print(
        "Lateral foot placement, synthetic gait (left stance), Euler Δt = "
        f"{placement.config.dt_s * 1e3:g} ms"
    )
    print(
        f"table grid {grid.n_time}×{grid.n_theta}×{grid.n_L} "
        f"(t_left 0–{nominal.step_duration_s} s, θ {table.theta_grid_rad[0]:.3f}–"
        f"{table.theta_grid_rad[-1]:.3f} rad, L {table.L_grid[0]:.1f}–{table.L_grid[-1]:.1f}), "
        f"built in {build_s:.2f} s"
    )
    print(f"{'quantity':<48}{'median':>10}{'p99':>10}{'max':>10}")
    rows = (
        ("|table − direct|, uniform over domain [mm]", uniform * 1e3),
        ("|table − direct|, near nominal [mm]", near * 1e3),
        ("query time, individually timed [µs]", query_us),
    )
    for label, values in rows:
        print(
            f"{label:<48}{np.median(values):>10.3f}{np.percentile(values, 99):>10.3f}"
            f"{values.max():>10.3f}"
        )
    print(f"{'query time, timeit loop [µs]':<48}{timeit_us:>10.3f}")
    print(f"{'direct procedure per state [µs]':<48}{direct_us:>10.1f}")
    print(f"{'Euler error on predicted L_end [kg·m²/s]':<48}{euler_L:>30.2e}")
    print(
        f"documented bound TABLE_ACCURACY_M = {TABLE_ACCURACY_M * 1e3:g} mm: "
        f"{'holds' if uniform.max() <= TABLE_ACCURACY_M else 'VIOLATED'}"
    )
    figures = {
        "table_build_s": round(build_s, 3),
        "table_error_max_mm": round(float(uniform.max()) * 1e3, 3),
        "table_error_p99_mm": round(float(np.percentile(uniform, 99)) * 1e3, 3),
        "table_error_near_nominal_max_mm": round(float(near.max()) * 1e3, 4),
        "table_accuracy_bound_mm": TABLE_ACCURACY_M * 1e3,
        "query_median_us": round(float(np.median(query_us)), 3),
        "query_p99_us": round(float(np.percentile(query_us, 99)), 3),
        "query_timeit_us": round(timeit_us, 3),
        "direct_procedure_us": round(direct_us, 1),
        "euler_L_end_error_kgm2ps": float(f"{euler_L:.3g}"),
    }
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
