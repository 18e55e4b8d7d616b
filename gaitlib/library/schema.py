"""Names, versions and conventions of the gait-library HDF5 format.

This module is the single place that spells the layout of a library file; the writer and the
reader both use these constants, and ``docs/library-format.md`` documents them for people who
read the files without gaitlib.

Versioning: ``schema_version`` is ``"MAJOR.MINOR"``. A MINOR bump only adds optional items, so a
reader accepts any file whose MAJOR it knows, whatever the MINOR (unknown items are ignored). A
MAJOR bump renames, removes or reinterprets something; readers refuse a MAJOR they do not know.
"""

from __future__ import annotations

import math
import re
from typing import NamedTuple

from gaitlib.errors import ConfigError

FORMAT_NAME = "gaitlib.library"
"""Value of the root attribute ``format``."""

NAME_PATTERN = re.compile(r"[A-Za-z0-9_.\-]+")
"""Allowed names: gait ids, table names, array names, settings and provenance keys."""

MAX_NAME_LENGTH = 128
"""Longest allowed name [characters]."""

BASE_NQ = 7
"""Configuration coordinates of the floating base: position (3) then quaternion x y z w (4)."""

BASE_NV = 6
"""Velocity coordinates of the floating base: linear (3) then angular (3), Pinocchio local."""

WRENCH_SIZE = 6
"""Contact wrench: force (3) then moment (3)."""

QUATERNION_SLICE = slice(3, 7)
"""Columns of ``q`` holding the base orientation quaternion (x, y, z, w)."""

QUATERNION_NORM_TOLERANCE = 1e-4
"""Allowed deviation of a stored base quaternion's norm from 1."""

# Groups.
MODEL_GROUP = "model"
GAITS_GROUP = "gaits"
PROVENANCE_GROUP = "provenance"
DOMAINS_GROUP = "domains"
SETTINGS_GROUP = "settings"
VERIFICATION_GROUP = "verification"
TABLES_GROUP = "tables"

# Datasets of a domain; every other dataset in a domain group is an extra.
DOMAIN_DATASETS = ("t", "q", "v", "a", "tau", "wrench", "alpha")
SAMPLE_DATASETS = ("t", "q", "v", "a", "tau", "wrench")

# Suggested names of the nominal ALIP quantities stored as domain extras.
ALIP_THETA_C = "alip/theta_c"
ALIP_L = "alip/L"
ALIP_R_C = "alip/r_c"

FOOT_PLACEMENT_TABLE = "foot_placement_table"
"""Suggested name of the per-gait table consumed by the foot-placement controller."""


class SchemaVersion(NamedTuple):
    """A ``MAJOR.MINOR`` schema version."""

    major: int
    minor: int

    @classmethod
    def parse(cls, text: str) -> SchemaVersion:
        """Parses ``"MAJOR.MINOR"``.

        Raises:
            ValueError: ``text`` is not two non-negative integers separated by a dot.
        """
        match = re.fullmatch(r"(\d+)\.(\d+)", text.strip())
        if match is None:
            raise ValueError(f"schema version {text!r} is not of the form 'MAJOR.MINOR'")
        return cls(int(match.group(1)), int(match.group(2)))

    def __str__(self) -> str:
        return f"{self.major}.{self.minor}"


SCHEMA_VERSION = SchemaVersion(2, 0)
"""The version this gaitlib writes.

2.0: the optional ``alip/*`` extras are about the pivots of ``gaitlib.model.pivot`` (sagittal: the
stance toe axis) and ``alip_pivot_world`` is added; a 1.x file's extras may be about the sole
midpoint, so a 1.x reader must not take a 2.0 file's for its own. This reader still reads 1.x
files (``READABLE_MAJORS``); the walking controller refuses stale extras, and
``gaitlib refresh-alip FILE`` recomputes them and writes the file as 2.0.
1.1: the optional attributes of a gait's ``verification`` group carry their units in their names
(:data:`VERIFICATION_ATTRIBUTES`); 1.0 wrote ``verify_<check>``, which this reader renames.
"""

LEGACY_VERIFY_PREFIX = "verify_"
"""Prefix of the verification attributes in schema 1.0 (and of the verifier's report keys)."""

