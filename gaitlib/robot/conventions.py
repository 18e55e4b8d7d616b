"""A robot's coordinate conventions relative to the design model's, as data.

The design model (:mod:`gaitlib.model.cassie`, and gaitlib's MuJoCo model generated from the same
SDF) measures every joint from the SDF's zero, about the SDF's axis. A robot (Agility's Cassie,
its state messages and its MuJoCo model) names the same joints but may measure them from another
zero and about the opposite axis. For every 1-DoF joint the map is affine::

    q_robot = sign · q_design + offset_rad        [rad]
    v_robot = sign · v_design                     [rad/s]
    tau_design = sign · tau_robot                 [N·m]  (joint side)

and for every ball joint ``quat_robot = offset ⊗ quat_design`` (``w x y z``). Motors are listed
in the robot's actuator order with their gear: motor-side position = ``gear · q_robot`` and
joint-side torque = ``gear · motor torque``. The pelvis is either one free joint or three slides
(x, y, z) then a ball; both store ``x y z`` [m] then the quaternion ``w x y z`` in ``qpos``.

:func:`agility_conventions` returns Agility's conventions, read from ``agility_cassie.toml``
next to this module. That file is *derived*, never typed in: :func:`gaitlib.robot.derive.
derive_conventions` matches the body frames of Agility's MJCF against gaitlib's model and
:func:`gaitlib.sim.model.write_conventions` writes it (see docs/simulation.md).

This module needs only NumPy: the controller imports it.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from functools import cache
from pathlib import Path

import numpy as np

from gaitlib.errors import ConfigError, ModelError

__all__ = [
    "AGILITY_CONVENTIONS_FILE",
    "BallConvention",
    "JointConvention",
    "MotorConvention",
    "PelvisJoint",
    "RobotConventions",
    "agility_conventions",
    "design_conventions",
]

AGILITY_CONVENTIONS_FILE = Path(__file__).with_name("agility_cassie.toml")
SCHEMA = "gaitlib.robot.conventions"
SCHEMA_VERSION = 1


class PelvisJoint(Enum):
    """How a MuJoCo model moves its pelvis; ``qpos`` holds ``x y z w x y z`` either way."""

    FREE = "free"
    SLIDES_BALL = "slides+ball"


@dataclass(frozen=True)
class JointConvention:
    """One 1-DoF joint: ``q_robot = sign · q_design + offset_rad``.

    Attributes:
        name: Joint name (Agility's, the same in both models, e.g. ``left-knee``).
        sign: +1 if the robot's axis is the design's, -1 if it is opposite.
        offset_rad: The robot's reading when the design angle is 0 [rad].
    """

    name: str
    sign: int
    offset_rad: float

    def __post_init__(self) -> None:
        if self.sign not in (1, -1):
            raise ConfigError(f"{self.name}.sign", self.sign, "+1 or -1")
        if not math.isfinite(self.offset_rad):
            raise ConfigError(f"{self.name}.offset_rad", self.offset_rad, "a finite angle [rad]")

    def to_robot(self, q_design: float) -> float:
        """Robot angle [rad] of a design angle [rad]."""
        return self.sign * q_design + self.offset_rad

    def to_design(self, q_robot: float) -> float:
        """Design angle [rad] of a robot angle [rad]."""
        return self.sign * (q_robot - self.offset_rad)


@dataclass(frozen=True)
class BallConvention:
    """One ball joint: ``quat_robot = offset ⊗ quat_design``.

    Attributes:
        name: Joint name (e.g. ``left-achilles-rod``).
        offset_quaternion_wxyz: Unit quaternion ``w x y z`` (4,).
    """

    name: str
    offset_quaternion_wxyz: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        norm = float(np.linalg.norm(self.offset_quaternion_wxyz))
        if len(self.offset_quaternion_wxyz) != 4 or abs(norm - 1.0) > 1e-9:
            raise ConfigError(
                f"{self.name}.offset_quaternion_wxyz", self.offset_quaternion_wxyz, "a unit w x y z"
            )


@dataclass(frozen=True)
class MotorConvention:
    """One motor, in the robot's actuator order.

    Attributes:
        name: Actuator name (``left-knee``).
        joint: The robot joint it moves (``left-knee``; the toe motor moves ``left-foot``).
        gear: Motor turns per joint turn [-]: motor angle = ``gear · q_robot``, joint torque =
            ``gear · motor torque``.
    """

    name: str
    joint: str
    gear: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gear) and self.gear > 0):
            raise ConfigError(f"{self.name}.gear", self.gear, "a finite number > 0")


def _quat_mul(a, b) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


@dataclass(frozen=True)
class RobotConventions:
    """A robot's conventions relative to the design model (see the module doc).

    Attributes:
        name: What they describe (``agility-cassie``, ``design``).
        joints: Every 1-DoF joint, in the robot's qpos order.
        balls: Every ball joint below the pelvis (the achilles rods).
        motors: Every motor, in the robot's actuator order.
        pelvis: How the robot's MuJoCo model moves the pelvis.
        quaternion_order: Order of the pelvis quaternion in states and qpos (``wxyz``).
        source: Where they were derived from (file, SHA-256), for the record.
    """

    name: str
    joints: tuple[JointConvention, ...]
    motors: tuple[MotorConvention, ...]
    balls: tuple[BallConvention, ...] = ()
    pelvis: PelvisJoint = PelvisJoint.FREE
    quaternion_order: str = "wxyz"
    source: str = ""

    def __post_init__(self) -> None:
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise ConfigError("joints", names, "each joint once")
        if self.quaternion_order != "wxyz":
            raise ConfigError("quaternion_order", self.quaternion_order, "'wxyz'")
        missing = [m.joint for m in self.motors if m.joint not in names]
        if missing:
            raise ConfigError("motors", missing, "motors on joints listed in joints")
        object.__setattr__(self, "_by_name", {j.name: j for j in self.joints})

    # --- lookups ------------------------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def motor_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.motors)

    def joint(self, name: str) -> JointConvention:
        """The convention of joint ``name``.

        Raises:
            ModelError: no such joint.
        """
        try:
            return self._by_name[name]  # type: ignore[attr-defined]
        except KeyError:
            raise ModelError(
                f"no joint {name!r} in conventions {self.name!r}", field=name
            ) from None

    def ball(self, name: str) -> BallConvention:
        for ball in self.balls:
            if ball.name == name:
                return ball
        raise ModelError(f"no ball joint {name!r} in conventions {self.name!r}", field=name)

    # --- maps ---------------------------------------------------------------------------------
    def positions_to_robot(self, q_design: Mapping[str, float]) -> dict[str, float]:
        """Robot angles [rad] by joint name of design angles (joints missing from either skip)."""
        return {j.name: j.to_robot(q_design[j.name]) for j in self.joints if j.name in q_design}

    def positions_to_design(self, q_robot: Mapping[str, float]) -> dict[str, float]:
        """Design angles [rad] by joint name of robot angles."""
        return {j.name: j.to_design(q_robot[j.name]) for j in self.joints if j.name in q_robot}

    def rates_to_robot(self, v_design: Mapping[str, float]) -> dict[str, float]:
        """Robot rates [rad/s] of design rates."""
        return {j.name: j.sign * v_design[j.name] for j in self.joints if j.name in v_design}

    def rates_to_design(self, v_robot: Mapping[str, float]) -> dict[str, float]:
        """Design rates [rad/s] of robot rates."""
        return {j.name: j.sign * v_robot[j.name] for j in self.joints if j.name in v_robot}

    def ball_to_robot(self, name: str, quat_design_wxyz) -> np.ndarray:
        """Robot quaternion ``w x y z`` of ball joint ``name`` from its design quaternion."""
        return _quat_mul(self.ball(name).offset_quaternion_wxyz, quat_design_wxyz)

    def ball_to_design(self, name: str, quat_robot_wxyz) -> np.ndarray:
        w, x, y, z = self.ball(name).offset_quaternion_wxyz
        return _quat_mul((w, -x, -y, -z), quat_robot_wxyz)

    def motor_torques_to_design(self, motor_Nm: Mapping[str, float]) -> dict[str, float]:
        """Design joint-side torques [N·m] by motor name from robot motor-side torques [N·m]."""
        return {
            m.name: self.joint(m.joint).sign * m.gear * motor_Nm[m.name]
            for m in self.motors
            if m.name in motor_Nm
        }

    def motor_torques_to_robot(self, joint_Nm: Mapping[str, float]) -> dict[str, float]:
        """Robot motor-side torques [N·m], in the robot's actuator order, from design
        joint-side torques [N·m] by motor name (motors missing from ``joint_Nm`` get 0)."""
        return {
            m.name: self.joint(m.joint).sign * joint_Nm.get(m.name, 0.0) / m.gear
            for m in self.motors
        }

    def composed_with(self, inner: RobotConventions, name: str) -> RobotConventions:
        """The conventions of ``self`` read from ``inner``'s coordinates:
        ``q_self = self(inner⁻¹(q_inner))`` (joints of both only)."""
        joints = []
        for j in self.joints:
            if j.name not in inner._by_name:  # type: ignore[attr-defined]
                continue
            i = inner.joint(j.name)
            sign = j.sign * i.sign
            joints.append(JointConvention(j.name, sign, j.offset_rad - sign * i.offset_rad))
        kept = {j.name for j in joints}
        motors = tuple(m for m in self.motors if m.joint in kept)
        return RobotConventions(name, tuple(joints), motors, (), self.pelvis, source=self.source)

    # --- file ---------------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The conventions as TOML text (deterministic)."""
        lines = [
            "# Derived by gaitlib.sim.model.write_conventions: do not edit by hand.",
            "# q_robot = sign * q_design + offset_rad; motor angle = gear * q_robot.",
            f'schema = "{SCHEMA}"',
            f"schema_version = {SCHEMA_VERSION}",
            f'name = "{self.name}"',
            f'pelvis = "{self.pelvis.value}"',
            f'quaternion_order = "{self.quaternion_order}"',
            f'source = "{self.source}"',
        ]
        for j in self.joints:
            lines += ["", "[[joints]]", f'name = "{j.name}"', f"sign = {j.sign}"]
            lines.append(f"offset_rad = {j.offset_rad!r}")
        for b in self.balls:
            quat = ", ".join(repr(float(c)) for c in b.offset_quaternion_wxyz)
            lines += ["", "[[balls]]", f'name = "{b.name}"', f"offset_quaternion_wxyz = [{quat}]"]
        for m in self.motors:
            lines += ["", "[[motors]]", f'name = "{m.name}"', f'joint = "{m.joint}"']
            lines.append(f"gear = {m.gear!r}")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_toml(cls, path: Path | str) -> RobotConventions:
        """Read a conventions file written by :meth:`to_toml`.

        Raises:
            ModelError: the file is missing, not TOML, of another schema version, or invalid.
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as err:
            raise ModelError(f"cannot read the conventions ({err})", path) from err
        if data.get("schema") != SCHEMA or data.get("schema_version") != SCHEMA_VERSION:
            raise ModelError(
                f"expected schema {SCHEMA} version {SCHEMA_VERSION}, found "
                f"{data.get('schema')} version {data.get('schema_version')}",
                path,
                "schema",
            )
        try:
            return cls(
                name=data["name"],
                joints=tuple(JointConvention(**j) for j in data.get("joints", [])),
                balls=tuple(
                    BallConvention(b["name"], tuple(b["offset_quaternion_wxyz"]))
                    for b in data.get("balls", [])
                ),
                motors=tuple(MotorConvention(**m) for m in data.get("motors", [])),
                pelvis=PelvisJoint(data["pelvis"]),
                quaternion_order=data["quaternion_order"],
                source=data.get("source", ""),
            )
        except (KeyError, TypeError, ValueError) as err:
            raise ModelError(f"malformed conventions ({err})", path) from err


@cache
def agility_conventions() -> RobotConventions:
    """Agility's Cassie conventions (joint zeros and signs of its state messages and MJCF)."""
    return RobotConventions.from_toml(AGILITY_CONVENTIONS_FILE)


def design_conventions(like: RobotConventions | None = None) -> RobotConventions:
    """The identity: the design model's own conventions (joints and motors of ``like``,
    Agility's by default)."""
    like = like or agility_conventions()
    return RobotConventions(
        "design",
        tuple(JointConvention(j.name, 1, 0.0) for j in like.joints),
        like.motors,
        tuple(BallConvention(b.name, (1.0, 0.0, 0.0, 0.0)) for b in like.balls),
        PelvisJoint.FREE,
        source="identity",
    )
