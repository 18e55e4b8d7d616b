"""Evaluation-time benchmark of gaitlib's symbolic (CasADi) dynamics.

Measures, on this machine, for :class:`gaitlib.model.symbolic.SymbolicModel` of the Cassie
design model (Euler layout, n = 20):

* the build time of the SX functions and their size (``n_instructions``);
* the median evaluation time of ``mass_matrix(q)``, ``bias(q, v)`` and
  ``inverse_dynamics(q, v, a)`` called from Python with ``DM`` arguments, and the same per
  evaluation inside a serial ``map`` (no Python overhead);
* a small test NLP (see :func:`build_test_nlp`): IPOPT ``nlpsol`` setup time, the median
  evaluation time of its Lagrangian Hessian (``nlp_hess_l``) and constraint Jacobian
  (``nlp_jac_g``), and one solve.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_symbolic.py [--repeats 2000]

It prints a table and, as its last line, one JSON object whose keys carry the units. The
comparison with adam-robotics recorded in ``docs/decisions/0001-symbolic-dynamics.md`` uses the
same functions from ``benchmarks/compare_adam.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence

import casadi as ca
import numpy as np

N_NODES = 10
DT = 0.04  # [s] node spacing of the test NLP
N_MAP = 200  # columns of the serial map used for the overhead-free figure


def median_call_us(f: ca.Function, args: Sequence[ca.DM], repeats: int, warmup: int = 50) -> float:
    """Median wall time [µs] of ``f(*args)`` called from Python."""
    for _ in range(warmup):
        f(*args)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        f(*args)
        samples.append(time.perf_counter_ns() - t0)
    return statistics.median(samples) / 1e3


def mapped_eval_us(f: ca.Function, args: Sequence[ca.DM], repeats: int) -> float:
    """Median time [µs] of one evaluation of ``f`` inside a serial map of ``N_MAP`` columns."""
    fm = f.map(N_MAP, "serial")
    margs = [ca.repmat(a, 1, N_MAP) for a in args]
    return median_call_us(fm, margs, max(repeats // N_MAP, 20), warmup=3) / N_MAP


def random_state(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random Euler-layout ``(q, v, a)``; base angles kept away from the pitch singularity."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.5, 0.5, n)
    q[2] += 1.0
    return q, rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)


def build_test_nlp(
    inverse_dynamics: ca.Function, B: np.ndarray, q0: np.ndarray, *, expand: bool = False
) -> tuple[ca.Function, dict[str, np.ndarray]]:
    """The test NLP shared by every variant of the benchmark.

    ``N_NODES`` nodes with decision variables ``(q, v, a, u)`` each (n, n, n, n_act); the
    dynamics ``ID(q_k, v_k, a_k) - B u_k = 0`` at every node (MX calls of ``inverse_dynamics``),
    trapezoidal collocation of ``q`` and ``v`` between nodes, ``q_0`` and ``v_0`` fixed by
    bounds (``v_0`` a fixed pseudo-random tumble, so that the problem is nonlinear), cost
    ``sum |u_k|²``. The robot has no contact, so the optimum is an unactuated free fall.
    """
    n, n_act = B.shape
    per_node = 3 * n + n_act
    x = ca.MX.sym("x", N_NODES * per_node)
    nodes = [
        ca.vertsplit(x[k * per_node : (k + 1) * per_node], [0, n, 2 * n, 3 * n, per_node])
        for k in range(N_NODES)
    ]
    g, f = [], 0
    for k, (q, v, a, u) in enumerate(nodes):
        g.append(inverse_dynamics(q, v, a) - ca.DM(B) @ u)
        f = f + ca.sumsqr(u)
        if k + 1 < N_NODES:
            q1, v1, a1, _ = nodes[k + 1]
            g.append(q1 - q - DT / 2 * (v + v1))
            g.append(v1 - v - DT / 2 * (a + a1))
    g = ca.vertcat(*g)
    lbx, ubx = np.full(x.shape[0], -np.inf), np.full(x.shape[0], np.inf)
    lbx[:n] = ubx[:n] = q0
    lbx[n : 2 * n] = ubx[n : 2 * n] = np.random.default_rng(2).uniform(-1.0, 1.0, n)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "expand": expand}
    solver = ca.nlpsol("test_nlp", "ipopt", {"x": x, "f": f, "g": g}, opts)
    x_init = np.concatenate([np.concatenate([q0, np.zeros(2 * n + n_act)])] * N_NODES)
    bounds = {
        "x0": x_init,
        "lbx": lbx,
        "ubx": ubx,
        "lbg": np.zeros(g.shape[0]),
        "ubg": np.zeros(g.shape[0]),
    }
    return solver, bounds


def measure_nlp(
    inverse_dynamics: ca.Function,
    B: np.ndarray,
    q0: np.ndarray,
    repeats: int,
    *,
    expand: bool = False,
) -> dict[str, float]:
    """Setup, ``nlp_hess_l`` / ``nlp_jac_g`` evaluation and solve figures of the test NLP."""
    t0 = time.perf_counter()
    solver, bounds = build_test_nlp(inverse_dynamics, B, q0, expand=expand)
    setup_s = time.perf_counter() - t0
    hess = solver.get_function("nlp_hess_l")
    jac = solver.get_function("nlp_jac_g")
    nx, ng = solver.size1_in("x0"), solver.size1_in("lbg")
    rng = np.random.default_rng(1)
    x = ca.DM(bounds["x0"] + 0.1 * rng.standard_normal(nx))
    p = ca.DM.zeros(0)
    lam_g = ca.DM(rng.standard_normal(ng))
    hess_us = median_call_us(hess, [x, p, 1.0, lam_g], repeats)
    jac_us = median_call_us(jac, [x, p], repeats)
    t0 = time.perf_counter()
    sol = solver(**bounds)
    solve_s = time.perf_counter() - t0
    stats = solver.stats()
    return {
        "nlp_setup_s": setup_s,
        "nlp_hess_l_eval_median_us": hess_us,
        "nlp_jac_g_eval_median_us": jac_us,
        "nlp_hess_l_nnz": float(hess.sparsity_out(0).nnz()),
        "nlp_solve_s": solve_s,
        "nlp_iterations": float(stats["iter_count"]),
        "nlp_objective": float(sol["f"]),
        "nlp_success": float(stats["success"]),
    }


def measure_functions(
    functions: dict[str, tuple[ca.Function, Sequence[ca.DM]]], repeats: int
) -> dict[str, float]:
    """Size and evaluation times of named functions with their arguments."""
    out: dict[str, float] = {}
    for name, (f, args) in functions.items():
        out[f"{name}_n_instructions"] = float(f.n_instructions())
        out[f"{name}_eval_median_us"] = median_call_us(f, args, repeats)
        out[f"{name}_eval_in_map_us"] = mapped_eval_us(f, args, repeats)
    return out


def python_call_overhead_us(repeats: int) -> float:
    """Median time [µs] of calling a trivial 20-input SX function from Python."""
    x = ca.SX.sym("x", 20)
    return median_call_us(ca.Function("identity", [x], [2 * x]), [ca.DM.zeros(20)], repeats)


def measure_ours(repeats: int) -> dict[str, float]:
    from gaitlib.model.cassie import load_cassie
    from gaitlib.model.symbolic import SymbolicModel

    robot = load_cassie()
    t0 = time.perf_counter()
    sym = SymbolicModel(robot)
    ID, M, h = sym.inverse_dynamics, sym.mass_matrix, sym.bias
    build_s = time.perf_counter() - t0
    q, v, a = (ca.DM(x) for x in random_state(sym.n))
    out = {"functions_build_s": build_s}
    out |= measure_functions(
        {"mass_matrix": (M, [q]), "bias": (h, [q, v]), "inverse_dynamics": (ID, [q, v, a])}, repeats
    )
    out |= measure_nlp(ID, robot.input_matrix(), robot.standing_configuration_srdf(), repeats)
    return out


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (
        f"{cpu}, {os.cpu_count()} CPUs, casadi {ca.__version__}, Python {platform.python_version()}"
    )


def print_table(
    columns: dict[str, dict[str, float]], fmt: Callable[[str, float], str] | None = None
) -> None:
    """Rows are the union of the keys, one column per result set."""
    fmt = fmt or (
        lambda key, x: (
            f"{x:.0f}" if key.endswith(("nnz", "instructions", "iterations")) else f"{x:.4g}"
        )
    )
    keys = list(dict.fromkeys(k for col in columns.values() for k in col))
    width = max(len(k) for k in keys)
    print(f"{'quantity':<{width}}  " + "  ".join(f"{c:>14}" for c in columns))
    for k in keys:
        cells = [fmt(k, col[k]) if k in col else "-" for col in columns.values()]
        print(f"{k:<{width}}  " + "  ".join(f"{c:>14}" for c in cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000, help="timed evaluations per figure")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    results = {"python_call_overhead_us": python_call_overhead_us(args.repeats)}
    results |= measure_ours(args.repeats)
    print_table({"gaitlib": results})
    print(json.dumps({k: round(x, 4) for k, x in results.items()}))


if __name__ == "__main__":
    main()
