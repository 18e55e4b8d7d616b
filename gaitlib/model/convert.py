"""Turn the ``example-robot-data`` Cassie SDF into gaitlib's model files.

:func:`design_model` builds the **20-DoF design model** used for gait optimization: a floating
base plus, per leg, hip roll, hip yaw, hip pitch, knee, shin (knee spring), tarsus and toe. The
heel spring is welded to the tarsus and the closed chains are removed from the tree:

* the foot crank is lumped rigidly into the tarsus (at the zero configuration);
* each rod (achilles, plantar) is replaced by two point masses at its two ends, split so that the
  rod's own centre of mass is kept (fraction ``c/L`` at the far end, ``1 - c/L`` at the near end,
  ``c`` the CoM distance from the near end, ``L`` the rod length); each point mass moves with the
  link its end is attached to. Total mass is conserved exactly.
* the achilles rod becomes a holonomic distance constraint between two anchor frames (one on the
  hip-pitch link, one on the tarsus through the welded heel spring), described in the model
  description; the plantar rod is dropped and the toe motor is taken to drive the foot joint
  directly (the crank/plantar-rod four-bar transmits nearly 1:1), as FROST's Cassie models do.

:mod:`gaitlib.model.design_files` writes it as ``cassie.urdf`` and ``cassie.toml``, and
:mod:`gaitlib.model.folder` writes the whole model folder (``gaitlib model convert``).

The kinematic-tree helpers (:func:`tree_placements`, :class:`TreeJoint`) are shared with the
full simulation model, which keeps springs, rods and cranks as bodies.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitlib.errors import ModelError
from gaitlib.model.sdf import (
    Inertial,
    Pose,
    SdfModel,
    combine_inertials,
    read_sdf,
)
from gaitlib.model.source import cassie_description_dir

SIDES = ("left", "right")

# Design-model joint name (Agility convention) -> SDF joint name, per leg in tree order.
_LEG_JOINTS = (
    ("hip-roll", "roll-op"),
    ("hip-yaw", "yaw-op"),
    ("hip-pitch", "pitch-op"),
    ("knee", "knee-op"),
    ("shin", "knee-shin-joint"),
    ("tarsus", "shin-tarsus-joint"),
    ("foot", "foot-op"),
)
# Gearbox joint of cassie.sdf driving each actuated design joint.
_GEARBOX = {
    "hip-roll": "roll-joint",
    "hip-yaw": "yaw-joint",
    "hip-pitch": "pitch-joint",
    "knee": "knee-joint",
    "foot": "foot-joint",
}
# Motor-side torque limits [N·m] and no-load motor speeds [rpm] are not in the SDF. Source:
# Agility Robotics' MuJoCo Cassie model (cassie-mujoco-sim, also in MuJoCo Menagerie).
MOTOR_TORQUE_LIMIT_NM = {
    "hip-roll": 4.5,
    "hip-yaw": 4.5,
    "hip-pitch": 12.2,
    "knee": 12.2,
    "foot": 0.9,
}
MOTOR_SPEED_LIMIT_RPM = {
    "hip-roll": 2900,
    "hip-yaw": 2900,
    "hip-pitch": 1300,
    "knee": 1300,
    "foot": 5500,
}
PASSIVE_VELOCITY_LIMIT = 50.0  # [rad/s] generous bound for unactuated joints
PELVIS = "pelvis"


def design_joint_name(side: str, joint: str) -> str:
    """Agility-style joint name, e.g. ``left-hip-pitch``."""
    return f"{side}-{joint}"


def link_name(sdf_link: str) -> str:
    """URDF link name of an SDF link: the SDF name plus ``-link`` (pelvis stays ``pelvis``).

    The suffix keeps link (body) frames and joint frames apart in Pinocchio, where both share
    one namespace.
    """
    return sdf_link if sdf_link == PELVIS else f"{sdf_link}-link"


@dataclass(frozen=True)
class TreeJoint:
    """One joint of the kinematic tree at the zero configuration.

    Attributes:
        name: Joint name in the generated model.
        sdf_name: Joint name in the SDF.
        parent: SDF name of the parent link.
        child: SDF name of the child link.
        placement: Child link frame in the parent link frame at q = 0.
        axis: Unit rotation axis in the child link frame.
    """

    name: str
    sdf_name: str
    parent: str
    child: str
    placement: Pose
    axis: np.ndarray


def tree_placements(sdf: SdfModel, joints: list[tuple[str, str]]) -> list[TreeJoint]:
    """Parent-to-child placements of the given ``(name, sdf_joint_name)`` tree joints.

    Raises:
        ModelError: a joint is unknown or its joint frame is not its child's link frame
            (gaitlib keeps link frame = joint frame, as URDF requires).
    """
    out = []
    for name, sdf_name in joints:
        joint = sdf.joint(sdf_name)
        pose = joint.pose_in_child
        if (
            np.abs(pose.translation).max() > 1e-12
            or np.abs(pose.rotation - np.eye(3)).max() > 1e-12
        ):
            raise ModelError(
                f"joint {sdf_name!r} has a non-identity <pose>; tree joints must sit at the "
                "child link origin",
                sdf.path,
                sdf_name,
            )
        parent_pose = sdf.link(joint.parent).pose_in_model
        child_pose = sdf.link(joint.child).pose_in_model
        out.append(
            TreeJoint(
                name,
                sdf_name,
                joint.parent,
                joint.child,
                parent_pose.inverse() @ child_pose,
                joint.axis,
            )
        )
    return out


def _in_link(sdf: SdfModel, link: str, point_in_model: np.ndarray) -> np.ndarray:
    """A model-frame point (zero configuration) expressed in ``link``'s frame."""
    return sdf.link(link).pose_in_model.inverse().apply(point_in_model)


