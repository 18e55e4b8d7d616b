"""The measured robot state in the design model's coordinates, and torques back.

The simulator (and the robot) report joint angles by Agility joint name in Agility's
conventions, and the pelvis pose and twist (:class:`~gaitlib.control.interface.RobotState`).
The design model (Pinocchio free-flyer layout, ``nq = 21``, ``nv = 20``) has the same joint
names for its 14 leg joints (hip roll, hip yaw, hip pitch, knee, shin = knee spring, tarsus,
foot per leg) and the pelvis as its base, but its own zeros and axes: each joint is mapped with
the robot's conventions (:mod:`gaitlib.robot.conventions`, Agility's by default),
``q_design = sign · (q_robot − offset)``, ``v_design = sign · v_robot``. Torques go the other
way with :meth:`StateMap.robot_torques`. What does not carry over:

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
from collections.abc import Mapping

import numpy as np

from gaitlib.control.interface import NamedValues, RobotState
from gaitlib.model.cassie import CassieModel
from gaitlib.robot.conventions import RobotConventions, agility_conventions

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


def _floats(values) -> list[float] | map:
    """``values`` as floats (``tolist`` for a float array: ~10× faster than ``map(float)``)."""
    if type(values) is np.ndarray and values.dtype.char == "d":
        return values.tolist()
    return map(float, values)


class StateMap:
    """Maps a :class:`RobotState` onto the design model's ``(q, v)`` (Pinocchio layout).

    Args:
        robot: The design model.
        conventions: The robot's conventions (default: Agility's).
    """

    def __init__(self, robot: CassieModel, conventions: RobotConventions | None = None) -> None:
        self.conventions = conventions or agility_conventions()
        self.joint_names = robot.joint_names
        self._nq, self._nv = robot.nq, robot.nv
        self._joints = operator.itemgetter(*self.joint_names)  # one call for every joint
        mapped = [self.conventions.joint(name) for name in self.joint_names]
        self._sign = np.array([j.sign for j in mapped], dtype=float)
        self._offset = np.array([j.offset_rad for j in mapped])
        nq, nj = self._nq, len(self.joint_names)  # state vector: q (nq), then v (nv)
        self._array_slots = np.r_[0:3, 7:nq, nq + 3 : nq + 6, nq + 6 : nq + 6 + nj]
        self._float_slots = np.r_[3:7, nq : nq + 3]
        self._state_offset = np.zeros(nq + self._nv)
        self._state_offset[7:nq] = self._offset
        self._state_sign = np.ones(nq + self._nv)
        self._state_sign[7:nq] = self._state_sign[nq + 6 :] = self._sign
        self._zeros = np.zeros(nq + self._nv)
        self._seen_names: tuple[str, ...] | None = None
        self._seen_order = np.zeros(0, dtype=np.intp)
        self.actuator_names = robot.actuator_names
        gears = {a.joint: a.gear_ratio for a in robot.description.actuators}
        self._design_gear = np.array([gears[n] for n in self.actuator_names])
        motors = {m.name: m for m in self.conventions.motors}
        self._robot_motors = tuple(self.conventions.motor_names)
        self._robot_motor_index = {n: i for i, n in enumerate(self._robot_motors)}
        order = [self.actuator_names.index(n) for n in self._robot_motors]
        self._robot_order = np.array(order, dtype=int)
        self._torque_gain = np.array(
            [
                self.conventions.joint(motors[n].joint).sign * self._design_gear[i] / motors[n].gear
                for n, i in zip(self._robot_motors, order, strict=True)
            ]
        )

    def design_state(self, state: RobotState) -> tuple[np.ndarray, np.ndarray] | None:
        """``(q (21,), v (20,))`` of ``state``, or ``None`` if the state is not usable.

        The returned arrays are fresh (two views of one new buffer). Joint mappings that are
        :class:`~gaitlib.control.interface.NamedValues` are read with one gather each.
        """
        try:
            positions, rates = state.joint_position_rad, state.joint_velocity_radps
            if type(positions) is NamedValues and type(rates) is NamedValues:
                joints = positions.array[self._order(positions)]
                rates = rates.array[self._order(rates)]
            else:
                joints, rates = self._joints(positions), self._joints(rates)
            w, x, y, z = _floats(state.pelvis_quaternion_in_world)
            p = np.asarray(state.pelvis_position_in_world_m, dtype=float)
            vx, vy, vz = _floats(state.pelvis_linear_velocity_in_world_mps)
            omega = np.asarray(state.pelvis_angular_velocity_in_pelvis_radps, dtype=float)
            arrays = np.concatenate((p, joints, omega, rates))
        except (KeyError, TypeError, ValueError, AttributeError):
            return None
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        if not (math.isfinite(norm) and abs(norm - 1.0) < _QUATERNION_NORM_TOLERANCE):
            return None
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        # Pelvis-frame linear velocity Rᵀ v_world (R of quaternion_wxyz_to_matrix, unrolled).
        r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
        r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
        r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
        state_vector = np.empty(self._nq + self._nv)
        state_vector[self._array_slots] = arrays  # p, the joints, ω, the joint rates
        state_vector[self._float_slots] = (  # the quaternion (x y z w), Rᵀ v_world
            x,
            y,
            z,
            w,
            r00 * vx + r10 * vy + r20 * vz,
            r01 * vx + r11 * vy + r21 * vz,
            r02 * vx + r12 * vy + r22 * vz,
        )
        # q[7:] = sign · (q_robot − offset), v[6:] = sign · v_robot (the rest: − 0, · 1).
        state_vector -= self._state_offset
        state_vector *= self._state_sign
        if not math.isfinite(state_vector @ self._zeros):  # NaN for any NaN or ±inf
            return None
        return state_vector[: self._nq], state_vector[self._nq :]

    def _order(self, values: NamedValues) -> np.ndarray:
        """Positions of :attr:`joint_names` in ``values`` (cached per names tuple)."""
        if values.names is not self._seen_names:
            self._seen_order = values.positions(self.joint_names)
            self._seen_names = values.names
        return self._seen_order

    def robot_torques(self, design_motor_Nm: np.ndarray) -> NamedValues:
        """The robot's motor-side torques [N·m] by actuator name, in the robot's actuator order,
        from design motor-side torques (design actuator order, design signs, shape (10,))."""
        values = self._torque_gain * np.asarray(design_motor_Nm, dtype=float)[self._robot_order]
        return NamedValues(self._robot_motors, values, self._robot_motor_index)

    def design_torques(self, robot_motor_Nm: Mapping[str, float]) -> np.ndarray:
        """Design motor-side torques (10,) in design actuator order and signs from the robot's
        motor-side torques by actuator name (the inverse of :meth:`robot_torques`; missing
        motors are 0)."""
        values = np.array([float(robot_motor_Nm.get(n, 0.0)) for n in self._robot_motors])
        design = np.zeros(len(self.actuator_names))
        design[self._robot_order] = values / self._torque_gain
        return design

    def robot_state(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> RobotState:
        """The :class:`RobotState` (robot's conventions) of a design state ``(q (21,), v (20,))``:
        the inverse of :meth:`design_state` (joints the design model lacks are left out)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        x, y, z, w = q[3:7]
        R = quaternion_wxyz_to_matrix(w, x, y, z)
        joints = self._sign * q[7:] + self._offset
        rates = self._sign * v[6:]
        return RobotState(
            time_s=float(t),
            joint_position_rad=dict(zip(self.joint_names, joints.tolist(), strict=True)),
            joint_velocity_radps=dict(zip(self.joint_names, rates.tolist(), strict=True)),
            pelvis_position_in_world_m=q[0:3].copy(),
            pelvis_quaternion_in_world=np.array([w, x, y, z]),
            pelvis_linear_velocity_in_world_mps=R @ v[0:3],
            pelvis_angular_velocity_in_pelvis_radps=v[3:6].copy(),
        )