VERIFICATION_ATTRIBUTES: dict[str, str] = {
    # check of gaitlib.verification -> attribute of the verification group: the worst value
    "dynamics_node": "dynamics_node_residual_N_Nm",  # N on translations, N·m on rotations
    "dynamics_midpoint": "dynamics_midpoint_residual_N_Nm",
    "stance_slip": "stance_slip_m",
    "sole_rotation": "sole_rotation_rad",
    "internal_constraints": "internal_constraints_residual_m_rad",
    "normal_force_deficit": "normal_force_deficit_N",
    "friction_excess": "friction_excess_ratio",  # |F_t| / F_z - mu
    "cop_excess": "cop_excess_m",
    "roll_moment": "roll_moment_Nm",
    "ground_penetration": "ground_penetration_m",
    "touchdown_height": "touchdown_height_m",
    "impact_velocity": "impact_velocity_error_mps_radps",
    "periodicity": "periodicity_error_m_rad",
    "speed_error": "speed_error_mps",
    "torque_ratio": "torque_limit_ratio",  # |tau| / limit
    "joint_limit_excess": "joint_limit_excess_rad",
}
"""Names, with units, of the verification attributes (``docs/library-format.md``)."""


def verification_attribute(key: str) -> str:
    """The schema-1.1 name of a verification entry: ``verify_<check>`` gets its unit; any other
    key (already current, or one this gaitlib does not know) is kept."""
    if key.startswith(LEGACY_VERIFY_PREFIX):
        return VERIFICATION_ATTRIBUTES.get(key[len(LEGACY_VERIFY_PREFIX) :], key)
    return key


READABLE_MAJORS = frozenset({1, 2})
"""Major versions this gaitlib reads (any minor)."""


def check_name(field: str, name: object) -> str:
    """Checks that ``name`` is a safe HDF5 name and returns it.

    Args:
        field: What the name is for, used in the error message.
        name: The candidate name.

    Raises:
        ConfigError: ``name`` is not a string matching :data:`NAME_PATTERN`, is ``"."`` or
            ``".."``, or is longer than :data:`MAX_NAME_LENGTH`.
    """
    allowed = (
        f"a string of 1..{MAX_NAME_LENGTH} characters from [A-Za-z0-9_.-], other than '.' and '..'"
    )
    if (
        not isinstance(name, str)
        or NAME_PATTERN.fullmatch(name) is None
        or name in (".", "..")
        or len(name) > MAX_NAME_LENGTH
    ):
        raise ConfigError(field, name, allowed)
    return name


def check_path_name(field: str, name: object) -> str:
    """Checks a relative HDF5 path made of safe names separated by ``/`` (``"alip/L"``).

    Raises:
        ConfigError: A segment is not a safe name (see :func:`check_name`).
    """
    if not isinstance(name, str):
        raise ConfigError(field, name, "a string of names separated by '/'")
    for segment in name.split("/"):
        try:
            check_name(field, segment)
        except ConfigError as err:
            raise ConfigError(field, name, f"'/'-separated segments, each {err.allowed}") from err
    return name


def default_gait_id(incline_deg: float, speed_mps: float) -> str:
    """Returns the conventional id of the gait at (incline, speed).

    The id resolves 0.1 deg and 0.01 m/s, for example ``default_gait_id(8, 0.5) ==
    "incline_08.0deg_speed_0.50mps"`` and ``default_gait_id(-2.5, 1.0) ==
    "incline_-02.5deg_speed_1.00mps"``.

    Args:
        incline_deg: Ground incline, positive uphill [deg].
        speed_mps: Forward walking speed [m/s].

    Raises:
        ConfigError: A value is not finite.
    """
    for field, value in (("incline_deg", incline_deg), ("speed_mps", speed_mps)):
        if not math.isfinite(value):
            raise ConfigError(field, value, "a finite number")
    incline = round(float(incline_deg), 1)
    speed = round(float(speed_mps), 2)
    incline_sign = "-" if incline < 0 else ""
    speed_sign = "-" if speed < 0 else ""
    return f"incline_{incline_sign}{abs(incline):04.1f}deg_speed_{speed_sign}{abs(speed):.2f}mps"
