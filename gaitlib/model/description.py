"""The model description (``cassie.toml``) that sits beside the design URDF.

It holds what a URDF cannot: actuators with gear ratios, motor limits and rotor armature; the
springs; the closed chains as holonomic constraints; the foot contact lines; and the standing
pose. :func:`load_description` reads and validates it; :func:`check_against_urdf` makes sure it
agrees with the URDF it describes.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitlib.errors import ModelError, UnknownNameError


@dataclass(frozen=True)
class Actuator:
    """A motor driving one joint through a gearbox.

    Attributes:
        joint: URDF joint name.
        gear_ratio: Motor turns per joint turn [-].
        motor_torque_limit_Nm: Peak motor-side torque [N·m].
        joint_torque_limit_Nm: Joint-side torque limit, motor limit × gear [N·m].
        joint_velocity_limit_radps: Joint-side no-load speed [rad/s].
        armature_kgm2: Rotor inertia reflected to the joint, inertia × gear² [kg·m²].
    """

    joint: str
    gear_ratio: float
    motor_torque_limit_Nm: float
    joint_torque_limit_Nm: float
    joint_velocity_limit_radps: float
    armature_kgm2: float


@dataclass(frozen=True)
class Spring:
    joint: str
    stiffness_Nm_per_rad: float
    rigid_in_design_model: bool


@dataclass(frozen=True)
class Closure:
    """A rod of fixed length between two frames: ``|p_a - p_b| = length_m``."""

    name: str
    frame_a: str
    frame_b: str
    length_m: float


@dataclass(frozen=True)
class FootContact:
    """A foot's line contact: the contact frame at the middle of the toe-heel segment.

    The contact frame has x along the sole towards the toe and z out of the sole.
    """

    side: str
    frame: str
    toe_frame: str
    heel_frame: str
    half_length_m: float


@dataclass(frozen=True)
class ModelDescription:
    """Everything ``cassie.toml`` says, validated."""

    path: Path
    name: str
    urdf_path: Path
    urdf_sha256: str
    source: str
    total_mass_kg: float
    actuators: tuple[Actuator, ...]
    springs: tuple[Spring, ...]
    closures: tuple[Closure, ...]
    contacts: tuple[FootContact, ...]
    standing_base: np.ndarray
    standing_joints: dict[str, float]

    @property
    def actuator_names(self) -> tuple[str, ...]:
        return tuple(a.joint for a in self.actuators)

    def contact(self, side: str) -> FootContact:
        for c in self.contacts:
            if c.side == side:
                return c
        raise UnknownNameError(f"no foot contact for side {side!r}", self.path, "contacts")


def _get(table: dict, key: str, path: Path, where: str, kind: type | tuple[type, ...]):
    if key not in table:
        raise ModelError(f"missing key {key!r}", path, f"{where}.{key}")
    value = table[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise ModelError(
            f"{key!r} has the wrong type ({type(value).__name__})", path, f"{where}.{key}"
        )
    return value


def load_description(path: Path | str) -> ModelDescription:
    """Read and validate a model description TOML file.

    Raises:
        ModelError: the file is missing, is not TOML, or a key is missing or malformed (the
            message names the file and the key).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise ModelError("model description not found", path) from err
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise ModelError(f"cannot read the model description ({err})", path) from err
    num = (int, float)
    model = _get(data, "model", path, "", dict)
    actuators = tuple(
        Actuator(
            joint=_get(a, "joint", path, f"actuators[{i}]", str),
            gear_ratio=float(_get(a, "gear_ratio", path, f"actuators[{i}]", num)),
            motor_torque_limit_Nm=float(
                _get(a, "motor_torque_limit_Nm", path, f"actuators[{i}]", num)
            ),
            joint_torque_limit_Nm=float(
                _get(a, "joint_torque_limit_Nm", path, f"actuators[{i}]", num)
            ),
            joint_velocity_limit_radps=float(
                _get(a, "joint_velocity_limit_radps", path, f"actuators[{i}]", num)
            ),
            armature_kgm2=float(_get(a, "armature_kgm2", path, f"actuators[{i}]", num)),
        )
        for i, a in enumerate(_get(data, "actuators", path, "", list))
    )
    springs = tuple(
        Spring(
            joint=_get(s, "joint", path, f"springs[{i}]", str),
            stiffness_Nm_per_rad=float(_get(s, "stiffness_Nm_per_rad", path, f"springs[{i}]", num)),
            rigid_in_design_model=bool(
                _get(s, "rigid_in_design_model", path, f"springs[{i}]", bool)
            ),
        )
        for i, s in enumerate(_get(data, "springs", path, "", list))
    )
    closures = tuple(
        Closure(
            name=_get(c, "name", path, f"closures[{i}]", str),
            frame_a=_get(c, "frame_a", path, f"closures[{i}]", str),
            frame_b=_get(c, "frame_b", path, f"closures[{i}]", str),
            length_m=float(_get(c, "length_m", path, f"closures[{i}]", num)),
        )
        for i, c in enumerate(_get(data, "closures", path, "", list))
    )
    contacts = tuple(
        FootContact(
            side=_get(c, "side", path, f"contacts[{i}]", str),
            frame=_get(c, "frame", path, f"contacts[{i}]", str),
            toe_frame=_get(c, "toe_frame", path, f"contacts[{i}]", str),
            heel_frame=_get(c, "heel_frame", path, f"contacts[{i}]", str),
            half_length_m=float(_get(c, "half_length_m", path, f"contacts[{i}]", num)),
        )
        for i, c in enumerate(_get(data, "contacts", path, "", list))
    )
    for a in actuators:
        for field in ("gear_ratio", "joint_torque_limit_Nm", "joint_velocity_limit_radps"):
            if getattr(a, field) <= 0:
                raise ModelError(f"{field} must be positive", path, f"actuators.{a.joint}.{field}")
    standing = _get(data, "standing", path, "", dict)
    base = np.asarray(_get(standing, "base", path, "standing", list), dtype=float)
    if base.shape != (7,):
        raise ModelError("base needs 7 numbers (x y z qx qy qz qw)", path, "standing.base")
    joints = {str(k): float(v) for k, v in _get(standing, "joints", path, "standing", dict).items()}
    return ModelDescription(
        path=path,
        name=_get(model, "name", path, "model", str),
        urdf_path=path.parent / _get(model, "urdf", path, "model", str),
        urdf_sha256=_get(model, "urdf_sha256", path, "model", str),
        source=_get(model, "source", path, "model", str),
        total_mass_kg=float(_get(model, "total_mass_kg", path, "model", num)),
        actuators=actuators,
        springs=springs,
        closures=closures,
        contacts=contacts,
        standing_base=base,
        standing_joints=joints,
    )


