"""Generate the full MuJoCo Cassie (``models/cassie/cassie_mujoco.xml``) from the SDF.

The simulation model keeps everything the design model (:mod:`gaitlib.model.convert`) removes:

* all 23 links of ``cassie_v2.sdf`` as bodies, with the SDF's inertials;
* the knee (``shin``, 1500 N·m/rad) and heel (``heel-spring``, 1250 N·m/rad) springs as joints
  with the SDF's stiffness and damping;
* both closed chains of each leg. Each loop is cut at one joint, replaced by a MuJoCo ``connect``
  equality between two sites that coincide at the zero configuration:

  - achilles loop (hip-pitch → achilles rod → heel spring): the rod hangs from the hip-pitch link
    on its ball joint (SDF ``pitch-rod-joint``); the cut is the rod's far joint (SDF
    ``achilles-spring-joint``), where ``{side}-achilles-rod-end`` meets ``{side}-heel-spring-end``;
  - plantar loop (tarsus → foot crank → plantar rod → foot): the rod hangs from the crank on its
    hinge (SDF ``crank-rod-joint``); the cut is the rod's ball joint on the foot (SDF
    ``plantar-foot-joint``), where ``{side}-plantar-rod-end`` meets ``{side}-foot-plantar``;

* five motors per leg with the gear ratios and rotor armature of ``cassie.sdf`` (computed by
  :func:`gaitlib.model.convert.design_model`) and motor-side torque limits: ``ctrl`` is the
  motor torque [N·m], the joint torque is ``gear × ctrl``. As on the robot, the toe motor (named
  ``{side}-foot``) drives the foot crank, which moves the foot through the plantar rod; the
  crank/rod/foot linkage is a parallelogram, so the transmission is 1:1;
* one capsule per foot along the design model's sole line (toe and heel points), collision
  capsules from the SDF's cylinders (and the pelvis sphere) to detect falls, and the package's
  STL meshes as visual geoms (``contype = conaffinity = 0``);
* a 0.5 ms time step (the robot's 2 kHz control rate) and a ``standing`` keyframe: the design
  model's standing pose (:func:`gaitlib.model.standing_configuration`) with the springs at rest,
  the rod and crank joints solved onto the ``connect`` constraints, and the centre of mass moved
  over the middle of the soles (see :func:`_standing_qpos`).

Joint and actuator names follow Agility's MuJoCo Cassie; joint zero positions, axes and limits
are the SDF's (the same as the design model's), not Agility's. Mesh files are named without a
folder; :func:`gaitlib.sim.model.load_mujoco_model` points the compiler at the installed
package's ``meshes`` folder at load time, so the file holds no machine-specific path.

:func:`cassie_mjcf_text` is deterministic: regenerating from the same installed package
reproduces the committed file byte for byte (tested).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from gaitlib.errors import ModelError
from gaitlib.model.convert import SIDES, design_model, tree_placements
from gaitlib.model.sdf import Pose, SdfModel, read_sdf
from gaitlib.model.source import cassie_description_dir, example_robot_data_version
from gaitlib.sim.names import (
    FREEJOINT,
    GEOM_GROUP_COLLISION,
    GEOM_GROUP_VISUAL,
    PELVIS_BODY,
    contact_bits,
)

MJCF_FILE = "cassie_mujoco.xml"
TIMESTEP_S = 0.0005  # the robot's 2 kHz control rate
FOOT_FRICTION = 1.0  # [-] sliding friction of the sole; MuJoCo uses the max of the pair
FOOT_SPIN_FRICTION_M = 0.02
FRICTION_CONE = "elliptic"
FRICTION_IMPRATIO = 100.0
# Soft-constraint parameters (MuJoCo solref: time constant [s], damping ratio). Stiffer than
# MuJoCo's default 0.02 s so that the rods stay within 1 mm of their length under load.
CONTACT_SOLREF = (0.005, 1.0)
EQUALITY_SOLREF = (0.002, 1.0)
EQUALITY_SOLIMP = (0.95, 0.99, 0.001)


@dataclass(frozen=True)
class _LegJoint:
    """One joint of a leg's body tree: MuJoCo name suffix, SDF name suffix, kind."""

    name: str
    sdf_name: str
    kind: str  # "hinge" | "ball"


