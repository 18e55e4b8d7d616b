"""The simulator's side of the robot interface: states out and torques in, in the robot's
conventions (Agility's), for whatever MuJoCo model is loaded.

A loaded model measures its joints in its own conventions (``cassie.conventions``, derived
against the design model); the robot's (:func:`gaitlib.robot.agility_conventions`) are composed
with them once, so each tick is one affine map per joint:

    q_robot = sign · qpos + offset,    v_robot = sign · qvel,
    ctrl = k · u_robot,   k = sign_model · sign_robot · gear_robot / gear_model

for a motor-side torque ``u_robot`` of the robot's motor and the model's actuator of the same
name (gaitlib's toe actuator drives its foot crank, which moves the foot 1:1). On gaitlib's own
model the loaded conventions are the identity, so ``q_robot`` is Agility's reading of the
design angle and the controller's :class:`~gaitlib.control.state_map.StateMap` maps it back
exactly (to rounding).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from gaitlib.control.interface import NamedValues, RobotState
from gaitlib.robot.conventions import RobotConventions, agility_conventions
from gaitlib.sim.errors import SimulationError
from gaitlib.sim.model import MujocoCassie

__all__ = ["ModelPort", "RobotIO"]


class ModelPort:
    """The maps between one MuJoCo model's coordinates and a robot's conventions.

    Args:
        model: The compiled model (the robot alone or a world around it).
        cassie: The loaded robot (its conventions relative to the design model).
        robot: The robot's conventions (default: Agility's).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        cassie: MujocoCassie,
        robot: RobotConventions | None = None,
    ) -> None:
        self.robot = robot or agility_conventions()
        self.composed = self.robot.composed_with(cassie.conventions, f"{self.robot.name}@model")
        joints = self.composed.joints
        self.joint_names = tuple(j.name for j in joints)
        self.qadr = np.array([model.joint(j.name).qposadr[0] for j in joints], dtype=int)
        self.dadr = np.array([model.joint(j.name).dofadr[0] for j in joints], dtype=int)
        self.sign = np.array([j.sign for j in joints], dtype=float)
        self.offset = np.array([j.offset_rad for j in joints])
        index = {name: i for i, name in enumerate(self.joint_names)}
        self.motor_names = self.robot.motor_names
        self.motor_joint = np.array([index[m.joint] for m in self.robot.motors], dtype=int)
        self.motor_gear = np.array([m.gear for m in self.robot.motors])
        self.actuator = {}
        gain = []
        for m in self.robot.motors:
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, m.name)
            if aid < 0:
                raise SimulationError(f"the model has no actuator {m.name!r} for the robot's motor")
            joint = mujoco.mj_id2name(
                model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[aid, 0]
            )
            sign_model = cassie.conventions.joint(joint).sign
            sign_robot = self.robot.joint(m.joint).sign
            gain.append(sign_model * sign_robot * m.gear / float(model.actuator_gear[aid, 0]))
            self.actuator[m.name] = aid
        self.ctrl_per_motor_torque = dict(zip(self.motor_names, gain, strict=True))

    # --- joints -------------------------------------------------------------------------------
    def robot_positions(self, qpos: np.ndarray) -> np.ndarray:
        """Robot joint angles [rad] (in :attr:`joint_names` order) of a model ``qpos``."""
        return self.sign * qpos[self.qadr] + self.offset

    def robot_velocities(self, qvel: np.ndarray) -> np.ndarray:
        return self.sign * qvel[self.dadr]

    def model_positions(self, q_robot: Mapping[str, float]) -> dict[str, float]:
        """Model joint angles [rad] by name of robot angles (names missing in either skip)."""
        return self.composed.positions_to_design(q_robot)

    def model_velocities(self, v_robot: Mapping[str, float]) -> dict[str, float]:
        return self.composed.rates_to_design(v_robot)

    # --- motors -------------------------------------------------------------------------------
    def ctrl_of(self, name: str, motor_torque_Nm: float) -> float:
        """The model's ``ctrl`` for the robot's motor-side torque [N·m] of motor ``name``."""
        return self.ctrl_per_motor_torque[name] * motor_torque_Nm

    def robot_torque_of(self, name: str, ctrl: float) -> float:
        """The robot's motor-side torque [N·m] that the model's ``ctrl`` of ``name`` is."""
        return ctrl / self.ctrl_per_motor_torque[name]