def _joint_point_in_model(sdf: SdfModel, joint_name: str) -> np.ndarray:
    """Position of a joint's frame origin in the model frame at the zero configuration."""
    joint = sdf.joint(joint_name)
    return sdf.link(joint.child).pose_in_model.apply(joint.pose_in_child.translation)


@dataclass(frozen=True)
class Rod:
    """A rod of a closed chain, from ``near`` (attached to ``near_link``) to ``far``."""

    name: str
    near_link: str
    far_link: str
    near_in_model: np.ndarray
    far_in_model: np.ndarray
    inertial_in_model: Inertial

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.far_in_model - self.near_in_model))

    def end_masses(self) -> tuple[float, float]:
        """Masses [kg] at the near and far ends keeping the rod's CoM along its axis."""
        axis = (self.far_in_model - self.near_in_model) / self.length
        c = float(np.dot(self.inertial_in_model.com - self.near_in_model, axis))
        fraction_far = min(max(c / self.length, 0.0), 1.0)
        m = self.inertial_in_model.mass
        return m * (1.0 - fraction_far), m * fraction_far


def _rods(sdf: SdfModel, side: str) -> tuple[Rod, Rod]:
    achilles = f"{side}-achilles-rod"
    plantar = f"{side}-plantar-rod"
    a = Rod(
        achilles,
        near_link=f"{side}-hip-pitch",
        far_link=f"{side}-heel-spring",
        near_in_model=_joint_point_in_model(sdf, f"{side}-pitch-rod-joint"),
        far_in_model=_joint_point_in_model(sdf, f"{side}-achilles-spring-joint"),
        inertial_in_model=sdf.link(achilles).inertial.transformed(sdf.link(achilles).pose_in_model),
    )
    p = Rod(
        plantar,
        near_link=f"{side}-foot-crank",
        far_link=f"{side}-foot",
        near_in_model=sdf.link(plantar).pose_in_model.translation,
        far_in_model=_joint_point_in_model(sdf, f"{side}-plantar-foot-joint"),
        inertial_in_model=sdf.link(plantar).inertial.transformed(sdf.link(plantar).pose_in_model),
    )
    return a, p


@dataclass(frozen=True)
class FrameSpec:
    """A named frame fixed to a link: ``placement`` in the link frame."""

    name: str
    link: str
    placement: Pose


