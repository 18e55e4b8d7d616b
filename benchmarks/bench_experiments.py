"""Monte Carlo throughput: simulated seconds per wall second of a whole `experiments` run.

Runs three paper rows, cut to ``--duration`` seconds (default 6 s) in a scratch scenario folder,
at ``--seeds`` (default 2) with 1 worker (in process) and then 2 workers (a local Dask cluster),
each into a fresh results folder (nothing resumed), and reports the simulated seconds of all the
runs divided by the wall time of the whole call (set-up, controller builds, Dask start-up and
writing included). Run it with the machine otherwise idle; the load average is printed.

    PYTHONPATH=. python benchmarks/bench_experiments.py [--duration 6] [--seeds 2]

The last line is one JSON object, units in the keys.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import tempfile
import time
from pathlib import Path

from gaitlib.resources import Kind, resolve
from gaitlib.sim.experiments import default_scenario_dir, run_experiments

ROWS = ("paper/walkway_0.5mps", "paper/walkway_0.8mps", "paper/treadmill_flat_2.2mps")


def _short_scenarios(folder: Path, duration_s: float) -> None:
    for row in ROWS:
        text = (default_scenario_dir() / f"{row}.toml").read_text(encoding="utf-8")
        text = re.sub(r"(?m)^duration_s = .*$", f"duration_s = {duration_s}", text)
        (folder / row).parent.mkdir(parents=True, exist_ok=True)
        (folder / f"{row}.toml").write_text(text, encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=6.0, help="simulated s per run")
    parser.add_argument("--seeds", type=int, default=2, help="runs per row")
    args = parser.parse_args()
    library = resolve(Kind.LIBRARIES, "walking")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        scenarios = Path(tmp) / "scenarios"
        _short_scenarios(scenarios, args.duration)
        print(f"load average before: {os.getloadavg()[0]:.2f}")
        head = ("workers", "runs", "simulated [s]", "wall [s]", "sim s / wall s")
        print("{:>8} {:>5} {:>14} {:>9} {:>15}".format(*head))
        for workers in (1, 2):
            out = Path(tmp) / f"out_{workers}"
            started = time.perf_counter()
            rows = run_experiments(
                out,
                library,
                names=ROWS,
                scenario_dir=scenarios,
                seeds=args.seeds,
                workers=workers,
                log=lambda _: None,
            )
            wall = time.perf_counter() - started
            runs = json.loads((out / "runs.json").read_text()) if args.seeds > 1 else []
            simulated = sum(r["simulated_s"] for r in runs) or sum(r.simulated_s for r in rows)
            results[workers] = simulated / wall
            rate = results[workers]
            print(f"{workers:>8} {len(runs):>5} {simulated:>14.1f} {wall:>9.1f} {rate:>15.3f}")
        print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(
        json.dumps(
            {
                "sim_s_per_wall_s_1_workers": round(results[1], 4),
                "sim_s_per_wall_s_2_workers": round(results[2], 4),
                "speedup_2_over_1_workers": round(results[2] / results[1], 3),
                "load_average_1min": round(os.getloadavg()[0], 2),
            }
        )
    )


if __name__ == "__main__":
    main()
