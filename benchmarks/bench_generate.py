"""Benchmark: the costs of gait generation at the default mesh (10 intervals per step), apart.

* ``setup_compile_s``: the first-ever run, in a fresh process with an empty cache: one cold gait
  whose solves generate and compile the NLPs of both stages (coarse 5 and fine 10 intervals).
* ``cold_cached_wall_s``: a fresh process with a warm cache (imports, model, problem build,
  library load, coarse and fine solves), at 8°, 0.5 m/s; ``peak_rss_mb`` is its peak resident
  memory, CPU time alongside since the machine is shared.
* ``cold_0deg_wall_s``, ``cold_20deg_wall_s``: ``optimize_gait`` in this process (cache warm).
* ``warm_8deg_from_4deg_wall_s``: 8° solved from the 4° solution on one built problem
  (``retarget``).

Prints a table and, as its last line, one JSON object of the figures (units in the keys).

    python benchmarks/bench_generate.py [--skip-compile]
"""

from __future__ import annotations

import os

os.environ.setdefault("GAITLIB_NLP", "compiled")  # what these benchmarks measure (decision 0600)

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_CHILD = """
import json, resource, sys, time
t0 = time.perf_counter()
from gaitlib.optimization.solve import optimize_gait
from gaitlib.optimization.spec import GaitSpec, SolverOptions
s = optimize_gait(GaitSpec(incline_deg={incline}, speed_mps={speed},
                           solver=SolverOptions(print_level=0)))
ok = s.verify().passed
print(json.dumps({{"wall_s": time.perf_counter() - t0, "verified": ok,
    "fine_iterations": s.stats.iterations,
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "cpu_s": time.process_time()}}))
"""


def _fresh_process(incline_deg: float, speed_mps: float, cache: str | None = None) -> dict:
    """One cold gait in a new Python process; wall time includes the interpreter start."""
    env = dict(os.environ)
    if cache is not None:
        env["GAITLIB_CACHE_DIR"] = cache
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _CHILD.format(incline=incline_deg, speed=speed_mps)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    figures = json.loads(out.stdout.strip().splitlines()[-1])
    figures["process_wall_s"] = wall
    figures["children_cpu_s"] = (after.ru_utime + after.ru_stime) - (
        before.ru_utime + before.ru_stime
    )  # the compiler included
    return figures


def _cold(incline_deg: float) -> dict[str, float]:
    from gaitlib.optimization.solve import optimize_gait
    from gaitlib.optimization.spec import GaitSpec, SolverOptions

    t0 = time.perf_counter()
    spec = GaitSpec(incline_deg=incline_deg, speed_mps=0.5, solver=SolverOptions(print_level=0))
    solution = optimize_gait(spec)
    return {
        "wall_s": time.perf_counter() - t0,
        "iterations_fine": solution.stats.iterations,
        "verified": solution.verify().passed,
    }


def _warm() -> dict[str, float]:
    from gaitlib.optimization.problem import build_gait_problem
    from gaitlib.optimization.solve import optimize_gait, solve
    from gaitlib.optimization.spec import GaitSpec, SolverOptions

    quiet = SolverOptions(print_level=0)
    problem = build_gait_problem(GaitSpec(incline_deg=4.0, speed_mps=0.5, solver=quiet))
    four = optimize_gait(GaitSpec(incline_deg=4.0, speed_mps=0.5, solver=quiet))
    solve(problem, warm_start=four)  # loads this problem's solver once
    problem.retarget(8.0, 0.5)
    t0 = time.perf_counter()
    eight = solve(problem, warm_start=four)
    return {
        "wall_s": time.perf_counter() - t0,
        "iterations": eight.stats.iterations,
        "verified": eight.verify().passed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skip-compile", action="store_true", help="do not time the first-ever compile"
    )
    args = parser.parse_args()
    compile_run = None
    if not args.skip_compile:
        with tempfile.TemporaryDirectory() as empty_cache:
            compile_run = _fresh_process(8.0, 0.5, cache=empty_cache)
    _fresh_process(8.0, 0.5)  # make sure the user cache is warm
    cached = _fresh_process(8.0, 0.5)
    cold0, cold20, warm = _cold(0.0), _cold(20.0), _warm()
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    loadavg = Path("/proc/loadavg")
    load = loadavg.read_text().split()[:3] if loadavg.exists() else []
    print(f"gait generation at 10 intervals per step ({machine}; load {' '.join(load)})")
    print(f"{'case':<36}{'wall [s]':>10}{'CPU [s]':>10}{'fine iter':>10}{'verified':>10}")
    rows = []
    if compile_run:
        rows.append(("first ever (empty cache), 8 deg", compile_run, "children_cpu_s"))
    rows.append(("fresh process, warm cache, 8 deg", cached, "cpu_s"))
    for name, run, cpu in rows:
        print(
            f"{name:<36}{run['process_wall_s']:>10.1f}{run[cpu]:>10.1f}"
            f"{run['fine_iterations']:>10}{run['verified']!s:>10}"
        )
    for name, run, iterations in [
        ("cold 0 deg, 0.5 m/s (in process)", cold0, cold0["iterations_fine"]),
        ("cold 20 deg, 0.5 m/s (in process)", cold20, cold20["iterations_fine"]),
        ("warm 8 deg from 4 deg", warm, warm["iterations"]),
    ]:
        print(f"{name:<36}{run['wall_s']:>10.1f}{'':>10}{iterations:>10}{run['verified']!s:>10}")
    print(f"peak resident memory of the fresh process: {cached['peak_rss_mb']:.0f} MB")
    figures = {
        "setup_compile_s": round(compile_run["process_wall_s"], 1) if compile_run else None,
        "setup_compile_cpu_s": round(compile_run["children_cpu_s"], 1) if compile_run else None,
        "cold_cached_wall_s": round(cached["process_wall_s"], 2),
        "cold_cached_cpu_s": round(cached["cpu_s"], 2),
        "peak_rss_mb": round(cached["peak_rss_mb"]),
        "cold_0deg_wall_s": round(cold0["wall_s"], 2),
        "cold_0deg_fine_iterations": cold0["iterations_fine"],
        "cold_20deg_wall_s": round(cold20["wall_s"], 2),
        "cold_20deg_fine_iterations": cold20["iterations_fine"],
        "warm_8deg_from_4deg_wall_s": round(warm["wall_s"], 2),
        "warm_8deg_from_4deg_iterations": warm["iterations"],
        "all_verified": bool(
            cached["verified"] and cold0["verified"] and cold20["verified"] and warm["verified"]
        ),
        "loadavg_1min": float(load[0]) if load else None,
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
