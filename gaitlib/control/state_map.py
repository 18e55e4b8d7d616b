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
import operator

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
        self._nq, self._nv = robot.nq, robot.nv
        self._joints = operator.itemgetter(*self.joint_names)  # one call for every joint

    def design_state(self, state: RobotState) -> tuple[np.ndarray, np.ndarray] | None:
        """``(q (21,), v (20,))`` of ``state``, or ``None`` if the state is not usable.

        The returned arrays are fresh (two views of one new buffer).
        """
        try:
            joints = self._joints(state.joint_position_rad)
            rates = self._joints(state.joint_velocity_radps)
            w, x, y, z = (float(c) for c in state.pelvis_quaternion_in_world)
            p = np.asarray(state.pelvis_position_in_world_m, dtype=float)
            vx, vy, vz = (float(c) for c in state.pelvis_linear_velocity_in_world_mps)
            omega = np.asarray(state.pelvis_angular_velocity_in_pelvis_radps, dtype=float)
        except (KeyError, TypeError, ValueError, AttributeError):
            return None
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        if not (math.isfinite(norm) and abs(norm - 1.0) < _QUATERNION_NORM_TOLERANCE):
            return None
        state_vector = np.empty(self._nq + self._nv)
        q, v = state_vector[: self._nq], state_vector[self._nq :]
        q[0:3] = p
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        q[3:7] = (x, y, z, w)  # Pinocchio: x y z w
        q[7:] = joints
        # Pelvis-frame linear velocity Rᵀ v_world (R of quaternion_wxyz_to_matrix, unrolled).
        r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
        r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
        r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
        v[0:3] = (
            r00 * vx + r10 * vy + r20 * vz,
            r01 * vx + r11 * vy + r21 * vz,
            r02 * vx + r12 * vy + r22 * vz,
        )
        v[3:6] = omega
        v[6:] = rates
        if not np.isfinite(state_vector).all():
            return None
        return q, v
