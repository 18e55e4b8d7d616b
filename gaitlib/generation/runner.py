"""Running a warm-start chain: one gait at a time, each from its predecessor's outcome.

:func:`run_gait` solves one gait of a chain from the outcome of its predecessor and never
raises for a failed gait; it is the unit of work both in this process (:func:`run_chain`) and
on Dask workers (:mod:`gaitlib.generation.dask`). Either way each outcome is handed to the
caller, which writes the file.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace

from gaitlib.generation.backend import BackendFactory, backend_for, failure_reason
from gaitlib.generation.recipe import settings_sha256
from gaitlib.generation.tasks import COLD, GaitOutcome, GaitTask

SETTINGS_HASH_KEY = "build.settings_sha256"
RECIPE_HASH_KEY = "build.recipe_sha256"
WARM_START_KEY = "build.warm_start"


def run_gait(task: GaitTask, previous: GaitOutcome | None, factory: BackendFactory) -> GaitOutcome:
    """Solves one gait of a chain, warm-started from the nearest solved neighbour.

    Never raises for a failed gait: the failure is returned in the outcome (so a Dask chain
    goes on past it). The record gets the ``build.*`` settings (settings hash, recipe hash,
    warm start).
    """
    warm = task.stored_warm
    if warm is None and previous is not None:
        warm = previous.next_warm
    warm_from = warm.gait_id if warm is not None else COLD
    t0 = time.perf_counter()
    try:
        record = backend_for(factory).solve_gait(task, warm)
        settings = {
            **record.settings,
            SETTINGS_HASH_KEY: settings_sha256(task.spec.settings()),
            RECIPE_HASH_KEY: task.recipe_sha256,
            WARM_START_KEY: warm_from,
        }
        record = replace(record, settings=settings)
    except Exception as err:  # a failed gait must not stop the chain
        return GaitOutcome(
            task.gait_id,
            task.point,
            False,
            None,
            failure_reason(err),
            warm_from,
            time.perf_counter() - t0,
            int(getattr(err, "iterations", -1)),
            warm,
        )
    return GaitOutcome(
        task.gait_id,
        task.point,
        True,
        record,
        "",
        warm_from,
        time.perf_counter() - t0,
        record.solver.iterations,
        record,
    )


def run_chain(
    chain: Sequence[GaitTask], factory: BackendFactory, on_outcome: Callable[[GaitOutcome], None]
) -> None:
    """Solves one chain in this process, in order, and calls ``on_outcome`` after each gait."""
    previous = None
    for task in chain:
        previous = run_gait(task, previous, factory)
        on_outcome(previous)
