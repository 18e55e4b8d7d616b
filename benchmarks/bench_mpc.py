"""Benchmark of the sagittal ankle-torque MPC and of the QP solvers it could use.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_mpc.py [--solves 10000] [--no-compare]

1. The MPC tick (:meth:`gaitlib.alip.mpc.AnkleTorqueMPC.solve`, structured dual-Newton solver,
   warm-started) over a sequence of ticks that walks through whole steps with slowly varying
   perturbations of the nominal, for horizons of one and two steps.
2. The same QPs (condensed, dense form) given to the QP solvers CasADi ships (qrqp, which the
   paper used, osqp, daqp, qpoases, proxqp), timing the solver call alone, and checking that
   every solver returns the same minimiser.

Prints a table and, as the last line, one JSON object with the figures (units in the keys).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time

import numpy as np

from gaitlib.alip.box_qp import solve_box_lowrank_qp
from gaitlib.alip.mpc import AnkleTorqueMPC, MPCConfig
from gaitlib.alip.nominal import synthetic_gait

TICKS_PER_STEP = 200  # a tick every 2 ms of a 0.4 s step


def tick_sequence(mpc: AnkleTorqueMPC, n_ticks: int, seed: int = 0):
    """States and phases of consecutive ticks: each step gets a new random perturbation."""
    rng = np.random.default_rng(seed)
    ticks = []
    for index in range(n_ticks):
        tick = index % TICKS_PER_STEP
        if tick == 0:
            perturbation = rng.normal(scale=(0.02, 2.0))  # [rad], [kg·m²/s]
            drift = rng.normal(scale=(0.002, 0.2))
        s = tick / TICKS_PER_STEP
        theta, L, _ = mpc.nominal_at(s)
        wobble = np.sin(2.0 * np.pi * s)
        ticks.append(
            (
                theta + perturbation[0] + drift[0] * wobble,
                L + perturbation[1] + drift[1] * wobble,
                s,
            )
        )
    return ticks


def time_mpc(config: MPCConfig, n_solves: int) -> dict:
    """Median and p99 of MPC ticks (warm-started), plus the iteration counts."""
    mpc = AnkleTorqueMPC(config)
    mpc.build(synthetic_gait().sagittal)
    ticks = tick_sequence(mpc, n_solves)
    for theta, L, s in ticks[:200]:  # warm up caches
        mpc.solve((theta, L), s)
    times, iterations, fallbacks = [], [], 0
    for theta, L, s in ticks:
        result = mpc.solve((theta, L), s)
        times.append(result.solve_time_s)
        iterations.append(result.iterations)
        fallbacks += result.fallback
    times_us = np.array(times) * 1e6
    return {
        "median_us": float(np.median(times_us)),
        "p99_us": float(np.percentile(times_us, 99)),
        "max_iterations": int(max(iterations)),
        "fallbacks": fallbacks,
    }


def casadi_solver(name: str, n: int):
    """A CasADi conic solver for ``min ½xᵀHx + fᵀx, lo ≤ x ≤ hi`` with n variables (quiet)."""
    import casadi

    options = {
        "qrqp": {"print_iter": False, "print_header": False, "error_on_fail": False},
        "osqp": {
            "osqp": {
                "verbose": False,
                "eps_abs": 1e-9,
                "eps_rel": 1e-9,
                "polish": True,
                "max_iter": 20000,
            },
            "error_on_fail": False,
        },
        "daqp": {"error_on_fail": False},
        "qpoases": {"printLevel": "none", "error_on_fail": False},
        "proxqp": {"proxqp": {"eps_abs": 1e-9}, "error_on_fail": False},
    }[name]
    sparsity = {"h": casadi.Sparsity.dense(n, n), "a": casadi.Sparsity(0, n)}
    return casadi.conic(name, name, sparsity, options)


@contextlib.contextmanager
def quiet_stdout():
    """Silence C-level stdout (qpOASES' banner, OSQP's messages) while solvers run."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)


