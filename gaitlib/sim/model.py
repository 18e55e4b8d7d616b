"""Load the MuJoCo Cassie: the generated model or any Agility-style MJCF.

:func:`load_mujoco_model` returns a :class:`MujocoCassie`: the robot as an uncompiled
:class:`mujoco.MjSpec` (the world builder adds the ground to a copy of it), the compiled robot
alone, and the facts the runner needs (source, actuator gears and limits, the model's joint
conventions relative to the design model, standing pose).

An Agility-style MJCF names its joints, actuators and root body as Agility's MuJoCo Cassie does
(:mod:`gaitlib.sim.names`); the check lists everything missing at once. Accepted as they are:

* the pelvis on one ``freejoint`` (MuJoCo Menagerie) or on three ``slide`` joints and a ``ball``
  (cassie-mujoco-sim); the slides' ``ref`` values are set to the pelvis body's position so that
  ``qpos[0:3]`` is the pelvis position in the world in both cases;
* any joint zeros and axis signs and either compiler angle unit: the model's conventions are
  derived by matching its body frames against gaitlib's model (:mod:`gaitlib.robot.derive`);
* missing visual meshes (or textures): their geoms are left out, with one warning;
* no keyframe: the standing pose is the design model's, mapped into the model's coordinates,
  with the closed chains solved and both soles on the ground. Keyframe ``standing`` (gaitlib's)
  or ``home`` (Menagerie's) is used when present.

Sole points ``{side}-toe`` and ``{side}-heel`` are added to the feet (from the design model's
contact points) when the file has none: the standing pose and the standing controller use them.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from gaitlib.cache import write_atomic
from gaitlib.errors import ModelError
from gaitlib.model.source import cassie_description_dir, generated_model_dir
from gaitlib.robot.conventions import AGILITY_CONVENTIONS_FILE, PelvisJoint, RobotConventions
from gaitlib.robot.derive import FrameAgreement, derive_conventions, pelvis_joint, source_record
from gaitlib.sim.names import JOINT_NAMES, MOTOR_NAMES, PELVIS_BODY, SIDES
from gaitlib.sim.pose import project_onto_equalities, standing_from_design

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


class MissingMeshWarning(UserWarning):
    """A model's visual mesh or texture files are missing; it loads without them."""


@cache
def design_kinematics() -> mujoco.MjModel:
    """gaitlib's generated model without its visual meshes: the design model's joint zeros and
    axes, for deriving another model's conventions (compiled once)."""
    path = generated_model_dir() / GENERATED_MJCF
    spec = mujoco.MjSpec.from_file(str(path))
    _drop_meshes(spec, {m.name for m in spec.meshes})
    return spec.compile()


def _drop_meshes(spec: mujoco.MjSpec, meshes: set[str]) -> None:
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH and geom.meshname in meshes:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        if mesh.name in meshes:
            spec.delete(mesh)


def _asset_path(spec: mujoco.MjSpec, base: Path, folder: str, file: str) -> Path:
    path = Path(file)
    if path.is_absolute():
        return path
    folder_path = Path(folder) if folder else Path()
    if not folder_path.is_absolute():
        folder_path = base / folder_path
    return folder_path / path


def _strip_missing_assets(spec: mujoco.MjSpec, base: Path, source: Path) -> None:
    """Leave out the meshes (and their geoms) and textures whose files do not exist."""
    missing = {
        m.name
        for m in spec.meshes
        if m.file and not _asset_path(spec, base, spec.meshdir, m.file).is_file()
    }
    textures = [
        t
        for t in spec.textures
        if t.file and not _asset_path(spec, base, spec.texturedir, t.file).is_file()
    ]
    if not missing and not textures:
        return
    _drop_meshes(spec, missing)
    names = {t.name for t in textures}
    for texture in textures:
        spec.delete(texture)
    for material in spec.materials:
        material.textures = ["" if t in names else t for t in material.textures]
    warnings.warn(
        f"{source}: {len(missing)} mesh and {len(textures)} texture files not found under "
        f"{_asset_path(spec, base, spec.meshdir, '.').resolve()}; "
        "loading without their visual geoms",
        MissingMeshWarning,
        stacklevel=1,  # one location, so Python shows it once per process, not per loader
    )


