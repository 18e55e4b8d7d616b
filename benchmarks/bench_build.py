"""Library build throughput: gaits per minute with 1 and 2 Dask workers, and warm vs cold starts.

The build runs ``recipes/grid_5x5.toml`` (5 inclines × 5 speeds at the default mesh, 10
intervals per step) twice, with 1 worker (in-process) and with 2 (a local Dask cluster), each
into a fresh file. Every worker loads the compiled NLPs from the user cache (a first run
compiles them once, before the timed builds). Then the gaits of the first row of the snake order
are solved cold (coarse solve, then the full mesh) and warm (each from its predecessor); the
first gait of the row is cold in both and is left out of the comparison.

Run from the repository root (this takes many minutes)::

    PYTHONPATH=. python benchmarks/bench_build.py            # full: 5 × 5 grid
    PYTHONPATH=. python benchmarks/bench_build.py --reduced  # 2 × 2 grid, 3-gait row

The last line printed is one JSON object; its keys carry the units.
"""

from __future__ import annotations

import os

os.environ.setdefault("GAITLIB_NLP", "compiled")  # what these benchmarks measure (decision 0600)

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FULL_RECIPE = ROOT / "recipes" / "grid_5x5.toml"
REDUCED_RECIPE = """
name = "grid_2x2"
[defaults]
step_duration_s = 0.4
[defaults.solver]
print_level = 0
[grid]
incline_deg = [0.0, 5.0]
speed_mps = [0.2, 0.4]
"""


def build_throughput(recipe: Path, workers: int, out_dir: Path) -> dict[str, float]:
    from gaitlib.generation.build import build_library

    out = out_dir / f"bench_{workers}w.h5"
    report = build_library(recipe, out, workers=workers, log=None, command="bench_build")
    iterations = [o.iterations for o in report.solved]
    return {
        "workers": workers,
        "solved": len(report.solved),
        "failed": len(report.failed),
        "wall_time_s": report.wall_time_s,
        "gaits_per_min": report.gaits_per_minute,
        "mean_iterations": sum(iterations) / max(len(iterations), 1),
        "failures": [f"{o.gait_id}: {o.reason}" for o in report.failed],
    }


def warm_cache(recipe: Path) -> None:
    """Compiles the recipe's NLPs (coarse and fine) into the user cache if they are not there."""
    from dataclasses import replace

    from gaitlib.generation.recipe import load_recipe
    from gaitlib.model.cassie import load_cassie
    from gaitlib.optimization.compiled_nlp import compiled_nlp
    from gaitlib.optimization.problem import build_gait_problem

    spec = load_recipe(recipe).gaits[0].spec
    robot = load_cassie()
    for stage in (replace(spec, nodes=5), spec):
        compiled_nlp(build_gait_problem(stage, robot))


def warm_vs_cold(recipe: Path, n_gaits: int) -> dict[str, float]:
    """Cold and warm solves of the first ``n_gaits`` of the build order, set-up excluded."""
    from gaitlib.generation import GaitTask, OptimizerBackend, order_points, run_gait
    from gaitlib.generation.recipe import load_recipe

    parsed = load_recipe(recipe)
    order = [parsed.gaits[i] for i in order_points([g.point for g in parsed.gaits])][:n_gaits]
    tasks = [GaitTask(g.gait_id, g.spec, parsed.sha256) for g in order]
    factory = OptimizerBackend()  # a cold start: coarse solve, then the full mesh
    first = run_gait(tasks[0], None, factory)  # pays the solver set-up; cold in both runs
    if not first.ok:
        raise SystemExit(f"the first gait failed: {first.reason}")
    cold, warm = [], []
    for task in tasks[1:]:
        cold.append(run_gait(task, None, factory))
    previous = first
    for task in tasks[1:]:
        previous = run_gait(task, previous, factory)
        warm.append(previous)

    def mean(outcomes, attr: str) -> float:
        good = [getattr(o, attr) for o in outcomes if o.ok]
        return sum(good) / len(good) if good else float("nan")

    return {
        "gaits": len(tasks) - 1,
        "cold_ok": sum(o.ok for o in cold),
        "warm_ok": sum(o.ok for o in warm),
        "cold_mean_s": mean(cold, "wall_time_s"),
        "warm_mean_s": mean(warm, "wall_time_s"),
        "cold_mean_iterations": mean(cold, "iterations"),
        "warm_mean_iterations": mean(warm, "iterations"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reduced", action="store_true", help="2 × 2 grid and a 3-gait row")
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_dir = Path(tmp)
        if args.reduced:
            recipe = tmp_dir / "grid_2x2.toml"
            recipe.write_text(REDUCED_RECIPE)
            row = 3
        else:
            recipe, row = FULL_RECIPE, 5
        from gaitlib.generation.recipe import load_recipe

        n_gaits = len(load_recipe(recipe).gaits)
        warm_cache(recipe)
        runs = [build_throughput(recipe, int(w), tmp_dir) for w in args.workers.split(",")]
        t0 = time.perf_counter()
        starts = warm_vs_cold(recipe, row)
        starts_wall = time.perf_counter() - t0

    print(f"build of {recipe.name}: {n_gaits} gaits, nodes = 10, machine: {os.cpu_count()} cores,")
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"{'workers':>7}  {'solved':>6}  {'failed':>6}  {'wall [s]':>9}  {'gaits/min':>9}  "
          f"{'mean iter':>9}")  # fmt: skip
    for r in runs:
        print(
            f"{r['workers']:>7}  {r['solved']:>6}  {r['failed']:>6}  {r['wall_time_s']:>9.1f}  "
            f"{r['gaits_per_min']:>9.2f}  {r['mean_iterations']:>9.1f}"
        )
        for failure in r["failures"]:
            print(f"         FAILED {failure}")
    speedup = starts["cold_mean_s"] / starts["warm_mean_s"]
    print(
        f"\nwarm vs cold over {starts['gaits']} gaits of one row (set-up excluded, "
        f"{starts_wall:.0f} s):"
    )
    print(
        f"  cold: {starts['cold_mean_s']:.1f} s, {starts['cold_mean_iterations']:.0f} iterations "
        f"per gait ({starts['cold_ok']} ok)"
    )
    print(
        f"  warm: {starts['warm_mean_s']:.1f} s, {starts['warm_mean_iterations']:.0f} iterations "
        f"per gait ({starts['warm_ok']} ok); speed-up {speedup:.2f}x"
    )
    summary = {
        "gaits": n_gaits,
        "nodes": 10,
        "loadavg_1min": float(Path("/proc/loadavg").read_text().split()[0])
        if Path("/proc/loadavg").exists()
        else None,
        "cpu_count": os.cpu_count(),
        **{f"gaits_per_min_{r['workers']}_workers": round(r["gaits_per_min"], 3) for r in runs},
        **{f"build_wall_time_{r['workers']}_workers_s": round(r["wall_time_s"], 1) for r in runs},
        **{f"failed_{r['workers']}_workers": r["failed"] for r in runs},
        "cold_mean_solve_s": round(starts["cold_mean_s"], 2),
        "warm_mean_solve_s": round(starts["warm_mean_s"], 2),
        "cold_mean_iterations": round(starts["cold_mean_iterations"], 1),
        "warm_mean_iterations": round(starts["warm_mean_iterations"], 1),
        "warm_start_speedup_x": round(speedup, 2),
    }
    if len(runs) >= 2:
        summary["parallel_speedup_x"] = round(
            runs[-1]["gaits_per_min"] / runs[0]["gaits_per_min"], 2
        )
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
