"""Parsing an open library file into records, checking every required item (private).

Every problem is reported as a :class:`~gaitlib.library.errors.LibraryFileError` naming the
file and the item (``/gaits/g/domains/0/q`` for a dataset or group, ``/gaits/g@phase`` for an
attribute); record validation errors are converted the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from gaitlib.errors import ConfigError
from gaitlib.library.domain import DomainRecord
from gaitlib.library.errors import LibraryFileError, SchemaVersionError
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.records import (
    MAX_DYNAMICS_RESIDUAL,
    VERIFIED,
    GaitRecord,
    SolverStats,
    Table,
)
from gaitlib.library.schema import (
    BASE_NV,
    DOMAIN_DATASETS,
    DOMAINS_GROUP,
    FORMAT_NAME,
    GAITS_GROUP,
    MODEL_GROUP,
    PROVENANCE_GROUP,
    READABLE_MAJORS,
    SCHEMA_VERSION,
    SETTINGS_GROUP,
    TABLES_GROUP,
    VERIFICATION_GROUP,
    WRENCH_SIZE,
    SchemaVersion,
)


def parse_library(path: Path, h5: h5py.File) -> dict[str, Any]:
    """Returns the fields of a :class:`~gaitlib.library.reader.GaitLibrary` read from ``h5``.

    Raises:
        LibraryFileError: A required item is missing, of the wrong type or shape, or invalid.
        SchemaVersionError: The schema major version is not readable.
    """
    return _Parser(path, h5).library()


class _Parser:
    """Turns an open HDF5 file into records, checking every required item on the way."""

    def __init__(self, path: Path, h5: h5py.File) -> None:
        self.path = path
        self.h5 = h5

    def fail(self, item: str, reason: str) -> LibraryFileError:
        return LibraryFileError(self.path, reason, item=item)

    def build(self, item: str, cls: type, **kwargs: Any) -> Any:
        try:
            return cls(**kwargs)
        except ConfigError as err:
            raise self.fail(item, f"invalid content: {err}") from err

    def attr(self, obj: h5py.HLObject, name: str, kind: type) -> Any:
        item = f"{obj.name}@{name}"
        if name not in obj.attrs:
            raise self.fail(item, f"missing required attribute {name!r}")
        value = obj.attrs[name]
        converted = _as_kind(value, kind)
        if converted is None:
            raise self.fail(item, f"attribute is {value!r}, expected a {kind.__name__}")
        return converted

    def group(self, parent: h5py.Group, name: str, *, required: bool = True) -> h5py.Group | None:
        item = f"{parent.name.rstrip('/')}/{name}"
        if name not in parent:
            if required:
                raise self.fail(item, f"missing required group {name!r}")
            return None
        obj = parent[name]
        if not isinstance(obj, h5py.Group):
            raise self.fail(item, "is a dataset, expected a group")
        return obj

    def dataset(self, group: h5py.Group, name: str) -> h5py.Dataset:
        item = f"{group.name}/{name}"
        if name not in group:
            raise self.fail(item, f"missing required dataset {name!r}")
        obj = group[name]
        if not isinstance(obj, h5py.Dataset):
            raise self.fail(item, "is a group, expected a dataset")
        return obj

    def floats(
        self, group: h5py.Group, name: str, shape: Sequence[int | None], rule: str
    ) -> np.ndarray:
        obj = self.dataset(group, name)
        if obj.dtype.kind not in "fiu":
            raise self.fail(obj.name, f"dtype {obj.dtype}, expected a real numeric array")
        fits = len(obj.shape) == len(shape) and all(
            want is None or want == have for want, have in zip(shape, obj.shape, strict=False)
        )
        if not fits:
            raise self.fail(obj.name, f"shape {obj.shape}, expected {rule}")
        return np.asarray(obj[()], dtype=np.float64)

    def strings(self, group: h5py.Group, name: str) -> tuple[str, ...]:
        obj = self.dataset(group, name)
        if h5py.check_string_dtype(obj.dtype) is None or obj.ndim != 1:
            raise self.fail(obj.name, f"dtype {obj.dtype}, shape {obj.shape}: expected 1-D strings")
        return tuple(str(value) for value in obj.asstr()[()])

    def free_attrs(self, obj: h5py.HLObject | None) -> dict[str, object]:
        if obj is None:
            return {}
        values = {}
        for key in obj.attrs:  # indexing, unlike .items(), raises on a broken attribute
            value = obj.attrs[key]
            converted = _as_free_value(value)
            if converted is None:
                raise self.fail(f"{obj.name}@{key}", f"unsupported attribute value {value!r}")
            values[key] = converted
        return values

    def library(self) -> dict[str, Any]:
        """Checks the root and returns the :class:`GaitLibrary` fields read from the file."""
        root = self.h5
        if "format" not in root.attrs:
            raise self.fail("/@format", "missing root attribute 'format': not a gaitlib library")
        found_format = _as_kind(root.attrs["format"], str)
        if found_format != FORMAT_NAME:
            reason = f"format is {found_format!r}, expected {FORMAT_NAME!r}: not a gaitlib library"
            raise self.fail("/@format", reason)
        text = self.attr(root, "schema_version", str)
        try:
            version = SchemaVersion.parse(text)
        except ValueError as err:
            raise self.fail("/@schema_version", str(err)) from err
        if version.major not in READABLE_MAJORS:
            advice = (
                "upgrade gaitlib to read it"
                if version.major > max(READABLE_MAJORS)
                else "regenerate the library with this gaitlib"
            )
            raise SchemaVersionError(self.path, str(SCHEMA_VERSION), str(version), advice)
        model = self.model(self.group(root, MODEL_GROUP))
        gaits_group = self.group(root, GAITS_GROUP)
        return {
            "model": model,
            "gaits": [self.gait(self.group(gaits_group, name), model) for name in gaits_group],
            "provenance": self.free_attrs(self.group(root, PROVENANCE_GROUP, required=False)),
            "schema_version": version,
            "created_utc": self.attr(root, "created_utc", str),
            "modified_utc": _as_kind(root.attrs.get("modified_utc"), str),
            "gaitlib_version": self.attr(root, "gaitlib_version", str),
            "path": self.path,
        }

    def model(self, group: h5py.Group) -> ModelInfo:
        joint_names = self.strings(group, "joint_names")
        nv = BASE_NV + len(joint_names)
        armature = None
        if "armature" in group:
            armature = self.floats(group, "armature", (nv,), f"(nv,) = ({nv},)")
        return self.build(
            group.name,
            ModelInfo,
            name=self.attr(group, "name", str),
            urdf_sha256=self.attr(group, "urdf_sha256", str),
            joint_names=joint_names,
            actuator_names=self.strings(group, "actuator_names"),
            output_names=self.strings(group, "output_names"),
            armature=armature,
        )

    def gait(self, group: h5py.Group, model: ModelInfo) -> GaitRecord:
        degree = self.attr(group, "bezier_degree", int)
        domains_group = self.group(group, DOMAINS_GROUP)
        names = sorted(domains_group, key=lambda name: (len(name), name))
        if not names or names != [str(k) for k in range(len(names))]:
            raise self.fail(domains_group.name, f"domains must be named 0..K-1, found {names}")
        domains = tuple(
            self.domain(self.group(domains_group, name), model, degree) for name in names
        )
        solver = self.build(
            group.name,
            SolverStats,
            status=self.attr(group, "solver_status", str),
            iterations=self.attr(group, "solver_iterations", int),
            wall_time_s=self.attr(group, "solver_wall_time_s", float),
            objective=self.attr(group, "objective", float),
            max_constraint_violation=self.attr(group, "max_constraint_violation", float),
        )
        verification = {
            VERIFIED: self.attr(group, VERIFIED, bool),
            MAX_DYNAMICS_RESIDUAL: self.attr(group, MAX_DYNAMICS_RESIDUAL, float),
            **self.free_attrs(self.group(group, VERIFICATION_GROUP, required=False)),
        }
        tables_group = self.group(group, TABLES_GROUP, required=False)
        tables = {}
        for name in tables_group or ():
            table = self.group(tables_group, name)
            members = {key: table[key] for key in table}  # .items() would hide broken links
            arrays = {k: m[()] for k, m in members.items() if isinstance(m, h5py.Dataset)}
            tables[name] = self.build(
                table.name, Table, arrays=arrays, attrs=self.free_attrs(table)
            )
        return self.build(
            group.name,
            GaitRecord,
            gait_id=group.name.rsplit("/", 1)[-1],
            incline_deg=self.attr(group, "incline_deg", float),
            speed_mps=self.attr(group, "speed_mps", float),
            step_duration_s=self.attr(group, "step_duration_s", float),
            bezier_degree=degree,
            phase=self.attr(group, "phase", str),
            friction_coefficient=self.attr(group, "friction_coefficient", float),
            domains=domains,
            solver=solver,
            verification=verification,
            settings=self.free_attrs(self.group(group, SETTINGS_GROUP, required=False)),
            tables=tables,
        )

    def domain(self, group: h5py.Group, model: ModelInfo, degree: int) -> DomainRecord:
        t = self.floats(group, "t", (None,), "(N,)")
        n, nv, n_act = t.shape[0], model.nv, len(model.actuator_names)
        n_out = len(model.output_names)
        shapes = {
            "q": ((n, model.nq), f"(N, nq) = ({n}, {model.nq})"),
            "v": ((n, nv), f"(N, nv) = ({n}, {nv})"),
            "a": ((n, nv), f"(N, nv) = ({n}, {nv})"),
            "tau": ((n, n_act), f"(N, n_actuators) = ({n}, {n_act})"),
            "wrench": ((n, WRENCH_SIZE), f"(N, 6) = ({n}, 6)"),
            "alpha": ((n_out, degree + 1), f"(n_outputs, degree + 1) = ({n_out}, {degree + 1})"),
        }
        arrays = {
            name: self.floats(group, name, shape, rule) for name, (shape, rule) in shapes.items()
        }
        extras: dict[str, np.ndarray] = {}

        def collect(name: str, obj: h5py.HLObject) -> None:
            if isinstance(obj, h5py.Dataset) and name.split("/")[0] not in DOMAIN_DATASETS:
                extras[name] = np.asarray(obj[()])

        group.visititems(collect)
        return self.build(
            group.name,
            DomainRecord,
            stance=self.attr(group, "stance", str),
            contact_frame=self.attr(group, "contact_frame", str),
            t=t,
            extras=extras,
            **arrays,
        )


def _as_free_value(value: object) -> object:
    """Converts an HDF5 attribute value to a Python str, bool, int or float, or a numeric
    array; returns ``None`` for anything else."""
    if isinstance(value, bytes | np.bytes_):
        try:
            return value.decode("utf-8")
        except UnicodeDecodeError:
            return None
    if isinstance(value, str):
        return value
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value)
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return value
    return None


def _as_kind(value: object, kind: type) -> Any:
    """Converts an HDF5 attribute value to ``kind`` (str, bool, int, float); ``None`` if not.

    Integers are accepted for floats, and 0/1 integers for booleans (other writers than h5py
    have no boolean type).
    """
    value = _as_free_value(value)
    is_bool, is_int = isinstance(value, bool), isinstance(value, int)
    if kind is str:
        return value if isinstance(value, str) else None
    if kind is bool:
        return value if is_bool else (bool(value) if is_int and value in (0, 1) else None)
    if kind is int:
        return value if is_int and not is_bool else None
    if kind is float:
        return float(value) if isinstance(value, int | float) and not is_bool else None
    return None