# Per leg, in body-tree (depth-first) order. The achilles rod hangs from the hip pitch link.
_LEG_TREE = (
    _LegJoint("hip-roll", "roll-op", "hinge"),
    _LegJoint("hip-yaw", "yaw-op", "hinge"),
    _LegJoint("hip-pitch", "pitch-op", "hinge"),
    _LegJoint("achilles-rod", "pitch-rod-joint", "ball"),
    _LegJoint("knee", "knee-op", "hinge"),
    _LegJoint("shin", "knee-shin-joint", "hinge"),
    _LegJoint("tarsus", "shin-tarsus-joint", "hinge"),
    _LegJoint("heel-spring", "tarsus-spring-joint", "hinge"),
    _LegJoint("foot-crank", "tarsus-crank-joint", "hinge"),
    _LegJoint("plantar-rod", "crank-rod-joint", "hinge"),
    _LegJoint("foot", "foot-op", "hinge"),
)
# Actuator name suffix -> driven joint suffix (the toe motor drives the crank).
MOTOR_JOINT = {
    "hip-roll": "hip-roll",
    "hip-yaw": "hip-yaw",
    "hip-pitch": "hip-pitch",
    "knee": "knee",
    "foot": "foot-crank",
}


def _num(x: float, digits: int = 12) -> str:
    """Deterministic short float formatting (no negative zero)."""
    x = float(x)
    text = f"{x:.{digits}g}" if abs(x) >= 1e-14 else "0"
    return "0" if text in ("-0", "0") else text


def _vec(values, digits: int = 12) -> str:
    return " ".join(_num(v, digits) for v in values)


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``w x y z`` (w >= 0) of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def _pose_attrs(pose: Pose) -> str:
    text = f'pos="{_vec(pose.translation)}"'
    if np.abs(pose.rotation - np.eye(3)).max() > 1e-12:
        text += f' quat="{_vec(_quat(pose.rotation))}"'
    return text


def _sdf_visuals(path: Path) -> tuple[dict[str, tuple[float, ...]], dict[str, tuple]]:
    """Mesh scale per link and collision spheres (centre, radius) per link, read from the SDF.

    :mod:`gaitlib.model.sdf` reads the rest; these two items only matter for simulation.
    """
    root = ET.parse(path).getroot()
    scales: dict[str, tuple[float, ...]] = {}
    spheres: dict[str, tuple] = {}
    for link in root.iter("link"):
        name = link.get("name") or ""
        scale = link.findtext("visual/geometry/mesh/scale")
        scales[name] = tuple(float(x) for x in scale.split()) if scale else (1.0, 1.0, 1.0)
        for col in link.findall("collision"):
            radius = col.findtext("geometry/sphere/radius")
            if radius is not None:
                pose = [float(x) for x in (col.findtext("pose") or "0 0 0 0 0 0").split()]
                spheres[name] = (np.array(pose[:3]), float(radius))
    return scales, spheres


def _inertial_xml(sdf: SdfModel, link: str) -> str:
    inertial = sdf.link(link).inertial
    I = inertial.inertia
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    return (
        f'<inertial pos="{_vec(inertial.com)}" mass="{_num(inertial.mass)}" '
        f'fullinertia="{_vec(full)}"/>'
    )


def _capsule_from_cylinder(pose: Pose, radius: float, length: float, cls: str) -> str:
    axis = pose.rotation[:, 2]
    a = pose.translation - 0.5 * length * axis
    b = pose.translation + 0.5 * length * axis
    return f'<geom class="{cls}" size="{_num(radius)}" fromto="{_vec(a)} {_vec(b)}"/>'


