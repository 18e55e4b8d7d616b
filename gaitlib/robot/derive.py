"""Derive a robot's conventions by matching its body frames against gaitlib's model.

Both models name their bodies and joints as Agility does. With the design model at its zero
(every hinge at 0, balls at identity, pelvis at the origin), the robot's joints are turned one by
one, parents first, so that each body's frame in the pelvis frame matches the design's: a hinge by
the angle, about its own axis, of the remaining rotation between the two frames of its child
body; a ball by that whole rotation. The robot's readings at that pose are the offsets; the dot
product of the two world axes of each hinge is its sign. What cannot be matched (positions, and
rotation about other axes) is the geometric difference of the two models, reported in
:class:`FrameAgreement`.

Joint and body names come from :mod:`gaitlib.sim.names`; this module needs MuJoCo, so the
controller never imports it (it reads the derived file through :mod:`gaitlib.robot.conventions`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from gaitlib.errors import ModelError
from gaitlib.robot.conventions import (
    BallConvention,
    JointConvention,
    MotorConvention,
    PelvisJoint,
    RobotConventions,
)

__all__ = ["FrameAgreement", "derive_conventions", "pelvis_joint"]

_AXIS_DOT_MIN = 0.99  # |cos| of the angle between two axes called the same (8°)
_SNAP_RAD = 1e-12  # offsets this small are zero (a model matched against itself)


@dataclass(frozen=True)
class FrameAgreement:
    """How well the robot's body frames match the design's once its joints are matched.

    Attributes:
        position_error_m: Origin distance [m] by body name.
        rotation_error_rad: Remaining rotation angle [rad] by body name.
        qpos_at_design_zero: The robot's ``qpos`` at the matched pose.
    """

    position_error_m: dict[str, float]
    rotation_error_rad: dict[str, float]
    qpos_at_design_zero: np.ndarray

    @property
    def worst_position_m(self) -> tuple[str, float]:
        name = max(self.position_error_m, key=self.position_error_m.get)
        return name, self.position_error_m[name]

    @property
    def worst_rotation_rad(self) -> tuple[str, float]:
        name = max(self.rotation_error_rad, key=self.rotation_error_rad.get)
        return name, self.rotation_error_rad[name]


def pelvis_joint(model: mujoco.MjModel, pelvis_body: str = "cassie-pelvis") -> PelvisJoint:
    """How ``model`` moves its pelvis: one free joint, or three slides then a ball.

    Raises:
        ModelError: anything else (the message says what was found).
    """
    body = model.body(pelvis_body)
    kinds = [int(model.jnt_type[body.jntadr[0] + k]) for k in range(int(body.jntnum[0]))]
    J = mujoco.mjtJoint
    if kinds == [J.mjJNT_FREE]:
        return PelvisJoint.FREE
    if kinds == [J.mjJNT_SLIDE] * 3 + [J.mjJNT_BALL]:
        return PelvisJoint.SLIDES_BALL
    names = {int(v): k for k, v in J.__members__.items()}
    found = ", ".join(names.get(k, str(k)) for k in kinds) or "no joint"
    raise ModelError(
        f"the pelvis must move on one freejoint, or on three slide joints (x, y, z) then one "
        f"ball joint; found {found}",
        field=pelvis_body,
    )


def _rel(data: mujoco.MjData, body: int, pelvis: int) -> tuple[np.ndarray, np.ndarray]:
    Rp = data.xmat[pelvis].reshape(3, 3)
    R = Rp.T @ data.xmat[body].reshape(3, 3)
    return Rp.T @ (data.xpos[body] - data.xpos[pelvis]), R


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q / np.linalg.norm(q)


def _angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def _zero_pelvis(model: mujoco.MjModel, qpos: np.ndarray, pelvis: int) -> None:
    adr = int(model.jnt_qposadr[model.body_jntadr[pelvis]])
    if model.jnt_type[model.body_jntadr[pelvis]] == mujoco.mjtJoint.mjJNT_FREE:
        qpos[adr : adr + 7] = (0, 0, 0, 1, 0, 0, 0)
    else:  # three slides then a ball
        qpos[adr + 3 : adr + 7] = (1, 0, 0, 0)


def derive_conventions(
    design: mujoco.MjModel,
    robot: mujoco.MjModel,
    name: str,
    source: str = "",
    pelvis_body: str = "cassie-pelvis",
) -> tuple[RobotConventions, FrameAgreement]:
    """The conventions of ``robot`` relative to ``design`` (see the module doc).

    Args:
        design: gaitlib's MuJoCo model (the design model's joint zeros and axes).
        robot: The other model; bodies and joints named as in ``design``.
        name: Name of the derived conventions.
        source: Where ``robot`` came from (recorded).
        pelvis_body: The root body of both.

    Raises:
        ModelError: a named hinge's axis is not (anti)parallel to the design's.
    """
    d_data, r_data = mujoco.MjData(design), mujoco.MjData(robot)
    d_pelvis, r_pelvis = design.body(pelvis_body).id, robot.body(pelvis_body).id
    d_data.qpos[:] = design.qpos0
    for j in range(design.njnt):
        if design.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            d_data.qpos[design.jnt_qposadr[j]] = 0.0
    _zero_pelvis(design, d_data.qpos, d_pelvis)
    mujoco.mj_kinematics(design, d_data)
    qpos = robot.qpos0.copy()
    _zero_pelvis(robot, qpos, r_pelvis)
    joints, balls = [], []
    body_names = []
    for b in range(1, robot.nbody):
        body = mujoco.mj_id2name(robot, mujoco.mjtObj.mjOBJ_BODY, b)
        if body is None or mujoco.mj_name2id(design, mujoco.mjtObj.mjOBJ_BODY, body) < 0:
            continue
        if robot.body_rootid[b] != r_pelvis:
            continue
        body_names.append(body)
        for k in range(int(robot.body_jntnum[b])):
            j = int(robot.body_jntadr[b]) + k
            kind = int(robot.jnt_type[j])
            if kind not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_BALL):
                continue
            r_data.qpos[:] = qpos
            mujoco.mj_kinematics(robot, r_data)
            _, R_r = _rel(r_data, b, r_pelvis)
            _, R_d = _rel(d_data, design.body(body).id, d_pelvis)
            E = _quat(R_r.T @ R_d)  # rotation from the robot's child frame to the design's
            adr = int(robot.jnt_qposadr[j])
            if kind == mujoco.mjtJoint.mjJNT_HINGE:
                axis = robot.jnt_axis[j]
                qpos[adr] += 2.0 * np.arctan2(E[1:] @ axis, E[0])
            else:
                q = qpos[adr : adr + 4].copy()
                mujoco.mju_mulQuat(q, q, E)
                qpos[adr : adr + 4] = q / np.linalg.norm(q)
    r_data.qpos[:] = qpos
    mujoco.mj_kinematics(robot, r_data)
    positions, rotations = {}, {}
    for body in body_names:
        p_r, R_r = _rel(r_data, robot.body(body).id, r_pelvis)
        p_d, R_d = _rel(d_data, design.body(body).id, d_pelvis)
        positions[body] = float(np.linalg.norm(p_r - p_d))
        rotations[body] = _angle(R_r.T @ R_d)
    for j in range(robot.njnt):
        joint = mujoco.mj_id2name(robot, mujoco.mjtObj.mjOBJ_JOINT, j)
        if joint is None or robot.body_rootid[robot.jnt_bodyid[j]] != r_pelvis:
            continue
        if robot.jnt_bodyid[j] == r_pelvis:
            continue
        dj = mujoco.mj_name2id(design, mujoco.mjtObj.mjOBJ_JOINT, joint)
        if dj < 0:
            continue
        adr = int(robot.jnt_qposadr[j])
        if robot.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            quat = qpos[adr : adr + 4] * np.sign(qpos[adr] or 1.0)
            quat = np.where(np.abs(quat) < _SNAP_RAD, 0.0, quat)
            balls.append(
                BallConvention(joint, tuple(float(c) for c in quat / np.linalg.norm(quat)))
            )
            continue
        if robot.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        dot = float(r_data.xaxis[j] @ d_data.xaxis[dj])
        if abs(dot) < _AXIS_DOT_MIN:
            raise ModelError(
                f"joint {joint!r} turns about another axis than the design's (cos = {dot:.3f})",
                field=joint,
            )
        offset = float(np.remainder(qpos[adr] + np.pi, 2 * np.pi) - np.pi)
        offset = 0.0 if abs(offset) < _SNAP_RAD else offset
        joints.append(JointConvention(joint, 1 if dot > 0 else -1, offset))
    motors = []
    for a in range(robot.nu):
        if robot.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        motor = mujoco.mj_id2name(robot, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        joint = mujoco.mj_id2name(robot, mujoco.mjtObj.mjOBJ_JOINT, int(robot.actuator_trnid[a, 0]))
        motors.append(MotorConvention(motor, joint, float(robot.actuator_gear[a, 0])))
    conventions = RobotConventions(
        name,
        tuple(joints),
        tuple(motors),
        tuple(balls),
        pelvis_joint(robot, pelvis_body),
        source=source,
    )
    return conventions, FrameAgreement(positions, rotations, qpos)


def source_record(path: Path) -> str:
    """``name sha256=…`` of a file, as the conventions record their source."""
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return f"{Path(path).name} sha256={digest}"