def _foot_contact_frames(sdf: SdfModel, side: str) -> tuple[list[FrameSpec], float]:
    """Toe, heel and contact-line frames of one foot, from its collision cylinder.

    The sole is the cylinder's bottom generatrix: its end points moved by the radius along the
    cylinder-perpendicular direction in the foot's sagittal plane that points down at the
    standing pose (towards the foot frame's +x/+y quadrant from the cylinder axis; the sign is
    checked by a test at the standing pose). The contact frame sits at the middle of the toe-heel
    segment with x along the segment towards the toe, z the sole normal out of the ground.
    """
    foot = sdf.link(f"{side}-foot")
    if not foot.cylinders:
        raise ModelError(f"link {foot.name!r} has no collision cylinder for its sole", sdf.path)
    cyl = foot.cylinders[0]
    axis = cyl.pose.rotation[:, 2]  # in the foot frame; lies in the foot's x-y plane
    centre = cyl.pose.translation
    lateral = np.array([0.0, 0.0, 1.0])  # the toe joint axis
    down = np.cross(lateral, axis)
    down /= np.linalg.norm(down)
    # Of the two ends, the toe is the one with the smaller foot-frame x: with the SDF's foot
    # frame (x along the tarsus, pointing up the leg at the standing pose) that end lies ahead
    # of the other in the walking direction. A test checks it at the standing pose.
    end_a = centre + 0.5 * cyl.length * axis + cyl.radius * down
    end_b = centre - 0.5 * cyl.length * axis + cyl.radius * down
    toe, heel = (end_a, end_b) if end_a[0] < end_b[0] else (end_b, end_a)
    x = (toe - heel) / np.linalg.norm(toe - heel)
    z = -down
    y = np.cross(z, x)
    rotation = np.column_stack([x, y, z])
    mid = 0.5 * (toe + heel)
    frames = [
        FrameSpec(f"{side}-toe", foot.name, Pose(rotation, toe)),
        FrameSpec(f"{side}-heel", foot.name, Pose(rotation, heel)),
        FrameSpec(f"{side}-foot-contact", foot.name, Pose(rotation, mid)),
    ]
    return frames, float(0.5 * np.linalg.norm(toe - heel))


@dataclass(frozen=True)
class DesignModel:
    """Everything the design URDF and its description hold, before formatting."""

    source: Path
    gear_source: Path
    tree: list[TreeJoint]
    inertials: dict[str, Inertial]  # SDF link name -> lumped inertial in that link's frame
    frames: list[FrameSpec]
    joint_limits: dict[str, tuple[float, float]]
    actuators: list[dict[str, float | str]]
    springs: list[dict[str, float | str | bool]]
    closures: list[dict[str, float | str]]
    contacts: list[dict[str, float | str]]
    damping: dict[str, float]
    standing_base: np.ndarray
    standing_joints: dict[str, float]
    total_mass: float


def _rotor_armature(full: SdfModel, gearbox_name: str) -> tuple[float, float, float]:
    """Gear ratio, rotor inertia about its axis [kg·m²] and armature (inertia × ratio²)."""
    gearbox = full.joint(gearbox_name)
    if gearbox.gearbox_ratio is None or gearbox.gearbox_ratio <= 0:
        raise ModelError(f"gearbox joint {gearbox_name!r} has no ratio", full.path, gearbox_name)
    rotor = full.link(gearbox.parent)
    input_joint = full.joint(gearbox_name.replace("-joint", "-ip"))
    axis = input_joint.axis  # in the rotor (reference) link frame
    inertial = rotor.inertial
    d = inertial.com - np.dot(inertial.com, axis) * axis  # CoM offset from the axis through origin
    inertia_axis = float(axis @ inertial.inertia @ axis + inertial.mass * np.dot(d, d))
    gear = 1.0 / gearbox.gearbox_ratio
    return gear, inertia_axis, inertia_axis * gear**2


def _standing_pose(description_dir: Path) -> tuple[np.ndarray, dict[str, float]]:
    """The SRDF ``standing`` group state: base (x y z qx qy qz qw) and design-joint angles."""
    path = description_dir / "srdf" / "cassie_v2.srdf"
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as err:
        raise ModelError(f"cannot read the SRDF ({err})", path) from err
    state = root.find("group_state[@name='standing']")
    if state is None:
        raise ModelError("no group_state named 'standing'", path, "group_state")
    values = {j.get("name"): j.get("value", "") for j in state.findall("joint")}
    try:
        base = np.array([float(x) for x in values["root_joint"].split()])
        joints = {
            design_joint_name(side, name): float(values[f"{side}-{sdf_name}"])
            for side in SIDES
            for name, sdf_name in _LEG_JOINTS
        }
    except (KeyError, ValueError) as err:
        raise ModelError(f"standing pose lacks or mangles joint {err}", path, "standing") from err
    return base, joints


