"""The measured robot state in the design model's coordinates.

The simulator (and the robot) report joint angles by Agility joint name and the pelvis pose and
twist (:class:`~gaitlib.control.interface.RobotState`). The design model (Pinocchio free-flyer
layout, ``nq = 21``, ``nv = 20``) has the same joint names and zeros for its 14 leg joints
(hip roll, hip yaw, hip pitch, knee, shin = knee spring, tarsus, foot per leg) and the pelvis as
its base. What does not carry over:

* the **heel springs** are welded in the design model (their closure is rigid); their measured
  deflection is not folded into the design coordinates. It is still visible in the tarsus angle
  (the tarsus turns when the heel spring bends), so the outputs are computed from the real
  tarsus; only the closure row of the constraint Jacobian ignores it.
* the rods and foot crank have no design coordinates and are ignored.
* the base velocity: the state gives the pelvis linear velocity in the world and its angular
  velocity in the pelvis frame; Pinocchio's free-flyer wants both in the pelvis frame.

:meth:`StateMap.design_state` returns ``None`` (it never raises) when the state is unusable:
a missing joint, a non-finite number or a quaternion far from unit norm.
"""

from __future__ import annotations

import math

import numpy as np

from gaitlib.control.interface import RobotState
from gaitlib.model.cassie import CassieModel

__all__ = ["StateMap", "quaternion_wxyz_to_matrix"]

_QUATERNION_NORM_TOLERANCE = 0.1


def quaternion_wxyz_to_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``w x y z`` (normalised here)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


class StateMap:
    """Maps a :class:`RobotState` onto the design model's ``(q, v)`` (Pinocchio layout).

    Args:
        robot: The design model.
    """

    def __init__(self, robot: CassieModel) -> None:
        self.joint_names = robot.joint_names
        self._q = np.zeros(robot.nq)
        self._v = np.zeros(robot.nv)

    def design_state(self, state: RobotState) -> tuple[np.ndarray, np.ndarray] | None:
        """``(q (21,), v (20,))`` of ``state``, or ``None`` if the state is not usable.

        The returned arrays are fresh copies.
        """
        try:
            position, rate = state.joint_position_rad, state.joint_velocity_radps
            joints = [position[name] for name in self.joint_names]
            rates = [rate[name] for name in self.joint_names]
            w, x, y, z = (float(c) for c in state.pelvis_quaternion_in_world)
            p = np.asarray(state.pelvis_position_in_world_m, dtype=float)
            v_world = np.asarray(state.pelvis_linear_velocity_in_world_mps, dtype=float)
            omega = np.asarray(state.pelvis_angular_velocity_in_pelvis_radps, dtype=float)
        except (KeyError, TypeError, ValueError, AttributeError):
            return None
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        if not (math.isfinite(norm) and abs(norm - 1.0) < _QUATERNION_NORM_TOLERANCE):
            return None
        q, v = self._q, self._v
        q[0:3] = p
        q[3:7] = (x / norm, y / norm, z / norm, w / norm)  # Pinocchio: x y z w
        q[7:] = joints
        R = quaternion_wxyz_to_matrix(w, x, y, z)
        v[0:3] = R.T @ v_world
        v[3:6] = omega
        v[6:] = rates
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return None
        return q.copy(), v.copy()
