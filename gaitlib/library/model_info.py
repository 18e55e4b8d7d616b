"""The robot model a gait library was generated with (the ``/model`` group)."""

from __future__ import annotations

import re
from dataclasses import dataclass, fields

import numpy as np

from gaitlib.errors import ConfigError
from gaitlib.library import _checks as check
from gaitlib.library.schema import BASE_NQ, BASE_NV


@dataclass(frozen=True, eq=False)
class ModelInfo(check.ExactEquality):
    """The robot model a library was generated with.

    Attributes:
        name: Model name, e.g. ``"cassie"``.
        urdf_sha256: SHA-256 of the URDF file, 64 lowercase hex digits.
        joint_names: Joints in Pinocchio order of ``q`` after the 7 base coordinates; every
            joint has one coordinate, so ``nq = 7 + n_joints`` and ``nv = 6 + n_joints``.
        actuator_names: Column order of ``tau``.
        output_names: The virtual-constraint outputs, row order of ``alpha``.
        armature: Rotor inertia reflected to each velocity coordinate, shape ``(nv,)``
            [kg·m² for revolute joints], or ``None`` when the dynamics have none.
    """

    name: str
    urdf_sha256: str
    joint_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    output_names: tuple[str, ...]
    armature: np.ndarray | None = None

    def __post_init__(self) -> None:
        check.text("ModelInfo.name", self.name)
        sha = self.urdf_sha256
        if not isinstance(sha, str) or re.fullmatch(r"[0-9a-f]{64}", sha) is None:
            raise ConfigError("ModelInfo.urdf_sha256", sha, "64 lowercase hexadecimal digits")
        for name in ("joint_names", "actuator_names", "output_names"):
            object.__setattr__(self, name, check.names(f"ModelInfo.{name}", getattr(self, name)))
        if self.armature is not None:
            armature = check.float_array("ModelInfo.armature", self.armature, ndim=1)
            if armature.shape != (self.nv,) or np.any(armature < 0.0):
                raise ConfigError(
                    "ModelInfo.armature", armature.shape, f"shape (nv,) = ({self.nv},), >= 0"
                )
            object.__setattr__(self, "armature", armature)

    @property
    def nq(self) -> int:
        """Size of the configuration vector ``q``."""
        return BASE_NQ + len(self.joint_names)

    @property
    def nv(self) -> int:
        """Size of the velocity vector ``v``."""
        return BASE_NV + len(self.joint_names)

    def first_difference(self, other: ModelInfo) -> str | None:
        """Returns the name of the first field that differs from ``other``, or ``None``."""
        for item in fields(self):
            if not check.same(getattr(self, item.name), getattr(other, item.name)):
                return item.name
        return None
