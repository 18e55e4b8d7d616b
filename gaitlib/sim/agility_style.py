"""gaitlib's Cassie written the way Agility writes its MJCF, for offline tests.

:func:`write_agility_style_mjcf` takes the generated model (``models/cassie/cassie_mujoco.xml``)
and rewrites, without changing its geometry or dynamics:

* every named hinge into a robot's conventions (Agility's by default,
  :func:`gaitlib.robot.agility_conventions`): ``axis → sign · axis``, ``ref = offset``, ``range``
  and ``springref`` moved with them, so that ``qpos`` reads ``sign · q_design + offset``;
* the compiler's angle unit to degrees (``ref``, ``range``, ``springref`` in degrees);
* Agility's ``<default>``: ``<joint limited="true"/>`` (joints without a range get
  ``limited="false"``, as Agility's do);
* the pelvis on one ``freejoint`` (Menagerie) or on three slides and a ball (cassie-mujoco-sim,
  with ``solver="PGS" iterations="50"``);
* the keyframe: mapped and named ``home`` (Menagerie), or left out (cassie-mujoco-sim);
* the meshes' folder: the installed package's, or a folder that does not exist (to test a file
  whose meshes are missing).

The file goes to a folder of the caller's choosing (tests use a temporary one); nothing here is
committed.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from gaitlib.model.source import cassie_description_dir, generated_model_dir
from gaitlib.robot.conventions import PelvisJoint, RobotConventions, agility_conventions
from gaitlib.sim.mjcf import MJCF_FILE

__all__ = ["write_agility_style_mjcf"]

MISSING_MESHES = "meshes-not-here"


def _fmt(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in values)


def _map_keyframe(root: ET.Element, qpos: np.ndarray, conventions: RobotConventions) -> np.ndarray:
    """The keyframe's qpos with every hinge and ball in ``conventions`` (joints in XML order)."""
    out = qpos.copy()
    adr = 0
    for joint in root.find("worldbody").iter():
        if joint.tag == "freejoint":
            adr += 7
            continue
        if joint.tag != "joint":
            continue
        kind = joint.get("type", "hinge")
        name = joint.get("name")
        if kind == "ball":
            adr += 4  # balls keep gaitlib's zero
            continue
        if name and name in conventions.joint_names:
            out[adr] = conventions.joint(name).to_robot(float(qpos[adr]))
        adr += 1
    return out


def write_agility_style_mjcf(
    out_dir: Path | str,
    *,
    pelvis: PelvisJoint = PelvisJoint.FREE,
    keyframe: bool = True,
    meshes: bool = True,
    conventions: RobotConventions | None = None,
    name: str = "cassie_agility_style.xml",
) -> Path:
    """Write gaitlib's model in Agility's style into ``out_dir`` and return the file's path.

    Args:
        out_dir: Folder to write into (created).
        pelvis: Free joint (Menagerie) or slides + ball (cassie-mujoco-sim).
        keyframe: Keep the standing keyframe, mapped and named ``home``.
        meshes: Point ``meshdir`` at the installed meshes; ``False`` points it at a missing
            folder.
        conventions: The joint conventions to write (default: Agility's).
        name: File name.
    """
    conventions = conventions or agility_conventions()
    root = ET.fromstring((generated_model_dir() / MJCF_FILE).read_text(encoding="utf-8"))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    meshdir = cassie_description_dir() / "meshes" if meshes else out_dir / MISSING_MESHES
    for compiler in root.iter("compiler"):  # the model folder's file has two (one: meshdir)
        compiler.set("angle", "degree")
        compiler.set("meshdir", str(meshdir))
    default = root.find("default")
    default.insert(0, ET.Element("joint", {"limited": "true"}))
    for joint in root.iter("joint"):
        kind = joint.get("type", "hinge")
        if kind in ("ball", "slide") or joint.get("range") is None:
            joint.set("limited", "false")
        if kind != "hinge":
            continue
        for key in ("range", "ref", "springref"):  # radians → degrees where present
            if joint.get(key) is not None:
                joint.set(key, _fmt(math.degrees(float(v)) for v in joint.get(key).split()))
        name_ = joint.get("name")
        if name_ not in conventions.joint_names:
            continue
        c = conventions.joint(name_)
        axis = np.array([float(v) for v in joint.get("axis", "0 0 1").split()])
        joint.set("axis", _fmt(c.sign * axis))
        offset_deg = math.degrees(c.offset_rad)
        joint.set("ref", _fmt([offset_deg]))
        if joint.get("stiffness") is not None:
            joint.set("springref", _fmt([offset_deg]))
        if joint.get("range") is not None:
            low, high = (c.sign * float(v) + offset_deg for v in joint.get("range").split())
            joint.set("range", _fmt(sorted((low, high))))
    body = next(b for b in root.iter("body") if b.find("freejoint") is not None)
    free = body.find("freejoint")
    if pelvis is PelvisJoint.SLIDES_BALL:
        index = list(body).index(free)
        body.remove(free)
        pos = [float(v) for v in body.get("pos", "0 0 0").split()]
        for k, axis in enumerate(("1 0 0", "0 1 0", "0 0 1")):
            slide = ET.Element(
                "joint", {"type": "slide", "axis": axis, "limited": "false", "ref": _fmt([pos[k]])}
            )
            body.insert(index + k, slide)
        body.insert(index + 3, ET.Element("joint", {"type": "ball", "limited": "false"}))
        option = root.find("option")
        option.set("solver", "PGS")
        option.set("iterations", "50")
    keyframes = root.find("keyframe")
    if keyframes is not None:
        root.remove(keyframes)
        key = keyframes.find("key")
        if keyframe and key is not None:
            qpos = np.array([float(v) for v in key.get("qpos").split()])
            mapped = _map_keyframe(root, qpos, conventions)
            new = ET.SubElement(root, "keyframe")
            ET.SubElement(new, "key", {"name": "home", "qpos": _fmt(mapped)})
    path = out_dir / name
    ET.ElementTree(root).write(path, encoding="unicode")
    return path
