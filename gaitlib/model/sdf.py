"""A small reader for the SDFormat robot descriptions shipped by ``example-robot-data``.

The PyPI ``pin`` wheel is built without SDFormat support, so gaitlib reads the SDF itself. Only
the subset that the Cassie files use is supported: links with a pose in the model frame and an
inertial, revolute/prismatic/ball/gearbox joints with a pose in the child frame, axis, limits and
dynamics, and collision cylinders. The result is a plain :class:`SdfModel` of numpy data that the
converter (:mod:`gaitlib.model.convert`) turns into the design URDF and the simulation model.

Conventions (SDFormat 1.6):
    * A link ``<pose>`` is the link frame in the model frame, ``x y z roll pitch yaw`` with
      ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
    * A joint ``<pose>`` is the joint frame in the child link frame.
    * A joint axis is expressed in the joint frame unless ``use_parent_model_frame`` is 1, in
      which case it is expressed in the model frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitlib.errors import ModelError


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix of extrinsic roll-pitch-yaw angles [rad]: ``Rz(y) Ry(p) Rx(r)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """Extrinsic roll-pitch-yaw angles [rad] of a rotation matrix (inverse of rpy_to_matrix)."""
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if abs(abs(pitch) - np.pi / 2) < 1e-9:  # gimbal lock: put everything into yaw
        roll = 0.0
        yaw = np.arctan2(-R[0, 1], R[1, 1])
    else:
        roll = np.arctan2(R[2, 1], R[2, 2])
        yaw = np.arctan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``rotation`` (3 × 3) and ``translation`` [m] (3,)."""

    rotation: np.ndarray
    translation: np.ndarray

    @staticmethod
    def identity() -> Pose:
        return Pose(np.eye(3), np.zeros(3))

    @staticmethod
    def from_xyz_rpy(values: np.ndarray) -> Pose:
        values = np.asarray(values, dtype=float)
        return Pose(rpy_to_matrix(values[3:6]), values[0:3].copy())

    def __matmul__(self, other: Pose) -> Pose:
        return Pose(
            self.rotation @ other.rotation, self.rotation @ other.translation + self.translation
        )

    def inverse(self) -> Pose:
        Rt = self.rotation.T
        return Pose(Rt, -Rt @ self.translation)

    def apply(self, point: np.ndarray) -> np.ndarray:
        """The point ``point`` [m] given in this pose's frame, expressed in the parent frame."""
        return self.rotation @ np.asarray(point, dtype=float) + self.translation


@dataclass(frozen=True)
class Inertial:
    """Mass [kg], centre of mass [m] and rotational inertia about the CoM [kg·m²].

    ``com`` and ``inertia`` are expressed in the owning link's frame.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def transformed(self, pose: Pose) -> Inertial:
        """The same inertial expressed in a frame where this link's frame has pose ``pose``."""
        R = pose.rotation
        return Inertial(self.mass, pose.apply(self.com), R @ self.inertia @ R.T)


def combine_inertials(parts: list[Inertial]) -> Inertial:
    """Lump several inertials expressed in one frame into one (parallel-axis theorem)."""
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * p.com for p in parts) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return Inertial(mass, com, inertia)


@dataclass(frozen=True)
class Cylinder:
    """A collision cylinder: ``pose`` in its link frame, axis along the pose's z [m]."""

    pose: Pose
    radius: float
    length: float


@dataclass(frozen=True)
class SdfLink:
    name: str
    pose_in_model: Pose
    inertial: Inertial
    cylinders: tuple[Cylinder, ...] = ()
    mesh: str | None = None


@dataclass(frozen=True)
class SdfJoint:
    """A joint; ``axis`` is a unit vector in the child link frame."""

    name: str
    type: str
    parent: str
    child: str
    pose_in_child: Pose
    axis: np.ndarray
    lower: float | None = None
    upper: float | None = None
    damping: float = 0.0
    stiffness: float = 0.0
    gearbox_ratio: float | None = None
    gearbox_reference_body: str | None = None


@dataclass(frozen=True)
class SdfModel:
    """The links and joints of one ``<model>``, by name, in file order."""

    path: Path
    name: str
    links: dict[str, SdfLink] = field(default_factory=dict)
    joints: dict[str, SdfJoint] = field(default_factory=dict)

    def link(self, name: str) -> SdfLink:
        try:
            return self.links[name]
        except KeyError:
            raise ModelError(f"no link named {name!r}", self.path, "link") from None

    def joint(self, name: str) -> SdfJoint:
        try:
            return self.joints[name]
        except KeyError:
            raise ModelError(f"no joint named {name!r}", self.path, "joint") from None

    @property
    def total_mass(self) -> float:
        """Sum of all link masses [kg]."""
        return float(sum(link.inertial.mass for link in self.links.values()))


def _floats(element: ET.Element | None, count: int, path: Path, what: str) -> np.ndarray:
    if element is None or element.text is None:
        return np.zeros(count)
    try:
        values = np.array([float(x) for x in element.text.split()])
    except ValueError as err:
        raise ModelError(f"{what} is not a list of numbers: {element.text!r}", path, what) from err
    if values.shape != (count,):
        raise ModelError(f"{what} needs {count} numbers, found {values.size}", path, what)
    return values


