"""Output tracking: the nine outputs' targets turned into the nine other joint torques.

``OUTPUT_LINEARIZATION`` (the default) inverts the constrained output dynamics
``ÿ = A u + b`` (:mod:`gaitlib.control.output_dynamics`) for ``ÿ = ÿ_d − kp e − kd ė`` with the
stance toe torque given, by damped least squares about the gait's torques; ``JOINT_PD`` maps
the errors to joint corrections (one Newton step of inverse kinematics) under joint PD plus the
gait's torques. The result is clipped to the joint torque limits. Gains:
``docs/decisions/0009-output-gains.md``.

Before the outputs are evaluated the measured leg springs of the swing leg (both legs with
``rigid_stance_springs``) are replaced by the design model's rigid closure
(:class:`RigidLegs`): feeding the measured spring and tarsus angles of a swinging leg back
through the outputs is non-collocated feedback across the springs (record 0009).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from gaitlib.control import settings as s
from gaitlib.control.output_dynamics import N_OUTPUTS, OutputState
from gaitlib.model.cassie import CassieModel, standing_configuration
from gaitlib.side import SIDES, Side

__all__ = ["DynamicsPath", "OutputTracker", "RigidLegs", "Tracking", "TrackingConfig"]


class DynamicsPath(enum.Enum):
    """Where the output dynamics are evaluated (:mod:`gaitlib.control.compiled`)."""

    AUTO = "auto"
    """Compiled C kernels when a C compiler works, else NumPy with one warning."""
    COMPILED = "compiled"
    """Compiled C kernels, or refuse to build the controller."""
    NUMPY = "numpy"
    """The NumPy/Pinocchio reference path."""

    @property
    def compiled(self) -> bool | None:
        """The ``compiled`` argument of :func:`~gaitlib.control.compiled.make_output_dynamics`."""
        if self is DynamicsPath.AUTO:
            return None
        return self is DynamicsPath.COMPILED


class Tracking(enum.Enum):
    """How the nine outputs are turned into torques."""

    OUTPUT_LINEARIZATION = "output_linearization"
    """Constrained input-output linearization ``ÿ = A u + b`` on the design model, inverted
    by damped least squares about the gait's torques. The default."""
    JOINT_PD = "joint_pd"
    """Inverse kinematics (one Newton step, stance foot fixed) to joint corrections, joint PD
    plus the gait's nominal torque as feed-forward."""


# pelvis roll, pitch, stance/swing hip yaw, CoM height, swing foot x, y, z, swing pitch
_KP = (400.0, 400.0, 200.0, 200.0, 400.0, 400.0, 400.0, 400.0, 800.0)
_KD = (40.0, 40.0, 28.0, 28.0, 40.0, 40.0, 40.0, 40.0, 56.0)


@dataclass(frozen=True)
class TrackingConfig:
    """Settings of :class:`OutputTracker` (gains per motor kind: hip roll, hip yaw, hip
    pitch, knee, toe; per output in the order of ``OUTPUT_NAMES``)."""

    SECTION: ClassVar[str] = "tracking"

    law: Tracking = s.choice(Tracking.OUTPUT_LINEARIZATION, "how outputs become torques")
    kernel: DynamicsPath = s.choice(
        DynamicsPath.AUTO, "the output dynamics from compiled C kernels or NumPy"
    )
    kp_per_s2: tuple[float, ...] = s.numbers(
        _KP, "output stiffness: ÿ_cmd = ÿ_d − kp e − kd ė [1/s²]", length=N_OUTPUTS, low=0.0
    )
    kd_per_s: tuple[float, ...] = s.numbers(_KD, "output damping [1/s]", length=N_OUTPUTS, low=0.0)
    output_damping: float = s.number(
        0.3,
        "λ of the damped least-squares inversion about the gait's torques (0: exact)",
        low=0.0,
    )
    joint_kp_Nm_per_rad: tuple[float, ...] = s.numbers(
        (400.0, 400.0, 600.0, 800.0, 200.0),
        "JOINT_PD stiffness per motor kind [N·m/rad]",
        length=5,
        low=0.0,
    )
    joint_kd_Nms_per_rad: tuple[float, ...] = s.numbers(
        (10.0, 10.0, 20.0, 20.0, 5.0),
        "JOINT_PD damping per motor kind [N·m·s/rad]",
        length=5,
        low=0.0,
    )
    feedforward_scale: float = s.number(
        1.0, "JOINT_PD: factor on the gait's torques as feed-forward [-]", low=0.0, high=2.0
    )
    torque_scale_limit: float = s.number(
        1.0,
        "fraction of each joint's torque limit the torques are clipped to [-]",
        low=0.0,
        high=1.0,
        low_open=True,
    )
    rigid_stance_springs: bool = s.flag(
        False, "also feed the stance leg back through its rigid kinematics"
    )
    fault_damping_Nms_per_rad: float = s.number(
        5.0, "joint damping of the fault stop [N·m·s/rad]", low=0.0
    )

    def __post_init__(self) -> None:
        s.validate(self)


