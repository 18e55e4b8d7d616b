"""Errors raised by the gait-library file format.

Every class derives from :class:`gaitlib.errors.GaitlibError`, carries the data needed to act on
it (the file path, the HDF5 item, the schema versions, the library range) and says how to fix the
problem in its message.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from gaitlib.errors import GaitlibError


class LibraryFileError(GaitlibError):
    """A library file is missing, unreadable, corrupt, malformed or could not be written.

    Attributes:
        path: The library file concerned.
        reason: What is wrong, in words.
        item: The HDF5 object concerned (``"/gaits/g/domains/0/q"``, ``"/@format"`` for a root
            attribute), or ``None`` when the problem is the whole file.
    """

    def __init__(self, path: Path | str, reason: str, item: str | None = None) -> None:
        self.path = Path(path)
        self.reason = reason
        self.item = item
        where = f"{self.path} [{item}]" if item is not None else f"{self.path}"
        super().__init__(f"{where}: {reason}")


class SchemaVersionError(LibraryFileError):
    """The file's ``schema_version`` cannot be read by this version of gaitlib.

    Attributes:
        expected: The schema version this gaitlib writes, ``"MAJOR.MINOR"``.
        found: The version stored in the file, ``"MAJOR.MINOR"``.
    """

    def __init__(self, path: Path | str, expected: str, found: str, advice: str) -> None:
        self.expected = expected
        self.found = found
        super().__init__(
            path,
            f"schema_version {found} is not readable by this gaitlib, which reads schema "
            f"{expected.split('.')[0]}.x (writes {expected}); {advice}",
            item="/@schema_version",
        )


class ModelMismatchError(LibraryFileError):
    """Gaits built for one robot model were about to be mixed into a file for another.

    Attributes:
        field: The :class:`~gaitlib.library.records.ModelInfo` field that differs.
    """

    def __init__(self, path: Path | str, field: str, in_file: object, given: object) -> None:
        self.field = field
        super().__init__(
            path,
            f"model.{field} differs: the file has {in_file!r}, the new gaits use {given!r}; "
            "write the new gaits to another file, or use mode='replace' to start over",
            item="/model",
        )


class GaitNotFound(GaitlibError, KeyError):  # noqa: N818 (name fixed by the project API)
    """No gait with the requested id is stored in the library.

    Attributes:
        gait_id: The id that was asked for.
        available: The ids the library does hold.
    """

    def __init__(self, gait_id: str, available: Sequence[str], path: Path | str | None = None):
        self.gait_id = gait_id
        self.available = tuple(available)
        self.path = Path(path) if path is not None else None
        source = f" in {self.path}" if self.path is not None else ""
        listing = ", ".join(self.available) if self.available else "(none)"
        super().__init__(f"no gait {gait_id!r}{source}; available gait ids: {listing}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return Exception.__str__(self)


class LibraryLockedError(GaitlibError):
    """Another writer holds the library's lock; nothing was written.

    Attributes:
        path: The library file.
        lock_path: The sidecar lock file that is held.
        holder: What the holder wrote in the lock file (``"pid 1234"``), if anything.
    """

    def __init__(self, path: Path | str, lock_path: Path | str, holder: str | None = None):
        self.path = Path(path)
        self.lock_path = Path(lock_path)
        self.holder = holder
        by = f" by {holder}" if holder else ""
        super().__init__(
            f"{self.path}: another writer holds {self.lock_path}{by}; nothing was written. "
            "Retry when it has finished (the lock is released automatically when the writing "
            "process exits)."
        )


class OutsideLibraryRange(GaitlibError, ValueError):  # noqa: N818 (name fixed by the API)
    """The requested (incline, speed) lies outside the region the library covers.

    Attributes:
        incline_deg: Requested incline [deg].
        speed_mps: Requested speed [m/s].
        incline_range_deg: ``(min, max)`` of the stored inclines [deg], ``None`` if empty.
        speed_range_mps: ``(min, max)`` of the stored speeds [m/s], ``None`` if empty.
    """

    def __init__(
        self,
        incline_deg: float,
        speed_mps: float,
        incline_range_deg: tuple[float, float] | None,
        speed_range_mps: tuple[float, float] | None,
        region: str,
    ) -> None:
        self.incline_deg = incline_deg
        self.speed_mps = speed_mps
        self.incline_range_deg = incline_range_deg
        self.speed_range_mps = speed_range_mps
        if incline_range_deg is None or speed_range_mps is None:
            covered = "the library is empty"
        else:
            covered = (
                f"the library covers inclines {incline_range_deg[0]:g}..{incline_range_deg[1]:g}"
                f" deg and speeds {speed_range_mps[0]:g}..{speed_range_mps[1]:g} m/s ({region})"
            )
        super().__init__(
            f"(incline {incline_deg:g} deg, speed {speed_mps:g} m/s) is outside the library: "
            f"{covered}; pass clamp=True to use the nearest covered point, or add gaits there"
        )


class IncompatibleGaitsError(GaitlibError, ValueError):
    """Gaits chosen for interpolation cannot be blended (different structure).

    Attributes:
        gait_ids: The gaits involved.
        field: The property that differs (``"phase"``, ``"bezier_degree"``, ...).
    """

    def __init__(self, gait_ids: Sequence[str], field: str, values: Sequence[object]) -> None:
        self.gait_ids = tuple(gait_ids)
        self.field = field
        pairs = ", ".join(f"{g}: {v!r}" for g, v in zip(self.gait_ids, values, strict=True))
        super().__init__(
            f"cannot interpolate between gaits that differ in {field} ({pairs}); "
            "store gaits with the same structure, or request a stored point exactly"
        )