def _float(element: ET.Element | None, tag: str, path: Path, what: str) -> float | None:
    child = element.find(tag) if element is not None else None
    if child is None or child.text is None:
        return None
    try:
        return float(child.text)
    except ValueError as err:
        raise ModelError(f"{what} is not a number: {child.text!r}", path, what) from err


def _parse_link(el: ET.Element, path: Path) -> SdfLink:
    name = el.get("name")
    if not name:
        raise ModelError("a <link> has no name", path, "link")
    pose = Pose.from_xyz_rpy(_floats(el.find("pose"), 6, path, f"link {name} pose"))
    inertial_el = el.find("inertial")
    if inertial_el is None:
        raise ModelError(f"link {name!r} has no <inertial>", path, f"link {name}")
    mass = _float(inertial_el, "mass", path, f"link {name} mass")
    if mass is None or mass <= 0:
        raise ModelError(f"link {name!r} needs a positive <mass>", path, f"link {name} mass")
    ipose = Pose.from_xyz_rpy(_floats(inertial_el.find("pose"), 6, path, f"link {name} inertial"))
    iel = inertial_el.find("inertia")
    comps = {}
    for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        value = _float(iel, key, path, f"link {name} {key}")
        comps[key] = 0.0 if value is None else value
    inertia = np.array(
        [
            [comps["ixx"], comps["ixy"], comps["ixz"]],
            [comps["ixy"], comps["iyy"], comps["iyz"]],
            [comps["ixz"], comps["iyz"], comps["izz"]],
        ]
    )
    # The SDF inertia is about the CoM in the inertial frame; express it in the link frame.
    inertial = Inertial(mass, ipose.translation, ipose.rotation @ inertia @ ipose.rotation.T)
    cylinders = []
    for col in el.findall("collision"):
        cyl = col.find("geometry/cylinder")
        if cyl is None:
            continue
        cpose = Pose.from_xyz_rpy(_floats(col.find("pose"), 6, path, f"link {name} collision"))
        radius = _float(cyl, "radius", path, f"link {name} cylinder radius")
        length = _float(cyl, "length", path, f"link {name} cylinder length")
        cylinders.append(Cylinder(cpose, float(radius or 0.0), float(length or 0.0)))
    uri = el.find("visual/geometry/mesh/uri")
    mesh = uri.text.strip().split("/")[-1] if uri is not None and uri.text else None
    return SdfLink(name, pose, inertial, tuple(cylinders), mesh)


def _parse_joint(el: ET.Element, links: dict[str, SdfLink], path: Path) -> SdfJoint:
    name = el.get("name") or ""
    jtype = el.get("type") or ""
    parent = (el.findtext("parent") or "").strip()
    child = (el.findtext("child") or "").strip()
    for role, link in (("parent", parent), ("child", child)):
        if link not in links:
            raise ModelError(f"joint {name!r} names unknown {role} link {link!r}", path, name)
    pose = Pose.from_xyz_rpy(_floats(el.find("pose"), 6, path, f"joint {name} pose"))
    axis_el = el.find("axis")
    axis = _floats(axis_el.find("xyz") if axis_el is not None else None, 3, path, f"{name} axis")
    if axis_el is not None and (axis_el.findtext("use_parent_model_frame") or "0").strip() == "1":
        # Axis given in the model frame: express it in the child link frame.
        axis = links[child].pose_in_model.rotation.T @ axis
    else:
        axis = pose.rotation @ axis  # joint frame -> child frame
    norm = np.linalg.norm(axis)
    if jtype in ("revolute", "prismatic", "gearbox") and norm < 1e-12:
        raise ModelError(f"joint {name!r} of type {jtype} has no axis", path, name)
    axis = axis / norm if norm > 0 else axis
    limit = axis_el.find("limit") if axis_el is not None else None
    dyn = axis_el.find("dynamics") if axis_el is not None else None
    ratio = _float(el, "gearbox_ratio", path, f"joint {name} gearbox_ratio")
    ref = el.findtext("gearbox_reference_body")
    return SdfJoint(
        name=name,
        type=jtype,
        parent=parent,
        child=child,
        pose_in_child=pose,
        axis=axis,
        lower=_float(limit, "lower", path, f"joint {name} lower"),
        upper=_float(limit, "upper", path, f"joint {name} upper"),
        damping=_float(dyn, "damping", path, f"joint {name} damping") or 0.0,
        stiffness=_float(dyn, "spring_stiffness", path, f"joint {name} stiffness") or 0.0,
        gearbox_ratio=ratio,
        gearbox_reference_body=ref.strip() if ref else None,
    )


def read_sdf(path: Path | str) -> SdfModel:
    """Read the first ``<model>`` of an SDF file.

    Raises:
        ModelError: the file is missing, is not XML, has no model, or an element is malformed.
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError as err:
        raise ModelError("file not found; is example-robot-data installed?", path) from err
    except (OSError, ET.ParseError) as err:
        raise ModelError(f"cannot read the SDF ({err})", path) from err
    model_el = root.find("model") if root.tag == "sdf" else None
    if model_el is None:
        raise ModelError("no <sdf><model> element", path, "model")
    links: dict[str, SdfLink] = {}
    for el in model_el.findall("link"):
        link = _parse_link(el, path)
        links[link.name] = link
    joints: dict[str, SdfJoint] = {}
    for el in model_el.findall("joint"):
        joint = _parse_joint(el, links, path)
        joints[joint.name] = joint
    return SdfModel(path, model_el.get("name") or "model", links, joints)
