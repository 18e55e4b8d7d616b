"""Editing a stored gait's Bézier control points into a new gait, without re-optimizing it.

:func:`edit_gait` applies :func:`gaitlib.bezier.hold_start` (the stair-stepping practice of
moving the swing foot's sagittal control points towards the initial one) to chosen outputs of
every domain and stores the result under a new id. The stored samples (``q``, ``tau``,
``wrench``...) stay those of the source gait, so the new gait is honestly marked unverified:
``verified = False``, ``max_dynamics_residual = NaN``, and ``edit.*`` settings say what was done.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from gaitlib.bezier import hold_start
from gaitlib.errors import ConfigError
from gaitlib.library.reader import GaitLibrary
from gaitlib.library.records import GaitRecord
from gaitlib.library.schema import check_name
from gaitlib.library.writer import WriteMode, write_library

DEFAULT_OUTPUTS = ("swing_foot_x",)


def edited_record(
    record: GaitRecord,
    output_names: Sequence[str],
    new_id: str,
    outputs: Sequence[str | int] = DEFAULT_OUTPUTS,
    amount: float = 0.5,
    n_points: int | None = None,
) -> GaitRecord:
    """A copy of ``record`` under ``new_id`` with ``hold_start`` applied to ``outputs``.

    Args:
        record: The source gait.
        output_names: The library's output names (row order of ``alpha``).
        new_id: Id of the new gait.
        outputs: Output names or row indices to edit (the swing foot's x by default).
        amount: How far to pull the interior control points towards the first, in [0, 1].
        n_points: Interior points at full weight (see :func:`gaitlib.bezier.hold_start`).

    Raises:
        ConfigError: An unknown output, or ``amount``/``n_points`` out of range.
    """
    check_name("new_id", new_id)
    rows = []
    for output in outputs:
        if isinstance(output, str):
            if output not in output_names:
                raise ConfigError("outputs", output, f"one of {', '.join(output_names)}")
            rows.append(list(output_names).index(output))
        else:
            rows.append(int(output))
    domains = tuple(
        replace(d, alpha=hold_start(d.alpha, rows, amount, n_points)) for d in record.domains
    )
    settings = {
        **record.settings,
        "edit.source_gait_id": record.gait_id,
        "edit.operation": "hold_start",
        "edit.outputs": ",".join(output_names[r] for r in rows),
        "edit.amount": float(amount),
        "edit.n_points": -1 if n_points is None else int(n_points),
        "edit.reoptimized": False,
        "edit.note": "alpha edited; samples are the source gait's and were not re-verified",
    }
    return replace(
        record,
        gait_id=new_id,
        domains=domains,
        verification={"verified": False, "max_dynamics_residual": math.nan},
        settings=settings,
        tables={},
    )


def edit_gait(
    path: Path | str,
    gait_id: str,
    new_id: str,
    outputs: Sequence[str | int] = DEFAULT_OUTPUTS,
    amount: float = 0.5,
    n_points: int | None = None,
    *,
    out: Path | str | None = None,
) -> Path:
    """Writes an edited copy of gait ``gait_id`` of ``path`` as ``new_id`` into a library file.

    A library holds one gait per (incline, speed) point, so the edited gait (same point as its
    source) goes into another file: ``out``, by default ``<new_id>.h5`` next to ``path``. An
    existing ``out`` of the same model is updated.

    Returns:
        The file written.

    Raises:
        GaitNotFound: ``gait_id`` is not in the library.
        ConfigError: Bad outputs, amount or n_points, or ``out`` is ``path``.
        LibraryFileError: The library cannot be read, or ``out`` cannot be written.
    """
    path = Path(path)
    out = Path(out) if out is not None else path.with_name(f"{new_id}.h5")
    if out.resolve() == path.resolve():
        raise ConfigError(
            "out",
            str(out),
            "another file than the source library (it already holds a gait at this point)",
        )
    library = GaitLibrary.open(path)
    record = edited_record(
        library.gait(gait_id), library.model.output_names, new_id, outputs, amount, n_points
    )
    mode = WriteMode.UPDATE if out.exists() else WriteMode.REPLACE
    provenance = {"command": f"edit {gait_id} -> {new_id}", "edit_source_file": str(path)}
    return write_library(out, library.model, [record], provenance=provenance, mode=mode)