def _point_in(sdf: SdfModel, link: str, point_in_model: np.ndarray) -> np.ndarray:
    return sdf.link(link).pose_in_model.inverse().apply(point_in_model)


class _Builder:
    """Collects the MJCF text of the robot from the SDF and the design model."""

    def __init__(self, description_dir: Path) -> None:
        self.dir = description_dir
        self.sdf_path = description_dir / "robots" / "cassie_v2.sdf"
        self.sdf = read_sdf(self.sdf_path)
        self.design = design_model(description_dir)
        self.scales, self.spheres = _sdf_visuals(self.sdf_path)
        self.actuators = {a["joint"]: a for a in self.design.actuators}
        self.frames = {f.name: f for f in self.design.frames}

    # --- pieces -----------------------------------------------------------------------------
    def mesh_assets(self) -> list[str]:
        lines = []
        for name, link in self.sdf.links.items():
            if link.mesh is None:
                continue
            scale = self.scales.get(name, (1.0, 1.0, 1.0))
            extra = f' scale="{_vec(scale)}"' if scale != (1.0, 1.0, 1.0) else ""
            lines.append(f'<mesh name="{self._body(name)}" file="{link.mesh}"{extra}/>')
        return lines

    @staticmethod
    def _body(sdf_link: str) -> str:
        return PELVIS_BODY if sdf_link == "pelvis" else sdf_link

    def _joint_xml(self, side: str, joint: _LegJoint, body_pose_in_model: Pose) -> str:
        sdf_joint = self.sdf.joint(f"{side}-{joint.sdf_name}")
        name = f"{side}-{joint.name}"
        if joint.kind == "ball":
            # SDF joint pose is in its child frame (the hip pitch link): express it in the rod.
            hip = self.sdf.link(sdf_joint.child).pose_in_model
            point = body_pose_in_model.inverse().apply(
                hip.apply(sdf_joint.pose_in_child.translation)
            )
            return (
                f'<joint name="{name}" type="ball" pos="{_vec(point)}" '
                f'damping="{_num(sdf_joint.damping)}"/>'
            )
        attrs = [f'name="{name}"', 'type="hinge"', f'axis="{_vec(sdf_joint.axis)}"']
        if sdf_joint.lower is not None and sdf_joint.upper is not None:
            attrs.append(f'range="{_num(sdf_joint.lower)} {_num(sdf_joint.upper)}"')
        if sdf_joint.stiffness > 0:
            attrs.append(f'stiffness="{_num(sdf_joint.stiffness)}"')
        if sdf_joint.damping > 0:
            attrs.append(f'damping="{_num(sdf_joint.damping)}"')
        motor = next((m for m, j in MOTOR_JOINT.items() if j == joint.name), None)
        if motor is not None:
            actuator = self.actuators[f"{side}-{motor}"]
            attrs.append(f'armature="{_num(actuator["armature_kgm2"])}"')
        return f"<joint {' '.join(attrs)}/>"

    def _geoms(self, side: str | None, link: str) -> list[str]:
        lines = []
        sdf_link = self.sdf.link(link)
        if sdf_link.mesh is not None:
            lines.append(f'<geom class="visual" mesh="{self._body(link)}"/>')
        cls = "collision" if side is None else f"collision-{side}"
        if link == f"{side}-foot":
            toe, heel = self.frames[f"{side}-toe"].placement, self.frames[f"{side}-heel"].placement
            radius = sdf_link.cylinders[0].radius
            lift = radius * toe.rotation[:, 2]  # sole normal, out of the sole
            a, b = heel.translation + lift, toe.translation + lift
            lines.append(
                f'<geom name="{side}-sole" class="sole-{side}" size="{_num(radius)}" '
                f'fromto="{_vec(a)} {_vec(b)}"/>'
            )
            lines.append(f'<site name="{side}-toe" pos="{_vec(toe.translation)}"/>')
            lines.append(f'<site name="{side}-heel" pos="{_vec(heel.translation)}"/>')
        else:
            for cyl in sdf_link.cylinders:
                lines.append(_capsule_from_cylinder(cyl.pose, cyl.radius, cyl.length, cls))
        if link in self.spheres:
            centre, radius = self.spheres[link]
            lines.append(
                f'<geom class="{cls}" type="sphere" size="{_num(radius)}" pos="{_vec(centre)}"/>'
            )
        return lines

    def _sites(self, side: str, link: str) -> list[str]:
        """Connect anchors on ``link``: both ends of each cut joint."""
        sdf = self.sdf
        achilles = sdf.joint(f"{side}-achilles-spring-joint")  # parent heel spring, child rod
        plantar = sdf.joint(f"{side}-plantar-foot-joint")  # parent plantar rod, child foot
        rod = sdf.link(achilles.child).pose_in_model
        foot = sdf.link(plantar.child).pose_in_model
        achilles_point = rod.apply(achilles.pose_in_child.translation)
        plantar_point = foot.apply(plantar.pose_in_child.translation)
        sites = {
            achilles.child: (f"{side}-achilles-rod-end", achilles_point),
            achilles.parent: (f"{side}-heel-spring-end", achilles_point),
            plantar.parent: (f"{side}-plantar-rod-end", plantar_point),
            plantar.child: (f"{side}-foot-plantar", plantar_point),
        }
        if link not in sites:
            return []
        name, point = sites[link]
        return [f'<site name="{name}" class="anchor" pos="{_vec(_point_in(sdf, link, point))}"/>']

    def leg(self, side: str, indent: str) -> list[str]:
        """The body tree of one leg, indented under the pelvis."""
        sdf = self.sdf
        hinges = [
            (f"{side}-{j.name}", f"{side}-{j.sdf_name}") for j in _LEG_TREE if j.kind == "hinge"
        ]
        placements = {t.name: t for t in tree_placements(sdf, hinges)}
        children: dict[str, list[tuple[_LegJoint, str]]] = {}
        for joint in _LEG_TREE:
            sdf_joint = sdf.joint(f"{side}-{joint.sdf_name}")
            # The SDF states the achilles ball joint with the rod as parent: flip it.
            parent, child = (
                (sdf_joint.child, sdf_joint.parent)
                if joint.kind == "ball"
                else (sdf_joint.parent, sdf_joint.child)
            )
            children.setdefault(parent, []).append((joint, child))

        lines: list[str] = []

        def emit(parent: str, depth: str) -> None:
            for joint, child in children.get(parent, []):
                name = f"{side}-{joint.name}"
                child_pose = sdf.link(child).pose_in_model
                if joint.kind == "hinge":
                    placement = placements[name].placement
                else:
                    placement = sdf.link(parent).pose_in_model.inverse() @ child_pose
                lines.append(f'{depth}<body name="{child}" {_pose_attrs(placement)}>')
                inner = depth + "  "
                lines.append(inner + _inertial_xml(sdf, child))
                lines.append(inner + self._joint_xml(side, joint, child_pose))
                lines.extend(inner + g for g in self._geoms(side, child))
                lines.extend(inner + s for s in self._sites(side, child))
                emit(child, inner)
                lines.append(f"{depth}</body>")

        emit("pelvis", indent)
        return lines

    def equalities(self) -> list[str]:
        lines = []
        for side in SIDES:
            for a, b in (
                ("achilles-rod-end", "heel-spring-end"),
                ("plantar-rod-end", "foot-plantar"),
            ):
                lines.append(
                    f'<connect name="{side}-{a.split("-end")[0]}" '
                    f'site1="{side}-{a}" site2="{side}-{b}"/>'
                )
        return lines

    def motors(self) -> list[str]:
        lines = []
        for side in SIDES:
            for motor, joint in MOTOR_JOINT.items():
                a = self.actuators[f"{side}-{motor}"]
                limit = a["motor_torque_limit_Nm"]
                lines.append(
                    f'<motor name="{side}-{motor}" joint="{side}-{joint}" '
                    f'gear="{_num(a["gear_ratio"])}" '
                    f'ctrlrange="{_num(-limit)} {_num(limit)}"/>'
                )
        return lines

    # --- whole file ---------------------------------------------------------------------------
    def text(self, standing_qpos: np.ndarray | None) -> str:
        sdf = self.sdf
        pelvis = sdf.link("pelvis")
        ground, left, right, pelvis_bit = contact_bits()
        out = [
            "<!--",
            f"  Cassie for MuJoCo, generated by gaitlib.sim.mjcf from example-robot-data "
            f"{example_robot_data_version()}",
            "  robots/cassie_v2.sdf (links, joints, springs, closed chains) and robots/cassie.sdf "
            "(rotor armature).",
            "  Do not edit: regenerate with gaitlib.sim.mjcf.write_cassie_mjcf(). Load it with",
            "  gaitlib.sim.load_mujoco_model(), which sets meshdir to the installed package's "
            "meshes.",
            "  Units: m, kg, rad, N·m, s. ctrl is the motor-side torque [N·m]; "
            "joint torque = gear × ctrl.",
            "  Copyright (c) 2018 Agility Robotics, ISC licence (see the SDF's notice).",
            "-->",
            '<mujoco model="cassie">',
            '  <compiler angle="radian" autolimits="true"/>',
            f'  <option timestep="{_num(TIMESTEP_S)}" cone="{FRICTION_CONE}" '
            f'impratio="{_num(FRICTION_IMPRATIO)}"/>',
            "  <default>",
            f'    <geom contype="0" conaffinity="0" condim="3" solref="{_vec(CONTACT_SOLREF)}"/>',
            f'    <equality solref="{_vec(EQUALITY_SOLREF)}" solimp="{_vec(EQUALITY_SOLIMP)}"/>',
            '    <site size="0.005" group="4"/>',
            '    <default class="visual">',
            f'      <geom type="mesh" group="{GEOM_GROUP_VISUAL}" contype="0" conaffinity="0" '
            'density="0"/>',
            "    </default>",
            '    <default class="anchor">',
            '      <site size="0.008" rgba="1 0.5 0 1"/>',
            "    </default>",
            '    <default class="collision">',
            f'      <geom type="capsule" group="{GEOM_GROUP_COLLISION}" density="0" '
            f'contype="{pelvis_bit}" conaffinity="{ground}"/>',
        ]
        for side, bit, other in (("left", left, right), ("right", right, left)):
            out += [
                f'      <default class="collision-{side}">',
                f'        <geom contype="{bit}" conaffinity="{ground | other}"/>',
                "      </default>",
                f'      <default class="sole-{side}">',
                f'        <geom contype="{bit}" conaffinity="{ground | other}" '
                f'condim="4" friction="{_num(FOOT_FRICTION)} {_num(FOOT_SPIN_FRICTION_M)} 0.0001" '
                'rgba="0.2 0.6 0.9 1"/>',
                "      </default>",
            ]
        out += ["    </default>", "  </default>", "", "  <asset>"]
        out += ["    " + line for line in self.mesh_assets()]
        out += [
            "  </asset>",
            "",
            "  <worldbody>",
            f'    <body name="{PELVIS_BODY}" {_pose_attrs(pelvis.pose_in_model)}>',
            f'      <freejoint name="{FREEJOINT}"/>',
            "      " + _inertial_xml(sdf, "pelvis"),
        ]
        out += ["      " + g for g in self._geoms(None, "pelvis")]
        out.append('      <site name="imu" pos="0 0 0"/>')
        for side in SIDES:
            out += self.leg(side, "      ")
        out += ["    </body>", "  </worldbody>", "", "  <equality>"]
        out += ["    " + line for line in self.equalities()]
        out += ["  </equality>", "", "  <actuator>"]
        out += ["    " + line for line in self.motors()]
        out.append("  </actuator>")
        if standing_qpos is not None:
            out += [
                "",
                "  <keyframe>",
                "    <!-- Design-model standing pose with the springs at rest, rods and cranks on "
                "the",
                "         connect constraints, and the CoM moved over the middle of the soles",
                "         (toe and heel points on z = 0); see gaitlib.sim.mjcf._standing_qpos. -->",
                f'    <key name="standing" qpos="{_vec(standing_qpos, 10)}"/>',
                "  </keyframe>",
            ]
        out.append("</mujoco>")
        return "\n".join(out) + "\n"