def design_model(description_dir: Path | None = None) -> DesignModel:
    """Build the 20-DoF design model from the installed ``example-robot-data`` files."""
    description_dir = description_dir or cassie_description_dir()
    sdf_path = description_dir / "robots" / "cassie_v2.sdf"
    gear_path = description_dir / "robots" / "cassie.sdf"
    sdf = read_sdf(sdf_path)
    full = read_sdf(gear_path)

    tree_spec = [
        (design_joint_name(side, name), f"{side}-{sdf_name}")
        for side in SIDES
        for name, sdf_name in _LEG_JOINTS
    ]
    tree = tree_placements(sdf, tree_spec)
    tree_links = {PELVIS} | {j.child for j in tree}

    parts: dict[str, list[Inertial]] = {name: [sdf.link(name).inertial] for name in tree_links}
    frames: list[FrameSpec] = []
    closures, contacts = [], []
    for side in SIDES:
        tarsus = f"{side}-tarsus"
        # Heel spring welded and foot crank frozen at the zero configuration: rigidly in the tarsus.
        for rigid in (f"{side}-heel-spring", f"{side}-foot-crank"):
            pose = sdf.link(tarsus).pose_in_model.inverse() @ sdf.link(rigid).pose_in_model
            parts[tarsus].append(sdf.link(rigid).inertial.transformed(pose))
        achilles, plantar = _rods(sdf, side)
        for rod, near_owner, far_owner in (
            (achilles, achilles.near_link, tarsus),
            (plantar, tarsus, plantar.far_link),
        ):
            m_near, m_far = rod.end_masses()
            for owner, mass, point in (
                (near_owner, m_near, rod.near_in_model),
                (far_owner, m_far, rod.far_in_model),
            ):
                parts[owner].append(Inertial(mass, _in_link(sdf, owner, point), np.zeros((3, 3))))
        hip_anchor = FrameSpec(
            f"{side}-achilles-hip",
            achilles.near_link,
            Pose(np.eye(3), _in_link(sdf, achilles.near_link, achilles.near_in_model)),
        )
        heel_anchor = FrameSpec(
            f"{side}-achilles-heel",
            tarsus,
            Pose(np.eye(3), _in_link(sdf, tarsus, achilles.far_in_model)),
        )
        frames += [hip_anchor, heel_anchor]
        closures.append(
            {
                "name": achilles.name,
                "kind": "distance",
                "frame_a": hip_anchor.name,
                "frame_b": heel_anchor.name,
                "length_m": achilles.length,
                "plantar_rod_length_m": plantar.length,
            }
        )
        foot_frames, half_length = _foot_contact_frames(sdf, side)
        frames += foot_frames
        contacts.append(
            {
                "side": side,
                "frame": f"{side}-foot-contact",
                "toe_frame": f"{side}-toe",
                "heel_frame": f"{side}-heel",
                "half_length_m": half_length,
            }
        )

    inertials = {name: combine_inertials(p) for name, p in parts.items()}
    total = float(sum(i.mass for i in inertials.values()))

    limits, damping, actuators, springs = {}, {}, [], []
    for joint in tree:
        sdf_joint = sdf.joint(joint.sdf_name)
        lower, upper = sdf_joint.lower, sdf_joint.upper
        if lower is None or upper is None:
            raise ModelError(f"joint {joint.sdf_name!r} has no limits", sdf.path, joint.sdf_name)
        limits[joint.name] = (lower, upper)
        damping[joint.name] = sdf_joint.damping
        side, short = joint.name.split("-", 1)
        if short in _GEARBOX:
            gear, rotor_inertia, armature = _rotor_armature(full, f"{side}-{_GEARBOX[short]}")
            motor_limit = MOTOR_TORQUE_LIMIT_NM[short]
            actuators.append(
                {
                    "joint": joint.name,
                    "gear_ratio": gear,
                    "motor_torque_limit_Nm": motor_limit,
                    "joint_torque_limit_Nm": motor_limit * gear,
                    "motor_speed_limit_rpm": float(MOTOR_SPEED_LIMIT_RPM[short]),
                    "joint_velocity_limit_radps": MOTOR_SPEED_LIMIT_RPM[short]
                    * 2
                    * math.pi
                    / 60
                    / gear,
                    "rotor_inertia_kgm2": rotor_inertia,
                    "armature_kgm2": armature,
                }
            )
        if sdf_joint.stiffness > 0:
            springs.append(
                {
                    "joint": joint.name,
                    "stiffness_Nm_per_rad": sdf_joint.stiffness,
                    "rigid_in_design_model": True,
                    "note": "locked at 0 by a holonomic constraint in the design model",
                }
            )
    for side in SIDES:
        heel = sdf.joint(f"{side}-tarsus-spring-joint")
        springs.append(
            {
                "joint": f"{side}-heel-spring",
                "stiffness_Nm_per_rad": heel.stiffness,
                "rigid_in_design_model": True,
                "note": "welded to the tarsus in the design model (not a joint of the URDF)",
            }
        )
    base, standing = _standing_pose(description_dir)
    return DesignModel(
        source=sdf_path,
        gear_source=gear_path,
        tree=tree,
        inertials=inertials,
        frames=frames,
        joint_limits=limits,
        actuators=actuators,
        springs=springs,
        closures=closures,
        contacts=contacts,
        damping=damping,
        standing_base=base,
        standing_joints=standing,
        total_mass=total,
    )
