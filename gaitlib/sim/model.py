"""Load the MuJoCo Cassie: the generated model or a user's own Agility-style MJCF.

:func:`load_mujoco_model` returns a :class:`MujocoCassie`: the robot as an uncompiled
:class:`mujoco.MjSpec` (the world builder adds the ground to a copy of it), the compiled robot
alone, and the facts the runner needs (source, actuator gears and limits, standing pose).

A user's MJCF must name its joints, actuators and root body as Agility's MuJoCo Cassie does
(:mod:`gaitlib.sim.names`); the check lists everything missing at once. Its standing pose is its
keyframe ``standing`` (or ``home``), else its reference configuration, projected onto its
equality constraints.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from gaitlib.errors import ModelError
from gaitlib.model.source import cassie_description_dir, generated_model_dir
from gaitlib.sim.names import JOINT_NAMES, MOTOR_NAMES, PELVIS_BODY
from gaitlib.sim.pose import project_onto_equalities

GENERATED_MJCF = "cassie_mujoco.xml"
_STANDING_KEYS = ("standing", "home")


def compile_robot_xml(xml: str, meshdir: Path | str) -> mujoco.MjModel:
    """Compile MJCF text whose mesh files live in ``meshdir``.

    Raises:
        ModelError: MuJoCo refuses the model (its message is kept).
    """
    try:
        spec = mujoco.MjSpec.from_string(xml)
        spec.meshdir = str(meshdir)
        return spec.compile()
    except (ValueError, RuntimeError) as err:
        raise ModelError(f"MuJoCo cannot compile the model ({err})") from err


def full_mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The dense joint-space inertia matrix (nv × nv) after a forward pass.

    ``mj_fullM`` takes ``(m, d, dst)`` from MuJoCo 4 and ``(m, dst, d.qM)`` before.
    """
    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)
    return M


@dataclass(frozen=True)
class MotorInfo:
    """One motor: its name, the joint it drives, gear ratio and motor-side torque limit [N·m]."""

    name: str
    joint: str
    gear: float
    motor_torque_limit_Nm: float
    joint_torque_limit_Nm: float


class MujocoCassie:
    """A Cassie for MuJoCo: robot spec, compiled robot, names, motors and standing pose.

    Attributes:
        source: The MJCF file loaded.
        generated: True for gaitlib's generated model, False for a user's MJCF.
        sha256: SHA-256 of the MJCF file's bytes.
        model: The compiled robot alone (no ground).
        motors: Motor facts in :data:`gaitlib.sim.names.MOTOR_NAMES` order.
        standing_qpos: Standing configuration of :attr:`model` (on its equality constraints).
    """

    def __init__(self, source: Path, generated: bool, spec: mujoco.MjSpec) -> None:
        self.source = source
        self.generated = generated
        self.sha256 = hashlib.sha256(source.read_bytes()).hexdigest()
        self._spec = spec
        try:
            self.model = spec.copy().compile()
        except (ValueError, RuntimeError) as err:
            raise ModelError(f"MuJoCo cannot compile the model ({err})", source) from err
        _check_names(self.model, source)
        self.motors = tuple(self._motor(name) for name in MOTOR_NAMES)
        self.standing_qpos = self._standing()

    def spec(self) -> mujoco.MjSpec:
        """A fresh copy of the robot's spec, to add a world to."""
        return self._spec.copy()

    def _motor(self, name: str) -> MotorInfo:
        m = self.model
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if m.actuator_trntype[aid] != mujoco.mjtTrn.mjTRN_JOINT:
            raise ModelError(f"actuator {name!r} must drive a joint", self.source, name)
        joint = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.actuator_trnid[aid, 0]))
        limit = (
            float(np.max(np.abs(m.actuator_ctrlrange[aid])))
            if m.actuator_ctrllimited[aid]
            else np.inf
        )
        gear = float(m.actuator_gear[aid, 0])
        return MotorInfo(name, joint, gear, limit, gear * limit)

    def _standing(self) -> np.ndarray:
        m = self.model
        qpos = m.qpos0.copy()
        for key in _STANDING_KEYS:
            kid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, key)
            if kid >= 0:
                qpos = m.key_qpos[kid].copy()
                break
        passive = [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            for j in range(m.njnt)
            if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE
            and j not in set(m.actuator_trnid[:, 0].tolist())
            and mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            not in {
                f"{s}-{k}" for s in ("left", "right") for k in ("shin", "tarsus", "heel-spring")
            }
        ]
        return project_onto_equalities(m, qpos, passive) if m.neq else qpos

    def qpos_address(self, joint: str) -> int:
        return int(self.model.joint(joint).qposadr[0])