def check_against_urdf(
    description: ModelDescription, joint_names: set[str], frame_names: set[str]
) -> None:
    """Refuse a description that names joints or frames the URDF does not have.

    Raises:
        UnknownNameError: naming the description file and the offending entry.
    """
    for a in description.actuators:
        if a.joint not in joint_names:
            raise UnknownNameError(
                f"actuator joint {a.joint!r} is not in the URDF", description.path, "actuators"
            )
    for s in description.springs:
        if not s.rigid_in_design_model and s.joint not in joint_names:
            raise UnknownNameError(
                f"spring joint {s.joint!r} is not in the URDF", description.path, "springs"
            )
    for c in description.closures:
        for frame in (c.frame_a, c.frame_b):
            if frame not in frame_names:
                raise UnknownNameError(
                    f"closure frame {frame!r} is not in the URDF", description.path, "closures"
                )
    for c in description.contacts:
        for frame in (c.frame, c.toe_frame, c.heel_frame):
            if frame not in frame_names:
                raise UnknownNameError(
                    f"contact frame {frame!r} is not in the URDF", description.path, "contacts"
                )
    for joint in description.standing_joints:
        if joint not in joint_names:
            raise UnknownNameError(
                f"standing pose joint {joint!r} is not in the URDF", description.path, "standing"
            )