class RigidLegs:
    """Replaces a leg's spring deflections by the design model's rigid closure, in place:
    shin = 0 and knee + tarsus = its standing value (the closure holds that within 1e-4 rad
    on the gaits)."""

    def __init__(self, robot: CassieModel) -> None:
        self._leg_q = {
            side: tuple(robot.index(side.joint(j)) + 1 for j in ("knee", "shin", "tarsus"))
            for side in SIDES
        }
        standing = standing_configuration(robot)
        self._closure_sum = {
            side: float(sum(standing[i - 1] for i in self._leg_q[side])) for side in SIDES
        }

    def spring_rad(self, q: np.ndarray, side: Side) -> float:
        """The knee spring (shin) deflection of ``side`` in ``q`` [rad]."""
        return float(q[self._leg_q[side][1]])

    def apply(self, q: np.ndarray, v: np.ndarray, sides: tuple[Side, ...]) -> None:
        """Make the legs ``sides`` rigid in ``(q, v)`` (in place)."""
        for side in sides:
            knee, shin, tarsus = self._leg_q[side]
            q[shin] = 0.0
            q[tarsus] = self._closure_sum[side] - q[knee]
            v[shin - 1] = 0.0
            v[tarsus - 1] = -v[knee - 1]


class OutputTracker:
    """Torques (10,) [N·m] that track the output targets, the stance toe's given.

    Args:
        config: Settings.
        torque_limits_Nm: Joint torque limits (10,) in actuator order [N·m].
        dynamics: The output dynamics (NumPy or compiled) whose ``solve_inputs`` and
            ``joint_corrections`` invert them.
    """

    def __init__(self, config: TrackingConfig, torque_limits_Nm: np.ndarray, dynamics) -> None:
        self.config = config
        self._dynamics = dynamics
        self._kp = np.array(config.kp_per_s2)
        self._kd = np.array(config.kd_per_s)
        self._joint_kp = np.tile(config.joint_kp_Nm_per_rad, 2)
        self._joint_kd = np.tile(config.joint_kd_Nms_per_rad, 2)
        self.limit = torque_limits_Nm * config.torque_scale_limit
        self._neg_limit = -self.limit  # np.clip costs ~8 µs a call; minimum(maximum()) ~1.5

    @property
    def needs_dynamics(self) -> bool:
        """Whether the law needs ``ÿ = A u + b`` (else the outputs and Jacobian suffice)."""
        return self.config.law is Tracking.OUTPUT_LINEARIZATION

    def clip(self, tau: np.ndarray) -> np.ndarray:
        """``tau`` within the joint torque limits."""
        return np.minimum(np.maximum(tau, self._neg_limit), self.limit)

    def torques(
        self,
        out: OutputState,
        targets: tuple[np.ndarray, np.ndarray, np.ndarray],
        toe: int,
        toe_torque_Nm: float,
        nominal_Nm: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(torques (10,) clipped to the limits, output error e (9,))``.

        Args:
            out: The outputs and their dynamics at this tick.
            targets: ``(y_d, ẏ_d, ÿ_d)``.
            toe: Actuator index of the stance toe.
            toe_torque_Nm: Its torque [N·m].
            nominal_Nm: The gait's torques at this phase (10,) [N·m].
        """
        yd, dyd, ddyd = targets
        e = out.y - yd
        de = out.dy - dyd
        cfg = self.config
        if cfg.law is Tracking.JOINT_PD:
            dq, dv = self._dynamics.joint_corrections(out, e, de)
            tau = cfg.feedforward_scale * nominal_Nm + self._joint_kp * dq + self._joint_kd * dv
            tau[toe] = toe_torque_Nm
        else:
            ydd = ddyd - self._kp * e - self._kd * de
            tau = self._dynamics.solve_inputs(
                out, ydd, toe, toe_torque_Nm, nominal_Nm, cfg.output_damping
            )
        return self.clip(tau), e