def _standing_qpos(xml: str, description_dir: Path) -> np.ndarray:
    """The standing keyframe, from the design model's standing pose.

    The design pose (:func:`gaitlib.model.standing_configuration`) fixes the pelvis orientation,
    the hip angles and the springs (knee and heel springs at rest). Its rods and cranks are
    solved onto the ``connect`` constraints; then hip pitch, knee, tarsus and toe move by a few
    hundredths of a radian, with both soles kept on ``z = 0``, so that the centre of mass is
    above the middle of the four sole points (in the design pose it is 4 cm ahead of it, which
    tips the robot over its toes once the springs take the weight). The sole middle ends at
    ``x = y = 0``.
    """
    from gaitlib.model.cassie import load_cassie, standing_configuration
    from gaitlib.sim.model import compile_robot_xml
    from gaitlib.sim.pose import balanced_on_ground, project_onto_equalities

    robot = load_cassie()
    q_design = robot.to_pinocchio_q(standing_configuration(robot))
    model = compile_robot_xml(xml, description_dir / "meshes")
    qpos = model.qpos0.copy()
    qpos[0:3] = q_design[0:3]
    qpos[3:7] = (q_design[6], q_design[3], q_design[4], q_design[5])  # x y z w -> w x y z
    for name in robot.joint_names:
        qpos[model.joint(name).qposadr[0]] = q_design[robot.joints[name].index + 1]
    for side in SIDES:
        # Parallelogram: crank angle = foot angle, plantar rod parallel to the tarsus.
        crank, rod = model.joint(f"{side}-foot-crank"), model.joint(f"{side}-plantar-rod")
        qpos[crank.qposadr[0]] = qpos[model.joint(f"{side}-foot").qposadr[0]]
        qpos[rod.qposadr[0]] = -qpos[crank.qposadr[0]]
    rods = [f"{side}-{j}" for side in SIDES for j in ("achilles-rod", "foot-crank", "plantar-rod")]
    qpos = project_onto_equalities(model, qpos, rods)
    legs = [f"{side}-{j}" for side in SIDES for j in ("hip-pitch", "knee", "tarsus", "foot")]
    soles = [f"{side}-{p}" for side in SIDES for p in ("toe", "heel")]
    return balanced_on_ground(model, qpos, legs + rods, soles, PELVIS_BODY)


def cassie_mjcf_text(description_dir: Path | None = None) -> str:
    """The full Cassie MJCF (deterministic text), standing keyframe included.

    Raises:
        ModelError: the SDF is missing or malformed, or the standing pose cannot be projected.
    """
    description_dir = description_dir or cassie_description_dir()
    builder = _Builder(description_dir)
    bare = builder.text(None)
    return builder.text(_standing_qpos(bare, description_dir))


def write_cassie_mjcf(out_dir: Path | str) -> Path:
    """Write ``cassie_mujoco.xml`` into ``out_dir`` (atomically) and return its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / MJCF_FILE
    text = cassie_mjcf_text()
    tmp = path.with_suffix(".xml.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    except OSError as err:
        raise ModelError(f"cannot write the MJCF ({err})", path) from err
    return path