class RobotIO:
    """Reads a :class:`RobotState` (with the scenario's noise) and applies motor torques.

    Args:
        world: The compiled world (robot first: it owns ``qpos[0:7]`` and ``qvel[0:6]``).
        cassie: The loaded robot.
        noise: The scenario's sensor noise (:class:`gaitlib.sim.scenario.SensorNoise`).
        rng: Random generator of the noise.
        robot: The robot's conventions (default: Agility's).
    """

    def __init__(self, world, cassie: MujocoCassie, noise, rng, robot=None) -> None:
        m = world.model
        port = self.port = ModelPort(m, cassie, robot)
        self._names = tuple(port.joint_names)
        self._motor_names = tuple(port.motor_names)
        self._index = {name: i for i, name in enumerate(self._names)}
        self._motor_index = {name: i for i, name in enumerate(self._motor_names)}
        self._data = world.data
        self._qpos, self._qvel = world.data.qpos, world.data.qvel  # cached views
        self._noise = noise
        self._noisy = noise.any  # the noise is frozen: its any() (a generator) taken once
        self._rng = rng
        self._ctrl = world.data.ctrl
        self._gain = port.ctrl_per_motor_torque
        self._actuator = port.actuator
        self._low = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 0], -np.inf)
        self._high = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 1], np.inf)
        # One gather per step: qpos[0:7] then the joints, qvel[0:6] then the joints.
        k = len(self._names)
        self._qpos_at = np.r_[0:7, port.qadr]
        self._qvel_at = np.r_[0:6, port.dadr]
        self._joints = slice(7, 7 + k), slice(6, 6 + k)
        # The motors' readings from the robot joints: gear · q[motor_joint].
        self._motor_at = np.asarray(port.motor_joint, dtype=np.intp)
        # apply(): ctrl[actuator] = clip(k · u) for the robot's motors in their order.
        self._ctrl_at = np.array([port.actuator[n] for n in self._motor_names], dtype=np.intp)
        self._ctrl_gain = np.array([self._gain[n] for n in self._motor_names])
        self._ctrl_low, self._ctrl_high = self._low[self._ctrl_at], self._high[self._ctrl_at]

    def read(self) -> RobotState:
        """The state now, in the robot's conventions (joint and motor readings as
        :class:`~gaitlib.control.interface.NamedValues`)."""
        n, rng, port = self._noise, self._rng, self.port
        qpos, qvel = self._qpos[self._qpos_at], self._qvel[self._qvel_at]  # fresh arrays
        p, quat, lin, omega = qpos[0:3], qpos[3:7], qvel[0:3], qvel[3:6]
        q_model, v_model = qpos[self._joints[0]], qvel[self._joints[1]]
        if self._noisy:  # drawn in the model's coordinates, in the same order as before conventions
            k = len(q_model)
            if n.joint_position_rad > 0:
                q_model = q_model + rng.normal(0, n.joint_position_rad, k)
            if n.joint_velocity_radps > 0:
                v_model = v_model + rng.normal(0, n.joint_velocity_radps, k)
            if n.pelvis_position_m > 0:
                p += rng.normal(0, n.pelvis_position_m, 3)
            if n.pelvis_orientation_rad > 0:
                mujoco.mju_quatIntegrate(quat, rng.normal(0, n.pelvis_orientation_rad, 3), 1.0)
            if n.pelvis_linear_velocity_mps > 0:
                lin += rng.normal(0, n.pelvis_linear_velocity_mps, 3)
            if n.pelvis_angular_velocity_radps > 0:
                omega += rng.normal(0, n.pelvis_angular_velocity_radps, 3)
        q = port.sign * q_model + port.offset
        v = port.sign * v_model
        motor = port.motor_gear * q[self._motor_at], port.motor_gear * v[self._motor_at]
        names, motors = self._names, self._motor_names
        return RobotState(
            float(self._data.time),
            NamedValues(names, q, self._index),
            NamedValues(names, v, self._index),
            p,
            quat,
            lin,
            omega,
            NamedValues(motors, motor[0], self._motor_index),
            NamedValues(motors, motor[1], self._motor_index),
        )

    def apply(self, torques: Mapping[str, float]) -> None:
        """Set ``ctrl`` from the robot's motor-side torques [N·m] by actuator name (clipped to
        the model's limits; missing motors get 0).

        Raises:
            SimulationError: an unknown actuator name or a non-finite torque.
        """
        ctrl = self._ctrl
        if type(torques) is NamedValues and torques.names == self._motor_names:
            values = torques.array  # every motor, in the robot's order: one vector op
            if math.isfinite(values @ self._ctrl_gain * 0.0):  # NaN for any NaN or ±inf
                ctrl[:] = 0.0
                ctrl[self._ctrl_at] = np.minimum(
                    np.maximum(self._ctrl_gain * values, self._ctrl_low), self._ctrl_high
                )
                return
        ctrl[:] = 0.0
        for name, value in torques.items():
            i = self._actuator.get(name)
            if i is None:
                raise SimulationError(
                    f"the controller returned a torque for unknown actuator {name!r}"
                )
            if not math.isfinite(value):
                raise SimulationError(
                    f"the controller returned a non-finite torque for {name!r}: {value}"
                )
            ctrl[i] = min(max(self._gain[name] * value, self._low[i]), self._high[i])
