"""Reading gait-library files into memory: :class:`GaitLibrary`.

A library is read completely and the file closed before :meth:`GaitLibrary.open` returns (the
files are small). Files are opened read-only and never modified. Whatever is wrong with a file,
missing, truncated, corrupt, another format or malformed, the reader raises a
:class:`~gaitlib.library.errors.LibraryFileError` naming the file and, when it can, the bad item;
the low-level h5py error is chained as its cause.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py

from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.library import _checks as check
from gaitlib.library.errors import GaitNotFound, LibraryFileError
from gaitlib.library.interpolated import InterpolatedGait, gait_at
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.parser import parse_library
from gaitlib.library.records import GaitRecord, check_library_gaits
from gaitlib.library.schema import (
    SCHEMA_VERSION,
    SchemaVersion,
    check_name,
    verification_attribute,
)


def checked_provenance(provenance: Mapping[str, object]) -> dict[str, check.ScalarValue]:
    """Validates provenance attributes: safe names, str/bool/int/float values.

    Raises:
        ConfigError: A key is not a safe name or a value is not a scalar.
    """
    return {
        check_name("provenance", key): check.scalar(f"provenance[{key!r}]", value)
        for key, value in provenance.items()
    }


@dataclass(frozen=True, eq=False)
class GaitLibrary(check.ExactEquality):
    """A gait library held in memory, usually read from a file with :meth:`open`.

    Attributes:
        model: The model every gait was generated with.
        gaits: Gait id → record, sorted by id (a sequence of records is also accepted).
        provenance: Free attributes describing how the file was made.
        schema_version: The schema version of the file read (this gaitlib's for new ones).
        created_utc: When the file was first written, ISO 8601, if known.
        modified_utc: When the file was last written, ISO 8601, if known.
        gaitlib_version: The gaitlib version that wrote the file, if known.
        path: The file read, or ``None`` for a library built in memory.
    """

    model: ModelInfo
    gaits: Mapping[str, GaitRecord]
    provenance: Mapping[str, check.ScalarValue] = field(default_factory=dict)
    schema_version: SchemaVersion = SCHEMA_VERSION
    created_utc: str | None = None
    modified_utc: str | None = None
    gaitlib_version: str | None = None
    path: Path | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, ModelInfo):
            raise ConfigError("GaitLibrary.model", type(self.model).__name__, "a ModelInfo")
        records = list(self.gaits.values() if isinstance(self.gaits, Mapping) else self.gaits)
        check_library_gaits(self.model, records)
        if isinstance(self.gaits, Mapping):
            for key, gait in self.gaits.items():
                if key != gait.gait_id:
                    raise ConfigError(f"GaitLibrary.gaits[{key!r}].gait_id", gait.gait_id, key)
        gaits = {gait.gait_id: gait for gait in sorted(records, key=lambda g: g.gait_id)}
        object.__setattr__(self, "gaits", check.frozen(gaits))
        object.__setattr__(self, "provenance", check.frozen(checked_provenance(self.provenance)))
        if self.path is not None:
            object.__setattr__(self, "path", Path(self.path))
        if isinstance(self.schema_version, str):
            object.__setattr__(self, "schema_version", SchemaVersion.parse(self.schema_version))

    @classmethod
    def open(cls, path: Path | str) -> GaitLibrary:
        """Reads a library file completely, read-only, and closes it.

        Args:
            path: The library file.

        Raises:
            LibraryFileError: The file is missing, not HDF5, truncated, corrupt, not a gaitlib
                library, or malformed (a required item is missing or has the wrong shape).
            SchemaVersionError: The file's schema major version is not readable by this
                gaitlib (newer: upgrade gaitlib).
        """
        path = Path(path)
        if not path.exists():
            raise LibraryFileError(path, "no such file; check the path or generate the library")
        if not path.is_file():
            raise LibraryFileError(path, "not a regular file")
        try:
            h5 = h5py.File(path, "r")
        except OSError as err:
            raise LibraryFileError(
                path, f"not a readable HDF5 file (truncated, corrupt or another format): {err}"
            ) from err
        try:
            with h5:
                contents = parse_library(path, h5)
        except GaitlibError:
            raise
        except (OSError, KeyError, ValueError, TypeError, RuntimeError) as err:
            raise LibraryFileError(
                path, f"corrupt content ({type(err).__name__}: {err}); regenerate the file"
            ) from err
        contents["gaits"] = [_current_names(gait) for gait in contents["gaits"]]
        try:
            return cls(**contents)
        except ConfigError as err:
            raise LibraryFileError(path, f"invalid library: {err}", item="/gaits") from err

    @property
    def gait_ids(self) -> tuple[str, ...]:
        """The stored gait ids, sorted."""
        return tuple(self.gaits)

    def gait(self, gait_id: str) -> GaitRecord:
        """Returns the stored gait ``gait_id``.

        Raises:
            GaitNotFound: No such gait; the error lists the available ids.
        """
        try:
            return self.gaits[gait_id]
        except KeyError as err:
            raise GaitNotFound(gait_id, self.gait_ids, self.path) from err

    def gait_at(
        self, incline_deg: float, speed_mps: float, *, clamp: bool = False
    ) -> InterpolatedGait:
        """Returns the gait at (incline, speed): the stored one, or one interpolated.

        See :mod:`gaitlib.library.interpolation` for the rules and
        :mod:`gaitlib.library.interpolated` for what is blended.

        Raises:
            OutsideLibraryRange: The point is not covered and ``clamp`` is false.
            IncompatibleGaitsError: The neighbouring gaits cannot be blended.
        """
        return gait_at(tuple(self.gaits.values()), incline_deg, speed_mps, clamp=clamp)

    def __len__(self) -> int:
        return len(self.gaits)

    def __contains__(self, gait_id: object) -> bool:
        return gait_id in self.gaits

    def __iter__(self) -> Iterator[GaitRecord]:
        return iter(self.gaits.values())


def _current_names(gait: GaitRecord) -> GaitRecord:
    """The gait with schema-1.0 verification names (``verify_<check>``) renamed to 1.1's."""
    if all(verification_attribute(k) == k for k in gait.verification):
        return gait
    renamed = {verification_attribute(k): v for k, v in gait.verification.items()}
    return replace(gait, verification=renamed)


def read_library(path: Path | str) -> GaitLibrary:
    """Reads a library file; same as :meth:`GaitLibrary.open`."""
    return GaitLibrary.open(path)
