"""Per-call cost of the output dynamics: NumPy/Pinocchio against the compiled kernels.

Times ``evaluate(q, v, stance, dynamics=True)`` and the damped ``solve_inputs`` of
:class:`gaitlib.control.output_dynamics.OutputDynamics` and of
:class:`gaitlib.control.compiled.CompiledOutputDynamics`, and the launch's double-support
``evaluate`` (a quarter as many calls), at random states near the standing pose, plus the
cold build (CasADi graphs, C generation, ``cc``) into an empty cache folder and the warm-cache
load. Each call is timed in wall time (``perf_counter``) and in thread CPU time
(``thread_time``): on a shared machine the wall p99 is the scheduler's, the CPU time the code's.

Usage::

    python benchmarks/bench_kernel.py [--calls 2000] [--opt -O1] [--cache DIR]

Without ``--cache`` the build goes to a fresh temporary folder (a cold build, ~1 min). The last
line printed is one JSON object (units in the keys).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from gaitlib.control.compiled import OPT_LEVEL, CompiledOutputDynamics
from gaitlib.control.compiled_double_support import CompiledDoubleSupportDynamics
from gaitlib.control.double_support import DoubleSupportDynamics
from gaitlib.control.output_dynamics import OutputDynamics
from gaitlib.model.cassie import load_cassie, standing_configuration


def _time(call, arguments) -> dict[str, float]:
    """Median and p99 of wall and CPU time per call [µs]."""
    wall, cpu = [], []
    for args in arguments:
        t0, c0 = time.perf_counter(), time.thread_time()
        call(*args)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    wall_us, cpu_us = np.array(wall) * 1e6, np.array(cpu) * 1e6
    return {
        "median_us": float(np.median(wall_us)),
        "p99_us": float(np.percentile(wall_us, 99)),
        "cpu_median_us": float(np.median(cpu_us)),
        "cpu_p99_us": float(np.percentile(cpu_us, 99)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--opt", default=OPT_LEVEL, help="compiler optimization flag")
    parser.add_argument("--cache", type=Path, default=None, help="cache folder (default: new)")
    args = parser.parse_args()

    robot = load_cassie()
    with tempfile.TemporaryDirectory(prefix="gaitlib-bench-kernel-") as scratch:
        folder = args.cache if args.cache is not None else Path(scratch)
        t0 = time.perf_counter()
        CompiledOutputDynamics.load(robot, folder, args.opt)
        build_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        compiled = CompiledOutputDynamics.load(robot, folder, args.opt)
        load_s = time.perf_counter() - t0

        numpy_path = OutputDynamics(robot)
        rng = np.random.default_rng(0)
        q0 = robot.to_pinocchio_q(standing_configuration(robot))
        states = []
        for k in range(args.calls):
            q = q0.copy()
            q[7:] += 0.05 * rng.standard_normal(14)
            q[3:7] += 0.05 * rng.standard_normal(4)
            q[3:7] /= np.linalg.norm(q[3:7])
            states.append((q, 0.3 * rng.standard_normal(20), ("left", "right")[k % 2]))
        toes = {s: list(robot.actuator_names).index(f"{s}-foot") for s in ("left", "right")}
        results = {}
        for name, dynamics, solve in (
            ("numpy", numpy_path, OutputDynamics.solve_inputs),
            ("compiled", compiled, compiled.solve_inputs),
        ):
            for q, v, side in states[:50]:  # warm-up
                dynamics.evaluate(q, v, side)
            results[f"{name}_evaluate"] = _time(dynamics.evaluate, states)
            outs = [(dynamics.evaluate(q, v, side), toes[side]) for q, v, side in states]
            solves = [
                (out, rng.standard_normal(9), toe, 5.0, rng.standard_normal(10), 0.3)
                for out, toe in outs
            ]
            results[f"{name}_solve_inputs"] = _time(solve, solves)
        launch = [(q, v) for q, v, _ in states[: max(args.calls // 4, 1)]]
        for name, dynamics in (
            ("numpy", DoubleSupportDynamics(robot)),
            ("compiled", CompiledDoubleSupportDynamics.load(robot, folder, args.opt)),
        ):
            results[f"{name}_double_support"] = _time(dynamics.evaluate, launch)

    print(f"output dynamics per call, {args.calls} calls, compiled with {args.opt}")
    print(f"{'':28s} {'median µs':>10s} {'p99 µs':>10s} {'CPU med µs':>11s} {'CPU p99 µs':>11s}")
    for key, r in results.items():
        print(
            f"{key:28s} {r['median_us']:10.1f} {r['p99_us']:10.1f} "
            f"{r['cpu_median_us']:11.1f} {r['cpu_p99_us']:11.1f}"
        )
    cold = "cold build" if args.cache is None else "build (given cache)"
    print(f"{cold + ' [s]':28s} {build_s:10.1f}")
    print(f"{'warm-cache load [s]':28s} {load_s:10.3f}")
    summary = {"opt": args.opt, "calls": args.calls, "build_s": build_s, "load_s": load_s}
    for key, r in results.items():
        for stat, value in r.items():
            summary[f"{key}_{stat}"] = round(value, 2)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
