"""The launch: a double-support weight shift from standing before the first step.

The simulator starts the robot standing on both feet at rest, far from any point of a periodic
gait. The weight shift moves the CoM sideways towards the first stance foot (right) along a
smoothstep over ``duration_s``, both feet down, then the first step starts from the
measured outputs. Two tracking laws (``LaunchConfig.law``):

* ``OUTPUT_LINEARIZATION`` (default): the double-support output dynamics
  (:class:`~gaitlib.control.double_support.DoubleSupportDynamics`: CoM, pelvis attitude)
  inverted by damped least squares about the torques that hold the start pose statically;
* ``JOINT_PD``: joint PD to joint targets interpolated towards an IK pose (Newton iterations
  on the design model) plus those torques.

Measured failures that shaped it: ``docs/decisions/0011-launch.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pinocchio as pin

from gaitlib.control import settings as s
from gaitlib.control.double_support import DoubleSupportDynamics
from gaitlib.control.placement import smoothstep
from gaitlib.control.tracking import Tracking
from gaitlib.model.cassie import CassieModel
from gaitlib.units import CONTROL_PERIOD_S

__all__ = ["LaunchConfig", "LaunchPlan", "launch_torques", "plan_launch"]


@dataclass(frozen=True)
class LaunchConfig:
    """Settings of the double-support weight shift before the first step."""

    SECTION: ClassVar[str] = "launch"

    duration_s: float = s.number(
        0.8, "length of the weight shift (0: start stepping at once) [s]", low=0.0, high=10.0
    )
    com_offset_m: float = s.number(
        0.07,
        "lateral CoM offset from the right foot, toward the left, at its end [m]",
        low=-0.3,
        high=0.3,
        low_open=True,
        high_open=True,
    )
    com_forward_m: float = s.number(
        0.0, "CoM ahead of the right foot's contact point at its end [m]", low=-0.3, high=0.3
    )
    pitch_to_gait: bool = s.flag(False, "also pitch the pelvis to the first step's start")
    law: Tracking = s.choice(Tracking.OUTPUT_LINEARIZATION, "how the shift is tracked")
    output_damping: float = s.number(0.3, "λ of the damped least squares", low=0.0)
    ki_per_s3: float = s.number(300.0, "integral gain on the CoM height [1/s³]", low=0.0)
    kp_per_s2: float = s.number(100.0, "output stiffness [1/s²]", low=0.0)
    kd_per_s: float = s.number(20.0, "output damping [1/s]", low=0.0)
    joint_kp_Nm_per_rad: tuple[float, ...] = s.numbers(
        (400.0, 400.0, 600.0, 800.0, 400.0),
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
    shift_first_step: bool = s.flag(
        False, "shift the whole first step onto the measured outputs, not only α₀, α₁"
    )

    def __post_init__(self) -> None:
        s.validate(self)


@dataclass(frozen=True, eq=False)
class LaunchPlan:
    """One weight shift.

    Attributes:
        t_start_s, t_end_s: Its start and end time [s].
        y_start, y_end: Double-support outputs (CoM xyz [m], roll, pitch, yaw [rad]) at the
            start and the wanted ones at the end.
        q_start: Actuated joint angles at the start (10,) [rad].
        q_shift: Joint change to the IK pose of ``y_end`` (10,) [rad].
        hold: Actuator torques that hold the start pose statically (10,) [N·m].
        integral: Running integral of the output error (6,), updated by
            :func:`launch_torques` [m·s, rad·s].
    """

    t_start_s: float
    t_end_s: float
    y_start: np.ndarray
    y_end: np.ndarray
    q_start: np.ndarray
    q_shift: np.ndarray
    hold: np.ndarray
    integral: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def phase(self, t: float) -> float:
        return (t - self.t_start_s) / (self.t_end_s - self.t_start_s)


def plan_launch(
    robot: CassieModel,
    dynamics: DoubleSupportDynamics,
    config: LaunchConfig,
    first_pitch_rad: float,
    q: np.ndarray,
    v: np.ndarray,
    t0: float,
) -> LaunchPlan:
    """Targets of the weight shift from the measured state ``(q, v)`` at ``t0``."""
    y0, _, A, b, feet = dynamics.evaluate(q, v * 0.0)
    hold = np.linalg.lstsq(A, -b, rcond=1e-8)[0]
    target = y0.copy()
    right, left = feet[1], feet[0]
    toward_left = math.copysign(1.0, left[1] - right[1])
    target[1] = right[1] + toward_left * config.com_offset_m
    target[0] = right[0] + config.com_forward_m
    if config.pitch_to_gait:
        target[4] = first_pitch_rad
    # Newton iterations of the double-support IK, on the design model (kinematics only).
    q_end = q.copy()
    zero = np.zeros_like(v)
    for _ in range(8):
        error = target - dynamics.evaluate(q_end, zero)[0]
        if np.abs(error).max() < 1e-5:
            break
        q_end = pin.integrate(robot.pinocchio, q_end, dynamics.joint_shift(q_end, zero, error))
    act = robot.actuator_indices
    q_joints = q[7:][act - 6]
    return LaunchPlan(
        t_start_s=t0,
        t_end_s=t0 + config.duration_s,
        y_start=y0,
        y_end=target,
        q_start=q_joints,
        q_shift=q_end[7:][act - 6] - q_joints,
        hold=hold,
    )


def launch_torques(
    plan: LaunchPlan,
    dynamics: DoubleSupportDynamics,
    config: LaunchConfig,
    actuator_indices: np.ndarray,
    joint_gains: tuple[np.ndarray, np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    s: float,
) -> np.ndarray:
    """Joint torques (10,) [N·m] of the weight shift at phase ``s`` (not clipped)."""
    T = plan.t_end_s - plan.t_start_s
    w, dw, ddw = smoothstep(s)
    if config.law is Tracking.OUTPUT_LINEARIZATION:
        y0, y1 = plan.y_start, plan.y_end
        y, dy, A, b, _ = dynamics.evaluate(q, v)
        error = y - (y0 + w * (y1 - y0))
        error[5] = (error[5] + math.pi) % (2 * math.pi) - math.pi  # yaw wraps
        rate_error = dy - (y1 - y0) * dw / T
        plan.integral[2] += error[2] * CONTROL_PERIOD_S  # CoM height only
        ydd = (y1 - y0) * ddw / T**2 - config.kp_per_s2 * error
        ydd -= config.kd_per_s * rate_error + config.ki_per_s3 * plan.integral
        lam = config.output_damping
        H = A.T @ A + lam**2 * np.eye(A.shape[1])
        return plan.hold + np.linalg.solve(H, A.T @ (ydd - b - A @ plan.hold))
    kp, kd = joint_gains
    act = actuator_indices
    q_target = plan.q_start + w * plan.q_shift
    rate_target = plan.q_shift * dw / T
    return plan.hold + kp * (q_target - q[7:][act - 6]) + kd * (rate_target - v[act])
