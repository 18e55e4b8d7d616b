"""A solved gait: samples per domain, solver statistics, and a self-check.

:meth:`GaitSolution.verify` converts the samples to the Pinocchio layout a library file stores
and runs :func:`gaitlib.verification.verify_gait`, which recomputes the physics with Pinocchio
from the samples alone (never the NLP's CasADi graph).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from gaitlib.model.cassie import CassieModel
from gaitlib.model.outputs import OUTPUT_NAMES
from gaitlib.optimization.hybrid import Side
from gaitlib.optimization.spec import GaitSpec
from gaitlib.verification import VerificationReport, VerifyTolerances, verify_gait


@dataclass(frozen=True)
class SolverStats:
    """What IPOPT reported.

    Attributes:
        status: IPOPT's return status, e.g. ``Solve_Succeeded``.
        success: Whether the status counts as converged.
        iterations: IPOPT iterations.
        wall_time_s: Wall time of the solve, setup included [s].
        setup_time_s: Part of it spent building the solver (expansion, derivatives) [s].
        objective: Final objective value.
        max_constraint_violation: Worst violation over all constraint groups.
        worst_group: Name of the constraint group with that violation.
    """

    status: str
    success: bool
    iterations: int
    wall_time_s: float
    setup_time_s: float
    objective: float
    max_constraint_violation: float
    worst_group: str


@dataclass(frozen=True)
class DomainSolution:
    """One domain's samples in the Euler layout (see :mod:`gaitlib.model.cassie`).

    Attributes:
        stance: Stance foot.
        contact_frame: Name of the stance contact frame in ``cassie.urdf``.
        t: Sample times from the start of the gait [s], (N,).
        q, v, a: Configuration, velocity, acceleration (N × 20).
        tau: Actuator torques in actuator order [N·m] (N × 10).
        wrench: Stance wrench (Fx, Fy, Fz, Mx, My, Mz) at the contact frame origin, in its axes
            [N, N·m] (N × 6).
        internal_forces: Multipliers of the knee-spring and achilles constraints (N × 4).
        contact_multipliers: Multipliers of the stance constraints ``φ`` (N × 5); ``wrench``
            is computed from them.
        alpha: Bézier coefficients of the nine outputs (9 × (degree + 1)).
        outputs: The outputs ``h(q)`` at the samples (N × 9).
    """

    stance: Side
    contact_frame: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    wrench: np.ndarray
    internal_forces: np.ndarray
    contact_multipliers: np.ndarray
    alpha: np.ndarray
    outputs: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])


@dataclass(frozen=True)
class PinocchioDomain:
    """A domain in the Pinocchio layout, as stored in library files."""

    stance: str
    contact_frame: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    wrench: np.ndarray


@dataclass(frozen=True, eq=False)
class GaitSolution:
    """A periodic gait found by the optimizer.

    Attributes:
        spec: The specification it solves.
        robot: The design model.
        domains: Domains in time order.
        stats: Solver statistics.
    """

    spec: GaitSpec
    robot: CassieModel
    domains: tuple[DomainSolution, ...]
    stats: SolverStats
    output_names: tuple[str, ...] = OUTPUT_NAMES

    @cached_property
    def pinocchio_domains(self) -> tuple[PinocchioDomain, ...]:
        """The samples converted to the Pinocchio layout (quaternion base, local twist)."""
        out = []
        for d in self.domains:
            q, v, a = self.robot.to_pinocchio_state(d.q, d.v, d.a)
            out.append(
                PinocchioDomain(d.stance.value, d.contact_frame, d.t, q, v, a, d.tau, d.wrench)
            )
        return tuple(out)

    def verify(self, tolerances: VerifyTolerances | None = None) -> VerificationReport:
        """Recompute the physics from the samples with Pinocchio and report the worst errors."""
        return verify_gait(
            self.robot,
            self.pinocchio_domains,
            incline_deg=self.spec.incline_deg,
            speed_mps=self.spec.speed_mps,
            friction_coefficient=self.spec.friction_coefficient,
            min_normal_force_fraction=self.spec.min_normal_force_fraction,
            tolerances=tolerances,
        )

    @property
    def peak_stance_ankle_torque_Nm(self) -> float:
        """Largest |stance toe torque| over the gait [N·m]."""
        names = list(self.robot.actuator_names)
        return float(
            max(np.abs(d.tau[:, names.index(f"{d.stance.value}-foot")]).max() for d in self.domains)
        )

    @property
    def peak_joint_torque_Nm(self) -> float:
        """Largest |actuator torque| over the gait [N·m]."""
        return float(max(np.abs(d.tau).max() for d in self.domains))

    @property
    def peak_torque_ratio(self) -> float:
        """Largest |torque| / limit over actuators and samples [-]."""
        limits = self.robot.torque_limits()
        return float(max((np.abs(d.tau) / limits).max() for d in self.domains))
