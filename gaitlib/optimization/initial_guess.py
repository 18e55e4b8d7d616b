"""A deterministic initial guess: a simple kinematic gait solved by inverse kinematics.

At every node the pelvis moves at the commanded speed along the slope at a fixed height, level;
the stance foot stays put; the swing foot travels from one step behind to one step ahead on a
smooth arc above the plane; both feet stay flat and straight. Newton's method on these 20
equations (plus the spring and closure constraints) gives ``q``; ``v`` and ``a`` are finite
differences; torques, wrench and internal forces are the least-squares solution of the dynamics.
The virtual-constraint coefficients are Bézier fits of the resulting outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from gaitlib.bezier import fit
from gaitlib.errors import GaitlibError
from gaitlib.model.cassie import standing_configuration
from gaitlib.optimization.hybrid import Side
from gaitlib.optimization.problem import GaitProblem
from gaitlib.optimization.stance import slope_direction, stance_functions, terrain_normal

NOMINAL_STEP_WIDTH_M = 0.27
NOMINAL_PELVIS_HEIGHT_M = 0.90
PELVIS_AHEAD_OF_COM_M = 0.03


@dataclass
class DomainGuess:
    """Initial values of one domain's variables in physical units (Euler layout)."""

    q: np.ndarray  # (nodes, 20)
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray  # (nodes, 10)
    multipliers: np.ndarray  # (nodes, 5) stance contact multipliers (see problem.py)
    internal: np.ndarray  # (nodes, 4)
    alpha: np.ndarray  # (9, degree + 1)
    duration: float


def _ik_function(problem: GaitProblem, stance: Side) -> ca.Function:
    sym, f = problem.sym, stance_functions(problem.sym)[stance]
    q = ca.SX.sym("q", sym.n)
    target = ca.SX.sym("target", 12)  # pelvis xyz, stance xyz, swing xyz, n (3)
    normal = target[9:12]
    e_y = ca.DM([0, 1, 0])
    x_st, x_sw = f.R_st(q)[:, 0], f.R_sw(q)[:, 0]
    r = ca.vertcat(
        q[:3] - target[0:3],
        q[3:6],
        f.p_st(q) - target[3:6],
        ca.dot(x_st, normal),
        ca.dot(x_st, e_y),
        f.p_sw(q) - target[6:9],
        ca.dot(x_sw, normal),
        ca.dot(x_sw, e_y),
        sym.internal_constraints(q),
    )
    return ca.Function("ik", [q, target], [r, ca.jacobian(r, q)])


def _solve_ik(ik: ca.Function, q0: np.ndarray, target: np.ndarray) -> np.ndarray:
    q = q0.copy()
    for _ in range(50):
        r, J = (np.array(x) for x in ik(q, target))
        r = r.ravel()
        if np.abs(r).max() < 1e-10:
            return q
        q = q - np.linalg.lstsq(J, r, rcond=None)[0]
    raise GaitlibError(
        f"initial-guess inverse kinematics did not converge (residual {np.abs(r).max():.1e})"
    )


def kinematic_guess(problem: GaitProblem) -> list[DomainGuess]:
    """The kinematic initial guess for every domain of ``problem``."""
    spec, robot, sym = problem.spec, problem.robot, problem.sym
    beta = spec.incline_rad
    d_hat, normal = slope_direction(beta), terrain_normal(beta)
    step = spec.step_length_m
    n_nodes = problem.nodes_per_domain
    s = problem.phases
    T = spec.step_duration_s
    t = s * T
    q_prev = standing_configuration(robot)
    guesses = []
    B = robot.input_matrix()
    for d, domain in enumerate(problem.system.domains):
        ik = _ik_function(problem, domain.stance)
        y_st = (
            -NOMINAL_STEP_WIDTH_M / 2 if domain.stance is Side.RIGHT else NOMINAL_STEP_WIDTH_M / 2
        )
        xi_st = d * step
        p_st = xi_st * d_hat + np.array([0.0, y_st, 0.0])
        qs = []
        for sk in s:
            xi_p = xi_st - step / 2 + step * sk + PELVIS_AHEAD_OF_COM_M
            p_pelvis = xi_p * d_hat
            p_pelvis[2] = p_pelvis[0] * math.tan(beta) + NOMINAL_PELVIS_HEIGHT_M
            xi_sw = xi_st - step + 2 * step * (1 - math.cos(math.pi * sk)) / 2
            lift = (spec.clearance_m + 0.03) * math.sin(math.pi * sk) ** 2
            p_sw = xi_sw * d_hat + np.array([0.0, -y_st, 0.0]) + lift * normal
            target = np.concatenate([p_pelvis, p_st, p_sw, normal])
            q_prev = _solve_ik(ik, q_prev, target)
            qs.append(q_prev.copy())
        q = np.array(qs)
        v = np.gradient(q, t, axis=0)
        a = np.gradient(v, t, axis=0)
        f = stance_functions(sym)[domain.stance]
        tau, multipliers, internal = [], [], []
        for qk, vk, ak in zip(q, v, a, strict=True):
            J_all = np.array(f.J_phi(qk, normal))  # stance contact (5) then internal (4) rows
            rhs = np.array(sym.inverse_dynamics(qk, vk, ak)).ravel()
            x = np.linalg.lstsq(np.hstack([B, J_all.T]), rhs, rcond=None)[0]
            nu = B.shape[1]
            tau.append(x[:nu])
            multipliers.append(x[nu : nu + 5])
            internal.append(x[nu + 5 :])
        y = np.array([np.array(f.h(qk)).ravel() for qk in q]).T
        alpha = fit(s, y, spec.bezier_degree)
        guesses.append(
            DomainGuess(q, v, a, np.array(tau), np.array(multipliers), np.array(internal), alpha, T)
        )
    del n_nodes
    return guesses
