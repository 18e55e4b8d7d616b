"""Wall time of one walking-controller tick over a simulated walk, and the real-time factor.

Runs the MuJoCo Cassie on flat ground with ``WalkingController`` (gaitlib.control) for a few
simulated seconds (or until it falls), times every ``step`` call with ``time.perf_counter`` and
reports the median and p99 tick time, split into launch (double-support weight shift) and
walking ticks, plus the real-time factor of simulation + control. The paper's budget is the
robot's 2 kHz loop: 500 µs per tick for everything.

Usage::

    python benchmarks/bench_controller.py [LIBRARY.h5] [--seconds 4]

The library defaults to the first ``library/*.h5`` of the repository. The last line printed is
one JSON object (units in the keys).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from gaitlib.control.walking import WalkingController
from gaitlib.sim.runner import run_scenario
from gaitlib.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

SCENARIO = """
schema_version = 1
name = "bench-controller-flat"
description = "flat ground, command at the gait speed"
duration_s = {seconds}
[robot]
start_x_m = 0.0
speed_profile = [[0, {speed}]]
[[surfaces]]
name = "ground"
kind = "ground"
start_x_m = -5.0
length_m = 40.0
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("library", nargs="?", type=Path, default=None)
    parser.add_argument("--seconds", type=float, default=4.0)
    args = parser.parse_args()
    library = args.library
    if library is None:
        files = sorted((ROOT / "library").glob("*.h5"))
        if not files:
            raise SystemExit("no library given and none in library/; pass a library file")
        library = files[0]

    t0 = time.perf_counter()
    controller = WalkingController(library)
    load_s = time.perf_counter() - t0
    speed = next(iter(controller.gaits.values())).speed_mps
    launch, walking = [], []
    step = controller.step

    def timed(state, t):
        start = time.perf_counter()
        torques = step(state, t)
        elapsed = time.perf_counter() - start
        (launch if controller.status.mpc_status == "launch" else walking).append(elapsed)
        return torques

    controller.step = timed
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "flat.toml"
        path.write_text(SCENARIO.format(seconds=args.seconds, speed=speed), encoding="utf-8")
        metrics = run_scenario(load_scenario(path), controller, Path(tmp) / "out", plots=False)

    def stats(samples: list[float]) -> tuple[float, float]:
        if not samples:
            return float("nan"), float("nan")
        us = np.array(samples) * 1e6
        return float(np.median(us)), float(np.percentile(us, 99))

    launch_med, launch_p99 = stats(launch)
    walk_med, walk_p99 = stats(walking)
    all_med, all_p99 = stats(launch + walking)
    print(f"library: {library}  (controller built in {load_s:.2f} s)")
    print(
        f"simulated {metrics['simulated_s']:.2f} s of {args.seconds:.2f} s; "
        f"fell: {metrics['fell']} {metrics['fall_reason'] or ''}; "
        f"steps: {controller.status.steps}; fallbacks: {controller.status.fallbacks}"
    )
    print()
    print(f"{'ticks':<22}{'count':>8}{'median [µs]':>14}{'p99 [µs]':>12}")
    for name, samples, med, p99 in (
        ("launch (double sup.)", launch, launch_med, launch_p99),
        ("walking", walking, walk_med, walk_p99),
        ("all", launch + walking, all_med, all_p99),
    ):
        print(f"{name:<22}{len(samples):>8}{med:>14.1f}{p99:>12.1f}")
    print(f"\nreal-time factor (simulation + control): {metrics['real_time_factor']:.2f}")
    print("budget: 500 µs per tick (2 kHz), aim 200 µs")
    print(
        json.dumps(
            {
                "library": str(library),
                "simulated_s": metrics["simulated_s"],
                "fell": metrics["fell"],
                "ticks": len(launch) + len(walking),
                "tick_median_us": all_med,
                "tick_p99_us": all_p99,
                "walking_tick_median_us": walk_med,
                "walking_tick_p99_us": walk_p99,
                "launch_tick_median_us": launch_med,
                "real_time_factor": metrics["real_time_factor"],
                "controller_build_s": load_s,
            }
        )
    )


if __name__ == "__main__":
    main()