def compare_solvers(config: MPCConfig, n_solves: int, names: list[str]) -> dict:
    """Time the solver call alone on identical QPs; check agreement with the structured one."""
    mpc = AnkleTorqueMPC(config)
    mpc.build(synthetic_gait().sagittal)
    qps = [mpc.condensed_qp((theta, L), s) for theta, L, s in tick_sequence(mpc, n_solves)]
    results = {}

    mu = None
    times, reference = [], []
    for qp in qps:
        start = time.perf_counter()
        solution = solve_box_lowrank_qp(qp.G, qp.weights, qp.a, qp.d, qp.lo, qp.hi, mu)
        times.append(time.perf_counter() - start)
        mu = solution.mu
        reference.append(solution.u)
    results["structured"] = _summary(times, 0.0)

    dense = [qp.dense() for qp in qps]
    for name in names:
        solvers = {}
        times, worst = [], 0.0
        try:
            with quiet_stdout():
                for qp, (H, f), u_ref in zip(qps, dense, reference, strict=True):
                    n = f.size
                    if n not in solvers:
                        solvers[n] = casadi_solver(name, n)
                    start = time.perf_counter()
                    out = solvers[n](h=H, g=f, lbx=qp.lo, ubx=qp.hi)
                    times.append(time.perf_counter() - start)
                    x = np.asarray(out["x"]).ravel()
                    worst = max(worst, float(np.max(np.abs(x - u_ref))))
        except Exception as err:  # a plugin missing on this machine
            results[name] = {"error": f"{type(err).__name__}: {err}"[:120]}
            continue
        results[name] = _summary(times, worst)
    return results


def _summary(times: list[float], worst_difference: float) -> dict:
    times_us = np.array(times) * 1e6
    return {
        "median_us": float(np.median(times_us)),
        "p99_us": float(np.percentile(times_us, 99)),
        "max_abs_diff_nm": worst_difference,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solves", type=int, default=10_000, help="ticks per measurement")
    parser.add_argument("--no-compare", action="store_true", help="skip the CasADi solvers")
    parser.add_argument(
        "--solvers", default="qrqp,osqp,daqp,qpoases,proxqp", help="CasADi plugins to compare"
    )
    args = parser.parse_args(argv)
    figures = {}
    print(f"MPC tick, structured solver, warm-started ({args.solves} ticks, synthetic gait)")
    print(
        f"{'horizon':<10}{'variables':>10}{'median [µs]':>14}{'p99 [µs]':>12}"
        f"{'max iter':>10}{'fallbacks':>11}"
    )
    for steps in (1, 2):
        config = MPCConfig(horizon_steps=steps)
        row = time_mpc(config, args.solves)
        n_max = round(0.4 / config.dt_s) * steps
        print(
            f"{steps} step{'s' if steps > 1 else '':<4}{n_max:>10}{row['median_us']:>14.1f}"
            f"{row['p99_us']:>12.1f}{row['max_iterations']:>10}{row['fallbacks']:>11}"
        )
        suffix = "" if steps == 1 else "_2step"
        figures[f"mpc_solve_median_us{suffix}"] = round(row["median_us"], 1)
        figures[f"mpc_solve_p99_us{suffix}"] = round(row["p99_us"], 1)
        figures[f"mpc_fallbacks{suffix}"] = row["fallbacks"]
    if not args.no_compare:
        names = [name for name in args.solvers.split(",") if name]
        for steps in (1, 2):
            print(f"\nQP solver call alone, horizon {steps} step(s), same {args.solves} QPs")
            print(f"{'solver':<12}{'median [µs]':>14}{'p99 [µs]':>12}{'max |Δu| [N·m]':>18}")
            rows = compare_solvers(MPCConfig(horizon_steps=steps), args.solves, names)
            for name, row in rows.items():
                if "error" in row:
                    print(f"{name:<12}  unavailable: {row['error']}")
                    continue
                print(
                    f"{name:<12}{row['median_us']:>14.1f}{row['p99_us']:>12.1f}"
                    f"{row['max_abs_diff_nm']:>18.2e}"
                )
                key = f"qp_{name}{'' if steps == 1 else '_2step'}"
                figures[f"{key}_median_us"] = round(row["median_us"], 1)
                figures[f"{key}_p99_us"] = round(row["p99_us"], 1)
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
