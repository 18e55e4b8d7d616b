"""What travels between a build's client and its workers: one gait to solve, what became of it.

Both are picklable (they go to Dask workers and back); library records hold read-only mapping
proxies, so they travel in a plain-dict form (:func:`record_to_plain`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

from gaitlib.library.domain import DomainRecord
from gaitlib.library.records import GaitRecord, SolverStats, Table

if TYPE_CHECKING:
    from gaitlib.optimization.spec import GaitSpec

COLD = "cold"
"""``warm_from`` of a gait solved without a warm start."""


def record_to_plain(record: GaitRecord) -> dict[str, Any]:
    """A picklable plain-dict form of a record (records hold read-only mapping proxies)."""
    return {
        **{f.name: getattr(record, f.name) for f in fields(GaitRecord)},
        "phase": record.phase.value,
        "domains": [
            {
                **{f.name: getattr(d, f.name) for f in fields(DomainRecord)},
                "stance": d.stance.value,
                "extras": dict(d.extras),
            }
            for d in record.domains
        ],
        "solver": {f.name: getattr(record.solver, f.name) for f in fields(SolverStats)},
        "verification": dict(record.verification),
        "settings": dict(record.settings),
        "tables": {
            name: {"arrays": dict(t.arrays), "attrs": dict(t.attrs)}
            for name, t in record.tables.items()
        },
    }


def record_from_plain(plain: dict[str, Any]) -> GaitRecord:
    """Inverse of :func:`record_to_plain` (the record is validated again)."""
    return GaitRecord(
        **{
            **plain,
            "domains": tuple(DomainRecord(**d) for d in plain["domains"]),
            "solver": SolverStats(**plain["solver"]),
            "tables": {name: Table(**t) for name, t in plain["tables"].items()},
        }
    )


def _pickle_records(state: dict[str, Any], names: Sequence[str]) -> dict[str, Any]:
    state = dict(state)
    for name in names:
        if state[name] is not None:
            state[name] = record_to_plain(state[name])
    return state


def _unpickle_records(obj: object, state: dict[str, Any], names: Sequence[str]) -> None:
    for name in names:
        if state[name] is not None:
            state[name] = record_from_plain(state[name])
    for key, value in state.items():
        object.__setattr__(obj, key, value)


@dataclass(frozen=True)
class GaitTask:
    """One gait to solve (picklable: it travels to Dask workers).

    Attributes:
        gait_id: Library id.
        spec: The gait's specification.
        recipe_sha256: Hash of the recipe it belongs to.
        stored_warm: A gait from the output file to start from, when it is nearer than the
            previous gait of the chain (or the task starts a chain).
    """

    gait_id: str
    spec: GaitSpec
    recipe_sha256: str
    stored_warm: GaitRecord | None = None

    @property
    def point(self) -> tuple[float, float]:
        return (float(self.spec.incline_deg), float(self.spec.speed_mps))

    def __getstate__(self) -> dict[str, Any]:
        return _pickle_records(self.__dict__, ("stored_warm",))

    def __setstate__(self, state: dict[str, Any]) -> None:
        _unpickle_records(self, state, ("stored_warm",))


@dataclass(frozen=True)
class GaitOutcome:
    """What became of one gait (picklable).

    Attributes:
        gait_id: Library id.
        point: ``(incline_deg, speed_mps)``.
        ok: Whether a verified record was produced (and, in the report, written).
        record: The record, if ``ok``.
        reason: Why the gait failed, if not ``ok``.
        warm_from: Id of the gait it started from, or ``"cold"``.
        wall_time_s: Time spent on the gait, including any coarse cold start [s].
        iterations: Solver iterations of the final solve (-1 if unknown).
        next_warm: The record the next gait of the chain should start from: this one if it
            succeeded, else the one this gait started from.
    """

    gait_id: str
    point: tuple[float, float]
    ok: bool
    record: GaitRecord | None
    reason: str
    warm_from: str
    wall_time_s: float
    iterations: int
    next_warm: GaitRecord | None = None

    def __getstate__(self) -> dict[str, Any]:
        return _pickle_records(self.__dict__, ("record", "next_warm"))

    def __setstate__(self, state: dict[str, Any]) -> None:
        _unpickle_records(self, state, ("record", "next_warm"))
