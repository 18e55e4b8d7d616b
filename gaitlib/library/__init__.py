"""The gait-library file format: records, HDF5 writer and reader, interpolation.

A library file holds the gaits of one robot model over a range of (incline, speed) operating
points; ``docs/library-format.md`` specifies the layout. Typical use::

    from gaitlib.library import GaitLibrary, write_library

    write_library("cassie.h5", model_info, gaits)           # atomic, locked
    library = GaitLibrary.open("cassie.h5")                 # read-only, fully in memory
    gait = library.gait_at(incline_deg=3.0, speed_mps=0.6)  # stored or interpolated

Besides the format core (schema, records, parser, reader, writer, lock, interpolation), the
package holds what works on a file alone: :mod:`.inspect` (summary, re-verification through
:mod:`gaitlib.verification`), :mod:`.plots`, :mod:`.exports` and :mod:`.manipulate`. Filling a
file with optimized gaits is :mod:`gaitlib.generation`; this package imports neither it nor
:mod:`gaitlib.optimization` (``tests/test_import_layers.py``).
"""

from gaitlib.library.domain import DomainRecord, Stance
from gaitlib.library.errors import (
    GaitNotFound,
    IncompatibleGaitsError,
    LibraryFileError,
    LibraryLockedError,
    ModelMismatchError,
    OutsideLibraryRange,
    SchemaVersionError,
)
from gaitlib.library.interpolated import InterpolatedDomain, InterpolatedGait, gait_at
from gaitlib.library.interpolation import (
    INCLINE_SCALE_DEG,
    SPEED_SCALE_MPS,
    InterpolationMethod,
    Stencil,
    stencil,
)
from gaitlib.library.lock import library_lock, lock_path_for
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.reader import GaitLibrary, read_library
from gaitlib.library.records import GaitRecord, Phase, SolverStats, Table
from gaitlib.library.schema import (
    FORMAT_NAME,
    SCHEMA_VERSION,
    SchemaVersion,
    default_gait_id,
)
from gaitlib.library.writer import WriteMode, write_library

__all__ = [
    "FORMAT_NAME",
    "INCLINE_SCALE_DEG",
    "SCHEMA_VERSION",
    "SPEED_SCALE_MPS",
    "DomainRecord",
    "GaitLibrary",
    "GaitNotFound",
    "GaitRecord",
    "IncompatibleGaitsError",
    "InterpolatedDomain",
    "InterpolatedGait",
    "InterpolationMethod",
    "LibraryFileError",
    "LibraryLockedError",
    "ModelInfo",
    "ModelMismatchError",
    "OutsideLibraryRange",
    "Phase",
    "SchemaVersion",
    "SchemaVersionError",
    "SolverStats",
    "Stance",
    "Stencil",
    "Table",
    "WriteMode",
    "default_gait_id",
    "gait_at",
    "library_lock",
    "lock_path_for",
    "read_library",
    "stencil",
    "write_library",
]