def _normalize_pelvis(spec: mujoco.MjSpec, source: Path) -> None:
    """Slides + ball pelvis: slide axes x, y, z in a world-aligned body, refs = body position."""
    body = spec.body(PELVIS_BODY)
    if body is None:
        return
    joints = list(body.joints)
    kinds = [j.type for j in joints]
    J = mujoco.mjtJoint
    if kinds != [J.mjJNT_SLIDE] * 3 + [J.mjJNT_BALL]:
        return
    if np.abs(np.asarray(body.quat) / np.linalg.norm(body.quat) - (1, 0, 0, 0)).max() > 1e-9:
        raise ModelError("a slides + ball pelvis body must not be rotated", source, PELVIS_BODY)
    for k, joint in enumerate(joints[:3]):
        axis = np.asarray(joint.axis, dtype=float)
        if np.abs(axis / np.linalg.norm(axis) - np.eye(3)[k]).max() > 1e-9:
            raise ModelError(
                "the pelvis slides must move along x, y and z, in that order", source, PELVIS_BODY
            )
        joint.ref = float(body.pos[k])
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE


@dataclass(frozen=True)
class MotorInfo:
    """One motor: its name, the joint it drives, gear ratio and motor-side torque limit [N·m]."""

    name: str
    joint: str
    gear: float
    motor_torque_limit_Nm: float
    joint_torque_limit_Nm: float


class MujocoCassie:
    """A Cassie for MuJoCo: robot spec, compiled robot, names, motors, conventions, standing pose.

    Attributes:
        source: The MJCF file loaded.
        generated: True for gaitlib's generated model, False for a user's MJCF.
        sha256: SHA-256 of the MJCF file's bytes.
        model: The compiled robot alone (no ground).
        motors: Motor facts in :data:`gaitlib.sim.names.MOTOR_NAMES` order.
        pelvis: How the model moves its pelvis (free joint, or slides + ball).
        conventions: The model's joint coordinates relative to the design model's.
        agreement: How its body frames match the design model's (zero for the generated model).
        standing_qpos: Standing configuration of :attr:`model` (on its equality constraints).
    """

    def __init__(self, source: Path, generated: bool, spec: mujoco.MjSpec) -> None:
        self.source = source
        self.generated = generated
        self.sha256 = hashlib.sha256(source.read_bytes()).hexdigest()
        _normalize_pelvis(spec, source)
        model = self._compile(spec)
        _check_names(model, source)
        self.pelvis: PelvisJoint = pelvis_joint(model)
        self.conventions, self.agreement = self._conventions(model)
        if _add_sole_sites(spec, model, self.agreement):
            model = self._compile(spec)
        self._spec = spec
        self.model = model
        self.motors = tuple(self._motor(name) for name in MOTOR_NAMES)
        self.standing_qpos = self._standing()

    def _compile(self, spec: mujoco.MjSpec) -> mujoco.MjModel:
        try:
            return spec.copy().compile()
        except (ValueError, RuntimeError) as err:
            raise ModelError(f"MuJoCo cannot compile the model ({err})", self.source) from err

    def _conventions(self, model: mujoco.MjModel) -> tuple[RobotConventions, FrameAgreement]:
        return derive_conventions(
            design_kinematics(), model, self.source.stem, f"{self.source.name} sha256={self.sha256}"
        )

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
        for key in _STANDING_KEYS:
            kid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, key)
            if kid >= 0:
                qpos = m.key_qpos[kid].copy()
                break
        else:
            return standing_from_design(m, self.conventions)
        pelvis = m.body(PELVIS_BODY).id
        driven = set(m.actuator_trnid[:, 0].tolist())
        springs = {f"{s}-{k}" for s in SIDES for k in ("shin", "tarsus", "heel-spring")}
        passive = [
            name
            for j in range(m.njnt)
            if m.jnt_bodyid[j] != pelvis
            and j not in driven
            and (name := mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)) not in springs
        ]
        if not m.neq:
            return qpos
        try:
            return project_onto_equalities(m, qpos, passive)
        except ModelError:  # a keyframe rounded to 6 digits (Menagerie's): let the heels give
            heels = [f"{s}-heel-spring" for s in SIDES]
            return project_onto_equalities(m, qpos, passive + heels)

    def qpos_address(self, joint: str) -> int:
        return int(self.model.joint(joint).qposadr[0])


