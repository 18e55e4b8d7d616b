"""Writing gait-library files atomically, under the library's write lock.

A write never modifies a library file in place. It builds a complete new file next to the
target (``.NAME.<random>.tmp`` in the same directory), flushes it to disk with ``fsync`` and
moves it over the target with :func:`os.replace`, which is atomic on POSIX file systems. An
exception at any point removes the temporary file and leaves the previous library untouched.
``mode="update"`` is copy-on-write: the existing gaits are read into memory and written again,
with the new ones, into the new file. A sidecar lock (:mod:`gaitlib.library.lock`) makes a
second concurrent writer fail instead of racing.

Encoding choices, all aimed at detecting damage instead of misreading it: the HDF5 1.10 file
format (checksummed metadata; readable by HDF5 >= 1.10), a Fletcher-32 checksum on every
non-empty dataset, and fixed-length UTF-8 strings (variable-length strings live in the
unchecksummed global heap, where corruption can hang the HDF5 library).
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable, Mapping, Sequence
from datetime import UTC, datetime
from enum import Enum
from pathlib import Path

import h5py
import numpy as np

import gaitlib
from gaitlib.errors import ConfigError
from gaitlib.library import _checks as check
from gaitlib.library.domain import DomainRecord
from gaitlib.library.errors import LibraryFileError, ModelMismatchError, SchemaVersionError
from gaitlib.library.lock import library_lock
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.reader import GaitLibrary, checked_provenance
from gaitlib.library.records import (
    MAX_DYNAMICS_RESIDUAL,
    VERIFIED,
    GaitRecord,
    check_library_gaits,
)
from gaitlib.library.schema import (
    DOMAINS_GROUP,
    FORMAT_NAME,
    GAITS_GROUP,
    MODEL_GROUP,
    PROVENANCE_GROUP,
    SCHEMA_VERSION,
    SETTINGS_GROUP,
    TABLES_GROUP,
    VERIFICATION_GROUP,
    verification_attribute,
)


class WriteMode(Enum):
    """What :func:`write_library` does with an existing file."""

    REPLACE = "replace"
    """The file will hold exactly the given gaits."""
    UPDATE = "update"
    """Existing gaits are kept unless a given gait has the same id, which replaces them."""


def write_library(
    path: Path | str,
    model: ModelInfo,
    gaits: Sequence[GaitRecord],
    *,
    provenance: Mapping[str, str | float | int] | None = None,
    mode: WriteMode | str = WriteMode.REPLACE,
) -> Path:
    """Writes gaits to a library file atomically.

    Args:
        path: The library file; its directory must exist.
        model: The model every gait was generated with.
        gaits: The gaits to write; ids and (incline, speed) points must be distinct.
        provenance: Free attributes describing how the file was made (recipe hash, recipe
            text, command line...). In update mode they are merged into the existing ones.
        mode: ``"replace"`` writes exactly ``gaits``; ``"update"`` keeps the existing gaits
            whose ids are not in ``gaits`` (and the file's ``created_utc``).

    Returns:
        The path written.

    Raises:
        ConfigError: An argument is invalid (see the message for the field).
        LibraryLockedError: Another writer is writing the same file; nothing was written.
        ModelMismatchError: Update mode, and the file was written for another model.
        SchemaVersionError: Update mode, and the file has a newer schema than this gaitlib
            writes (rewriting it would drop what this gaitlib does not know).
        LibraryFileError: Update mode and the existing file is unreadable, or the file cannot
            be written (missing directory, permissions, full disk).
    """
    path = Path(path)
    mode = check.choice("mode", mode, WriteMode)
    if not isinstance(model, ModelInfo):
        raise ConfigError("model", type(model).__name__, "a ModelInfo")
    gaits = tuple(gaits)
    check_library_gaits(model, gaits)
    new = {gait.gait_id: gait for gait in gaits}
    provenance = checked_provenance(provenance or {})
    if not path.parent.is_dir():
        raise LibraryFileError(path, f"directory {path.parent} does not exist; create it first")
    with library_lock(path):
        created_utc = _now_utc()
        merged = new
        if mode is WriteMode.UPDATE and path.exists():
            existing = GaitLibrary.open(path)
            _check_updatable(path, existing, model)
            merged = {**existing.gaits, **new}
            check_library_gaits(model, list(merged.values()))
            provenance = {**existing.provenance, **provenance}
            created_utc = existing.created_utc
        ordered = [merged[gait_id] for gait_id in sorted(merged)]

        def fill(h5: h5py.File) -> None:
            _write_root(h5, created_utc, provenance)
            _write_model(h5.create_group(MODEL_GROUP), model)
            gaits_group = h5.create_group(GAITS_GROUP)
            for gait in ordered:
                _write_gait(gaits_group.create_group(gait.gait_id), gait)

        _replace_atomically(path, fill)
    return path


def _check_updatable(path: Path, existing: GaitLibrary, model: ModelInfo) -> None:
    if existing.schema_version > SCHEMA_VERSION:
        raise SchemaVersionError(
            path,
            str(SCHEMA_VERSION),
            str(existing.schema_version),
            "rewriting it would drop items this gaitlib does not know; update it with the "
            "newer gaitlib that wrote it, or use mode='replace'",
        )
    if existing.schema_version.major < SCHEMA_VERSION.major:
        raise SchemaVersionError(
            path,
            str(SCHEMA_VERSION),
            str(existing.schema_version),
            "its alip/* extras may be about an older pivot; `gaitlib refresh-alip FILE` "
            "rewrites it in this format, or use mode='replace'",
        )
    different = existing.model.first_difference(model)
    if different is not None:
        in_file, given = getattr(existing.model, different), getattr(model, different)
        raise ModelMismatchError(path, different, in_file, given)


def _replace_atomically(path: Path, fill: Callable[[h5py.File], None]) -> None:
    """Writes a new file with ``fill`` next to ``path``, then moves it over ``path``."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        try:
            # O_EXCL: never reuse a name; mode 0o666 so that the umask applies as usual.
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            with h5py.File(tmp, "w", libver=("v110", "v110")) as h5:
                fill(h5)
            if path.exists():
                os.chmod(tmp, path.stat().st_mode & 0o7777)
            _fsync(tmp)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    except OSError as err:
        raise LibraryFileError(path, f"could not write the library: {err}") from err
    _fsync_directory(path.parent)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_directory(directory: Path) -> None:
    """Makes the rename durable; best effort, as some platforms cannot fsync directories."""
    with contextlib.suppress(OSError):
        _fsync(directory)


def _now_utc() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _fixed_strings(values: Sequence[str]) -> tuple[np.ndarray, np.dtype]:
    """Encodes strings as fixed-length UTF-8 (never variable-length, see the module doc)."""
    encoded = [value.encode("utf-8") for value in values]
    dtype = h5py.string_dtype("utf-8", max([1, *(len(item) for item in encoded)]))
    return np.array(encoded, dtype=dtype), dtype


def _set_attrs(obj: h5py.HLObject, attrs: Mapping[str, object]) -> None:
    """Sets attributes with explicit HDF5 types: bool, int64, float64, fixed UTF-8, arrays."""
    for key, value in attrs.items():
        if isinstance(value, str):
            data, dtype = _fixed_strings([value])
            obj.attrs.create(key, data[0], dtype=dtype)
        elif isinstance(value, bool | np.bool_):
            obj.attrs[key] = np.bool_(value)
        elif isinstance(value, int | np.integer):
            obj.attrs[key] = np.int64(value)
        elif isinstance(value, float | np.floating):
            obj.attrs[key] = np.float64(value)
        else:  # a numeric ndarray, validated by the records
            obj.attrs[key] = value


def _write_array(group: h5py.Group, name: str, array: np.ndarray) -> None:
    """Writes a numeric dataset; non-empty arrays get a Fletcher-32 checksum (chunked layout)."""
    checksum = array.ndim > 0 and array.size > 0
    group.create_dataset(name, data=array, fletcher32=checksum)


def _write_strings(group: h5py.Group, name: str, values: Sequence[str]) -> None:
    data, dtype = _fixed_strings(values)
    group.create_dataset(
        name, data=data, shape=(len(values),), dtype=dtype, fletcher32=bool(values)
    )


def _write_root(h5: h5py.File, created_utc: str, provenance: Mapping[str, object]) -> None:
    _set_attrs(
        h5,
        {
            "format": FORMAT_NAME,
            "schema_version": str(SCHEMA_VERSION),
            "created_utc": created_utc,
            "modified_utc": _now_utc(),
            "gaitlib_version": gaitlib.__version__,
        },
    )
    if provenance:
        _set_attrs(h5.create_group(PROVENANCE_GROUP), provenance)


def _write_model(group: h5py.Group, model: ModelInfo) -> None:
    _set_attrs(group, {"name": model.name, "urdf_sha256": model.urdf_sha256})
    _write_strings(group, "joint_names", model.joint_names)
    _write_strings(group, "actuator_names", model.actuator_names)
    _write_strings(group, "output_names", model.output_names)
    if model.armature is not None:
        _write_array(group, "armature", model.armature)


def _write_gait(group: h5py.Group, gait: GaitRecord) -> None:
    _set_attrs(
        group,
        {
            "incline_deg": gait.incline_deg,
            "speed_mps": gait.speed_mps,
            "step_duration_s": gait.step_duration_s,
            "bezier_degree": gait.bezier_degree,
            "phase": gait.phase.value,
            "friction_coefficient": gait.friction_coefficient,
            "solver_status": gait.solver.status,
            "solver_iterations": gait.solver.iterations,
            "solver_wall_time_s": gait.solver.wall_time_s,
            "objective": gait.solver.objective,
            "max_constraint_violation": gait.solver.max_constraint_violation,
            VERIFIED: gait.verification[VERIFIED],
            MAX_DYNAMICS_RESIDUAL: gait.verification[MAX_DYNAMICS_RESIDUAL],
        },
    )
    further = {
        verification_attribute(k): v
        for k, v in gait.verification.items()
        if k not in (VERIFIED, MAX_DYNAMICS_RESIDUAL)
    }
    if further:
        _set_attrs(group.create_group(VERIFICATION_GROUP), further)
    if gait.settings:
        _set_attrs(group.create_group(SETTINGS_GROUP), gait.settings)
    if gait.tables:
        tables = group.create_group(TABLES_GROUP)
        for name, table in gait.tables.items():
            table_group = tables.create_group(name)
            for array_name, array in table.arrays.items():
                _write_array(table_group, array_name, array)
            _set_attrs(table_group, table.attrs)
    domains = group.create_group(DOMAINS_GROUP)
    for k, domain in enumerate(gait.domains):
        _write_domain(domains.create_group(str(k)), domain)


def _write_domain(group: h5py.Group, domain: DomainRecord) -> None:
    _set_attrs(group, {"stance": domain.stance.value, "contact_frame": domain.contact_frame})
    for name in ("t", "q", "v", "a", "tau", "wrench", "alpha"):
        _write_array(group, name, getattr(domain, name))
    for name, array in domain.extras.items():
        _write_array(group, name, array)  # intermediate groups ("alip/") are created
