"""Independent physics check of a gait: recomputes everything from its samples.

Used by both sides of a library file: the optimizer's self-check
(:meth:`~gaitlib.optimization.solution.GaitSolution.verify`) and the re-verification of a stored
file (:func:`gaitlib.library.inspect.validate_library`, ``gaitlib validate``). Nothing here uses
the optimizer, its CasADi graph or the file format. From the samples a library file holds
(``t, q, v, a, tau, wrench`` per domain, Pinocchio layout) and the gait's settings, Pinocchio
recomputes:

* the equations of motion ``M a + h = B tau + J_c^T w + J_i^T λ_i`` at every sample and at the
  midpoints between samples (cubic Hermite interpolation of ``q`` and ``v``), with the internal
  constraint forces ``λ_i`` (knee springs, achilles rods) eliminated by least squares, since a
  file does not have to store them;
* the stance foot: no slip, no rotation of the sole line, unilateral force, friction cone,
  centre of pressure on the sole, zero moment about the sole;
* the swing foot above the ground; the spring/closure constraints;
* the impacts (post-impact velocity from the impulse equations vs the stored one), periodicity
  after the cycle and the average speed; torque and joint limits.

:func:`verify_gait` returns a :class:`VerificationReport` with the worst value of each check.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from gaitlib.model.cassie import CassieModel, internal_constraint_residual
from gaitlib.units import GRAVITY_MPS2


@dataclass(frozen=True)
class VerifyTolerances:
    """Pass thresholds of the checks (units in the names)."""

    dynamics_node_N: float = 0.05
    # Between samples the residual measures discretization error, not solver error: 10 % of
    # Cassie's weight (323 N). Measured: 4-17 N at 10 intervals per step.
    dynamics_midpoint_N: float = 32.0
    slip_m: float = 1e-3
    sole_rotation_rad: float = 2e-3
    internal_constraint: float = 1e-3
    friction_margin: float = 1e-3
    cop_margin_m: float = 1e-4
    ground_penetration_m: float = 1e-4
    periodicity: float = 1e-4
    impact_velocity: float = 1e-3
    speed_mps: float = 1e-3
    limit_margin: float = 1e-6


@dataclass(frozen=True)
class Check:
    """One verified quantity: its worst value, the limit and whether it passes."""

    name: str
    value: float
    limit: float
    unit: str
    passed: bool
    where: str = ""


@dataclass(frozen=True)
class VerificationReport:
    checks: tuple[Check, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def __getitem__(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def failures(self) -> list[Check]:
        return [c for c in self.checks if not c.passed]

    def table(self) -> str:
        """A readable table of every check."""
        lines = [f"{'check':<28}{'worst':>13}{'limit':>13}  {'unit':<8}ok  where"]
        for c in self.checks:
            mark = "yes" if c.passed else "NO"
            lines.append(
                f"{c.name:<28}{c.value:>13.3e}{c.limit:>13.3e}  {c.unit:<8}{mark:<4}{c.where}"
            )
        return "\n".join(lines)

    def as_dict(self) -> dict[str, float | bool]:
        out: dict[str, float | bool] = {"verified": self.passed}
        out.update({f"verify_{c.name}": float(c.value) for c in self.checks})
        return out


class _Kin:
    """Pinocchio helpers on the free-flyer design model."""

    def __init__(self, robot: CassieModel) -> None:
        self.robot = robot
        self.model = robot.pinocchio
        self.data = self.model.createData()
        self.B = robot.input_matrix()

    def internal(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return internal_constraint_residual(self.robot, q, self.model, self.data)

    def contact_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        fid = self.model.getFrameId(frame)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL)

    def placement(self, q: np.ndarray, frame: str) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.model.getFrameId(frame)].copy()

    def dynamics_residual(self, q, v, a, tau, wrench, frame: str) -> float:
        r = pin.rnea(self.model, self.data, q, v, a) - self.B @ tau
        r -= self.contact_jacobian(q, frame).T @ wrench
        _, J_int = self.internal(q)
        lam = np.linalg.lstsq(J_int.T, r, rcond=None)[0]
        return float(np.abs(r - J_int.T @ lam).max())


def _midpoint(model: pin.Model, t, q, v, a, tau, wrench, k: int):
    """Cubic-Hermite midpoint between samples k and k+1 (q, v Hermite; a its derivative)."""
    h = t[k + 1] - t[k]
    dq = pin.difference(model, q[k], q[k + 1])
    q_m = pin.integrate(model, q[k], 0.5 * dq + h / 8 * (v[k] - v[k + 1]))
    v_m = 0.5 * (v[k] + v[k + 1]) + h / 8 * (a[k] - a[k + 1])
    a_m = 1.5 * (v[k + 1] - v[k]) / h - 0.25 * (a[k] + a[k + 1])
    return q_m, v_m, a_m, 0.5 * (tau[k] + tau[k + 1]), 0.5 * (wrench[k] + wrench[k + 1])


def verify_gait(
    robot: CassieModel,
    domains: Sequence,
    *,
    incline_deg: float,
    speed_mps: float,
    friction_coefficient: float,
    min_normal_force_fraction: float = 0.0,
    tolerances: VerifyTolerances | None = None,
) -> VerificationReport:
    """Check a gait from its stored samples only.

    Args:
        robot: The design model the gait was made for.
        domains: Objects with attributes ``stance`` ("left"/"right" or an enum with ``.value``),
            ``contact_frame``, ``t`` (N,), ``q`` (N × 21), ``v``, ``a`` (N × 20), ``tau``
            (N × 10, actuator order), ``wrench`` (N × 6, contact frame), in time order.
        incline_deg: Terrain incline [deg] (uphill in +x).
        speed_mps: Average speed along the slope the gait claims [m/s].
        friction_coefficient: Friction coefficient the gait assumed [-].
        min_normal_force_fraction: Minimum normal force as a fraction of the weight [-].
        tolerances: Pass thresholds.
    """
    tol = tolerances or VerifyTolerances()
    kin = _Kin(robot)
    model = kin.model
    beta = math.radians(incline_deg)
    normal = np.array([-math.sin(beta), 0.0, math.cos(beta)])
    slope = np.array([math.cos(beta), 0.0, math.sin(beta)])
    mg = robot.total_mass * GRAVITY_MPS2
    tau_limit = robot.torque_limits()
    lower, upper = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    worst: dict[str, tuple[float, str]] = {}

    def note(name: str, value: float, where: str) -> None:
        if name not in worst or value > worst[name][0]:
            worst[name] = (float(value), where)

    for d, dom in enumerate(domains):
        stance = getattr(dom.stance, "value", dom.stance)
        other = "left" if stance == "right" else "right"
        frame = dom.contact_frame
        contact = robot.description.contact(stance)
        swing = robot.description.contact(other)
        t, q, v, a = (np.asarray(x, dtype=float) for x in (dom.t, dom.q, dom.v, dom.a))
        tau, wrench = np.asarray(dom.tau, dtype=float), np.asarray(dom.wrench, dtype=float)
        start = kin.placement(q[0], frame)
        for k in range(len(t)):
            where = f"domain {d} sample {k}"
            note(
                "dynamics_node",
                kin.dynamics_residual(q[k], v[k], a[k], tau[k], wrench[k], frame),
                where,
            )
            placement = kin.placement(q[k], frame)
            note("stance_slip", np.linalg.norm(placement.translation - start.translation), where)
            note(
                "sole_rotation",
                np.linalg.norm(placement.rotation[:, 0] - start.rotation[:, 0]),
                where,
            )
            residual, _ = kin.internal(q[k])
            note("internal_constraints", np.abs(residual).max(), where)
            fx, fy, fz, mx, my, _ = wrench[k]
            note("normal_force_deficit", min_normal_force_fraction * mg - fz, where)
            ratio = math.hypot(fx, fy) / fz if fz > 0 else math.inf
            note("friction_excess", ratio - friction_coefficient, where)
            cop = abs(my) / fz if fz > 0 else math.inf
            note("cop_excess", cop - contact.half_length_m, where)
            note("roll_moment", abs(mx), where)
            note("torque_ratio", float(np.max(np.abs(tau[k]) / tau_limit)), where)
            joints = q[k, 7:]
            note(
                "joint_limit_excess",
                float(max(np.max(lower - joints), np.max(joints - upper))),
                where,
            )
            if 0 < k < len(t) - 1:
                for name in (swing.toe_frame, swing.heel_frame):
                    height = normal @ kin.placement(q[k], name).translation
                    note("ground_penetration", -height, where)
        for k in range(len(t) - 1):
            sample = _midpoint(model, t, q, v, a, tau, wrench, k)
            note(
                "dynamics_midpoint",
                kin.dynamics_residual(*sample, frame),
                f"domain {d} after sample {k}",
            )
        note("touchdown_height", abs(normal @ start.translation), f"domain {d} start")

    # impacts: post-impact velocity from the impulse equations at the pre-impact state
    for d, dom in enumerate(domains):
        nxt = domains[(d + 1) % len(domains)]
        q_minus, v_minus = np.asarray(dom.q[-1]), np.asarray(dom.v[-1])
        if d == len(domains) - 1:
            q_minus = q_minus.copy()  # the next cycle starts translated; velocities are not
        J_c = kin.contact_jacobian(q_minus, nxt.contact_frame)[[0, 1, 2, 4, 5]]
        _, J_int = kin.internal(q_minus)
        J = np.vstack([J_c, J_int])
        M = pin.crba(model, kin.data, q_minus)
        M = np.triu(M) + np.triu(M, 1).T
        n, m = M.shape[0], J.shape[0]
        K = np.block([[M, -J.T], [J, np.zeros((m, m))]])
        rhs = np.concatenate([M @ v_minus, np.zeros(m)])
        v_plus = np.linalg.solve(K, rhs)[:n]
        note("impact_velocity", float(np.abs(v_plus - np.asarray(nxt.v[0])).max()), f"impact {d}")

    first, last = domains[0], domains[-1]
    total_time = float(sum(np.asarray(dom.t)[-1] - np.asarray(dom.t)[0] for dom in domains))
    displacement = np.asarray(last.q[-1][:3]) - np.asarray(first.q[0][:3])
    expected = speed_mps * total_time * slope
    q_end = np.asarray(last.q[-1]).copy()
    q_end[:3] -= expected
    periodic = pin.difference(model, q_end, np.asarray(first.q[0]))
    note("periodicity", float(np.abs(periodic).max()), "cycle")
    speed = float(displacement @ slope) / total_time
    note("speed_error", abs(speed - speed_mps), "cycle")

    spec = [
        ("dynamics_node", tol.dynamics_node_N, "N, N·m"),
        ("dynamics_midpoint", tol.dynamics_midpoint_N, "N, N·m"),
        ("stance_slip", tol.slip_m, "m"),
        ("sole_rotation", tol.sole_rotation_rad, "rad"),
        ("internal_constraints", tol.internal_constraint, "m, rad"),
        ("normal_force_deficit", 1e-6 * mg, "N"),
        ("friction_excess", tol.friction_margin, "-"),
        ("cop_excess", tol.cop_margin_m, "m"),
        ("roll_moment", 1e-6, "N·m"),
        ("ground_penetration", tol.ground_penetration_m, "m"),
        ("touchdown_height", tol.ground_penetration_m, "m"),
        ("impact_velocity", tol.impact_velocity, "m/s, rad/s"),
        ("periodicity", tol.periodicity, "m, rad"),
        ("speed_error", tol.speed_mps, "m/s"),
        ("torque_ratio", 1.0 + tol.limit_margin, "-"),
        ("joint_limit_excess", tol.limit_margin, "rad"),
    ]
    checks = []
    for name, limit, unit in spec:
        value, where = worst.get(name, (-math.inf, ""))
        checks.append(Check(name, value, limit, unit, bool(value <= limit), where))
    return VerificationReport(tuple(checks))
