"""What a runtime controller is: the interface between gaitlib's controllers and any simulator.

A controller is an object with two methods (a :class:`typing.Protocol`, so no base class is
needed):

* ``reset(state)`` once, before the first tick, with the initial measured state;
* ``step(state, t)`` every control tick (0.5 ms on Cassie), returning motor torques.

A controller that walks on command also implements :class:`Commandable`: the simulator calls
``set_command(speed_mps)`` before every ``step`` with the scenario's commanded forward speed
relative to the surface under the robot.

The state is a :class:`RobotState` **in the robot's conventions** (Agility's Cassie: its state
messages and its MuJoCo model), whatever model a simulator runs: joint positions and velocities
by joint name (``left-knee``) measured from Agility's zeros about Agility's axes, motor positions
and velocities by actuator name on the motor side, and the pelvis pose and twist. Torques are
returned by actuator name (``left-hip-roll``, ``left-hip-yaw``, ``left-hip-pitch``,
``left-knee``, ``left-foot``, and ``right-…``) on the **motor side** [N·m], positive about
Agility's joint axis: the joint torque is the gear ratio times this value. The simulator clips
them to the motor limits and treats missing names as 0. The table of every quantity is in
``docs/controller.md`` ("The robot interface"); the map onto the design model's coordinates is
:class:`gaitlib.control.state_map.StateMap` with :mod:`gaitlib.robot.conventions`.

The mappings may be :class:`NamedValues`, a read-only mapping over one array (what the
simulator hands out and the walking controller returns): a reader that knows its names' order
takes the array whole (:meth:`NamedValues.take`) instead of one look-up per name.

This module imports nothing from gaitlib: controllers depend on it, never the other way.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


class NamedValues(Mapping[str, float]):
    """A read-only mapping of names to the floats of one array, in a fixed order.

    Args:
        names: The names, in the array's order (a tuple shared by every mapping of a run).
        values: The values (n,); the mapping keeps it as :attr:`array` (do not change it
            afterwards).
        index: ``{name: position}`` of ``names`` (shared too; built if not given).

    Attributes:
        names: The names.
        array: The values, in the order of :attr:`names`.
    """

    __slots__ = ("_index", "array", "names")

    def __init__(
        self, names: tuple[str, ...], values: np.ndarray, index: dict[str, int] | None = None
    ) -> None:
        self.names = names
        self.array = values
        self._index = index if index is not None else {n: i for i, n in enumerate(names)}

    def __getitem__(self, name: str) -> float:
        return float(self.array[self._index[name]])

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __repr__(self) -> str:
        return f"NamedValues({dict(zip(self.names, self.array.tolist(), strict=True))})"

    def take(self, order: np.ndarray) -> np.ndarray:
        """The values at the positions ``order`` (a fresh array; see :meth:`positions`)."""
        return self.array[order]

    def positions(self, names: tuple[str, ...]) -> np.ndarray:
        """Positions of ``names`` in this mapping's order (``KeyError`` for a missing one)."""
        return np.array([self._index[n] for n in names], dtype=np.intp)


@dataclass(frozen=True)
class RobotState:
    """One measurement of the robot, as a controller receives it (possibly with sensor noise).

    Every quantity is in the robot's conventions (Agility's; see the module doc).

    Attributes:
        time_s: Simulation time of the measurement [s].
        joint_position_rad: Joint angles [rad] by joint name (1-DoF joints of the legs).
        joint_velocity_radps: Joint rates [rad/s] by joint name.
        pelvis_position_in_world_m: Pelvis (root body) origin in the world (3,) [m].
        pelvis_quaternion_in_world: Pelvis orientation, unit quaternion ``w x y z`` (4,).
        pelvis_linear_velocity_in_world_mps: Pelvis origin velocity in world axes (3,) [m/s].
        pelvis_angular_velocity_in_pelvis_radps: Pelvis angular velocity in pelvis axes (3,)
            [rad/s], what the IMU gyro measures.
        motor_position_rad: Rotor angles [rad] by actuator name: gear × the driven joint's
            angle (what MuJoCo's ``actuatorpos`` sensors of Agility's model report).
        motor_velocity_radps: Rotor rates [rad/s] by actuator name.
    """

    time_s: float
    joint_position_rad: Mapping[str, float]
    joint_velocity_radps: Mapping[str, float]
    pelvis_position_in_world_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pelvis_quaternion_in_world: np.ndarray = field(
        default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0])
    )
    pelvis_linear_velocity_in_world_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pelvis_angular_velocity_in_pelvis_radps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    motor_position_rad: Mapping[str, float] = field(default_factory=dict)
    motor_velocity_radps: Mapping[str, float] = field(default_factory=dict)


@runtime_checkable
class Controller(Protocol):
    """A runtime controller: ``reset`` once, then ``step`` every control tick."""

    def reset(self, state: RobotState) -> None:
        """Prepare for a run that starts in ``state``."""
        ...

    def step(self, state: RobotState, t: float) -> Mapping[str, float]:
        """Motor-side torques [N·m] by actuator name, for ``state`` measured at ``t`` [s]."""
        ...


@runtime_checkable
class Commandable(Protocol):
    """A controller that takes a commanded walking speed (optional, besides :class:`Controller`)."""

    def set_command(self, forward_speed_mps: float) -> None:
        """Walk forward at ``forward_speed_mps`` [m/s] relative to the surface under the robot."""
        ...