def _check_names(model: mujoco.MjModel, path: Path) -> None:
    """Refuse a model lacking any of the Agility names, listing all that are missing."""

    def missing(kind: mujoco.mjtObj, names) -> list[str]:
        return [n for n in names if mujoco.mj_name2id(model, kind, n) < 0]

    joints = missing(mujoco.mjtObj.mjOBJ_JOINT, JOINT_NAMES)
    motors = missing(mujoco.mjtObj.mjOBJ_ACTUATOR, MOTOR_NAMES)
    bodies = missing(mujoco.mjtObj.mjOBJ_BODY, (PELVIS_BODY, "left-foot", "right-foot"))
    problems = []
    if joints:
        problems.append("joints " + ", ".join(joints))
    if motors:
        problems.append("actuators " + ", ".join(motors))
    if bodies:
        problems.append("bodies " + ", ".join(bodies))
    else:
        pelvis = model.body(PELVIS_BODY)
        if pelvis.jntnum[0] != 1 or model.jnt_type[pelvis.jntadr[0]] != mujoco.mjtJoint.mjJNT_FREE:
            problems.append(f"a freejoint on body {PELVIS_BODY}")
        elif model.jnt_qposadr[pelvis.jntadr[0]] != 0:
            problems.append(f"{PELVIS_BODY} as the first body (its freejoint must own qpos[0:7])")
    if problems:
        raise ModelError(
            "not an Agility-style Cassie MJCF; missing "
            + "; ".join(problems)
            + ". Name them as in Agility's MuJoCo Cassie (see docs/simulation.md)",
            path,
            "names",
        )


def load_mujoco_model(mjcf: Path | str | None = None) -> MujocoCassie:
    """The generated Cassie (``mjcf=None``) or a user's Agility-style MJCF file.

    Both resolve their mesh paths as MuJoCo does, relative to the file: the generated model's
    ``meshdir`` is its folder's ``assets/`` (``gaitlib model convert``; a folder without it falls
    back to the installed ``example-robot-data`` meshes).

    Raises:
        ModelError: the file is missing or not valid MJCF, or it lacks a required joint,
            actuator or body (all missing names are listed).
    """
    if mjcf is None:
        path = generated_model_dir() / GENERATED_MJCF
        if not path.is_file():
            raise ModelError(
                "the generated MuJoCo model is missing; regenerate the model folder with "
                "`gaitlib model convert --out-dir models/cassie`",
                path,
            )
        # The folder's own assets/ (its compiler meshdir) when present, else a folder written
        # before the meshes were copied: the installed package's.
        has_assets = (path.parent / "assets").is_dir()
        meshdir: Path | None = None if has_assets else cassie_description_dir() / "meshes"
    else:
        path = Path(mjcf)
        if not path.is_file():
            raise ModelError("MJCF file not found", path)
        meshdir = None
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except (ValueError, RuntimeError) as err:
        raise ModelError(f"MuJoCo cannot read the MJCF ({err})", path) from err
    if meshdir is not None:
        spec.meshdir = str(meshdir)
    return MujocoCassie(path, mjcf is None, spec)