def _add_sole_sites(spec: mujoco.MjSpec, model: mujoco.MjModel, agreement: FrameAgreement) -> bool:
    """Add ``{side}-toe`` / ``{side}-heel`` sites from the design model where missing."""
    design = design_kinematics()
    d_data, r_data = mujoco.MjData(design), mujoco.MjData(model)
    d_data.qpos[:] = 0.0
    for j in range(design.njnt):
        kind = design.jnt_type[j]
        adr = design.jnt_qposadr[j]
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            d_data.qpos[adr : adr + 7] = (0, 0, 0, 1, 0, 0, 0)
        elif kind == mujoco.mjtJoint.mjJNT_BALL:
            d_data.qpos[adr : adr + 4] = (1, 0, 0, 0)
    mujoco.mj_kinematics(design, d_data)
    r_data.qpos[:] = agreement.qpos_at_design_zero
    mujoco.mj_kinematics(model, r_data)
    dp, rp = design.body(PELVIS_BODY).id, model.body(PELVIS_BODY).id
    added = False
    for side in SIDES:
        for point in ("toe", "heel"):
            name = f"{side}-{point}"
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) >= 0:
                continue
            # The site in the design pelvis frame, then in the robot's foot frame.
            Rd = d_data.xmat[dp].reshape(3, 3)
            in_pelvis = Rd.T @ (d_data.site_xpos[design.site(name).id] - d_data.xpos[dp])
            foot = model.body(f"{side}-foot").id
            Rr = r_data.xmat[rp].reshape(3, 3)
            world = r_data.xpos[rp] + Rr @ in_pelvis
            local = r_data.xmat[foot].reshape(3, 3).T @ (world - r_data.xpos[foot])
            spec.body(f"{side}-foot").add_site(name=name, pos=local.tolist(), group=4)
            added = True
    return added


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
        try:
            pelvis_joint(model)
        except ModelError:
            problems.append(f"a freejoint (or three slides and a ball) on body {PELVIS_BODY}")
        else:
            if model.jnt_qposadr[pelvis.jntadr[0]] != 0:
                problems.append(f"{PELVIS_BODY} as the first body (it must own qpos[0:7])")
    if problems:
        raise ModelError(
            "not an Agility-style Cassie MJCF; missing "
            + "; ".join(problems)
            + ". Name them as in Agility's MuJoCo Cassie (see docs/simulation.md)",
            path,
            "names",
        )


def load_mujoco_model(mjcf: Path | str | None = None) -> MujocoCassie:
    """The generated Cassie (``mjcf=None``) or any Agility-style MJCF file (module doc).

    Both resolve their mesh paths as MuJoCo does, relative to the file: the generated model's
    ``meshdir`` is its folder's ``assets/`` (``gaitlib model convert``; a folder without it falls
    back to the installed ``example-robot-data`` meshes). Missing mesh files
    are left out with a :class:`MissingMeshWarning`.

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
    _strip_missing_assets(spec, path.resolve().parent, path)
    return MujocoCassie(path, mjcf is None, spec)


def write_conventions(
    robot_mjcf: Path | str,
    out: Path | str = AGILITY_CONVENTIONS_FILE,
    name: str = "agility-cassie",
    origin: str = "",
) -> tuple[RobotConventions, FrameAgreement]:
    """Derive the conventions of the MJCF ``robot_mjcf`` against gaitlib's model and write them
    to ``out`` (default: the stored Agility conventions), atomically. ``origin`` (where the
    file was published) is recorded before its name and SHA-256.

    Raises:
        ModelError: the file cannot be loaded or matched.
    """
    cassie = load_mujoco_model(robot_mjcf)
    conventions, agreement = derive_conventions(
        design_kinematics(),
        cassie.model,
        name,
        " ".join(filter(None, (origin, source_record(Path(robot_mjcf))))),
    )
    out = Path(out)
    text = conventions.to_toml()
    write_atomic(out, lambda f: f.write(text.encode("utf-8")))
    return conventions, agreement
