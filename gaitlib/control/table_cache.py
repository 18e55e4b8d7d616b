"""Lateral foot-placement tables of gaits that do not store one, built once per machine.

A library gait may carry its lateral :class:`~gaitlib.alip.FootPlacementTable`; the gaits the
controller interpolates (speed ladders, inclines) do not, and building a table integrates the
ALIP over its whole grid (about 1.5 s per domain on the 2-core machine, most of a controller's
build). :func:`placement_table` keeps each built table in the user cache
(:mod:`gaitlib.cache`, folder ``placement_tables``) as a ``.npz`` of the table's documented
array form (:meth:`FootPlacementTable.to_arrays`, schema ``TABLE_SCHEMA_VERSION``), named by a
hash of the nominal lateral step, the grid, the placement settings, that schema version and
the ALIP pivot's name (:data:`gaitlib.model.pivot.PIVOT_NAME`: a table about another point is
another table even where the samples happen to agree). An
entry that cannot be read is rebuilt.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gaitlib.alip import (
    TABLE_SCHEMA_VERSION,
    FootPlacementTable,
    LateralFootPlacement,
    NominalStep,
    TableGridSpec,
    build_placement_table,
)
from gaitlib.cache import cache_dir, digest, write_atomic
from gaitlib.model.pivot import PIVOT_NAME

__all__ = ["placement_table"]

_KIND = "placement_tables"


def _key(step: NominalStep, grid: TableGridSpec, placement: LateralFootPlacement) -> str:
    arrays = []
    for f in dataclasses.fields(step):
        value = getattr(step, f.name)
        if f.name == "plane" or value is None:
            arrays.append(f"{f.name}={value}")
        else:
            arrays.append(np.ascontiguousarray(np.asarray(value, dtype=float)).tobytes())
    return digest(
        f"table-schema-{TABLE_SCHEMA_VERSION}",
        f"pivot-{PIVOT_NAME}",
        step.plane.value,
        repr(grid),
        repr(placement.config),
        *arrays,
    )


def placement_table(
    step: NominalStep, grid: TableGridSpec, *, use_cache: bool = True
) -> FootPlacementTable:
    """The lateral table of ``step`` on ``grid``: from the cache, else built (and cached)."""
    placement = LateralFootPlacement(step)
    if not use_cache:
        return build_placement_table(placement, grid)
    path = cache_dir(_KIND) / f"{_key(step, grid, placement)}.npz"
    if path.exists():
        try:
            with np.load(path, allow_pickle=False) as stored:
                return FootPlacementTable.from_arrays({k: stored[k] for k in stored.files})
        except Exception:  # unreadable or from another schema: rebuild it
            path.unlink(missing_ok=True)
    table = build_placement_table(placement, grid)
    write_atomic(path, lambda f: np.savez(f, **table.to_arrays()))
    return table
