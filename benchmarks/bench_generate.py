"""Benchmark: wall time and iterations of gait generation at the default resolution.

Runs a cold solve at (0°, 0.5 m/s) and (20°, 0.5 m/s) with ``optimize_gait`` (coarse mesh
first, then 10 intervals per step), and a warm start of 8° from 4° on one built problem
(``retarget``, so the warm solve pays no solver set-up). Prints a table and, as its last line,
one JSON object of the figures.

    python benchmarks/bench_generate.py
"""

from __future__ import annotations

import json
import os
import platform
import time

from gaitlib.optimization.problem import build_gait_problem
from gaitlib.optimization.solve import optimize_gait, solve
from gaitlib.optimization.spec import GaitSpec, SolverOptions

QUIET = SolverOptions(print_level=0)


def _cold(incline_deg: float) -> dict[str, float]:
    t0 = time.perf_counter()
    solution = optimize_gait(GaitSpec(incline_deg=incline_deg, speed_mps=0.5, solver=QUIET))
    wall = time.perf_counter() - t0
    report = solution.verify()
    return {
        "wall_s": wall,
        "iterations_fine": solution.stats.iterations,
        "setup_fine_s": solution.stats.setup_time_s,
        "verified": report.passed,
        "peak_ankle_Nm": solution.peak_stance_ankle_torque_Nm,
    }


def _warm() -> dict[str, float]:
    problem = build_gait_problem(GaitSpec(incline_deg=4.0, speed_mps=0.5, solver=QUIET))
    t0 = time.perf_counter()
    four = optimize_gait(GaitSpec(incline_deg=4.0, speed_mps=0.5, solver=QUIET))
    solve(problem, warm_start=four)  # sets up this problem's solver once
    setup_and_first = time.perf_counter() - t0
    problem.retarget(8.0, 0.5)
    t0 = time.perf_counter()
    eight = solve(problem, warm_start=four)
    wall = time.perf_counter() - t0
    return {
        "wall_s": wall,
        "iterations": eight.stats.iterations,
        "verified": eight.verify().passed,
        "preparation_s": setup_and_first,
    }


def main() -> None:
    cold0, cold20, warm = _cold(0.0), _cold(20.0), _warm()
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    print(f"gait generation at 10 intervals per step ({machine})")
    print(f"{'case':<28}{'wall [s]':>10}{'iterations':>12}{'verified':>10}")
    rows = [
        ("cold 0 deg, 0.5 m/s", cold0["wall_s"], cold0["iterations_fine"], cold0["verified"]),
        ("cold 20 deg, 0.5 m/s", cold20["wall_s"], cold20["iterations_fine"], cold20["verified"]),
        ("warm 8 deg from 4 deg", warm["wall_s"], warm["iterations"], warm["verified"]),
    ]
    for name, wall, iterations, verified in rows:
        print(f"{name:<28}{wall:>10.1f}{iterations:>12}{verified!s:>10}")
    print("(cold = coarse 5-interval solve + refinement, set-up included; fine-solve iterations)")
    figures = {
        "cold_0deg_wall_s": round(cold0["wall_s"], 2),
        "cold_0deg_fine_iterations": cold0["iterations_fine"],
        "cold_20deg_wall_s": round(cold20["wall_s"], 2),
        "cold_20deg_fine_iterations": cold20["iterations_fine"],
        "warm_8deg_from_4deg_wall_s": round(warm["wall_s"], 2),
        "warm_8deg_from_4deg_iterations": warm["iterations"],
        "all_verified": bool(cold0["verified"] and cold20["verified"] and warm["verified"]),
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
