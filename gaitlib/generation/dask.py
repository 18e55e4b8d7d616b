"""Running warm-start chains of a build on Dask (``dask.distributed``).

Each chain becomes a sequence of tasks, one per gait, each depending on its predecessor's
outcome so that it starts from the nearest solved neighbour; a chain is pinned to one worker so
that the worker's cached problem (one set-up per worker) serves the whole chain. The client
receives outcomes as they complete and hands them to a callback, which writes the file: workers
never write. Dask is imported only here (the client: :mod:`gaitlib.dask_cluster`), and only
when a build asks for more than one worker or a scheduler (``--scheduler ADDR``: a running
cluster, the same path as a local one).
"""

from __future__ import annotations

import secrets
from collections.abc import Callable, Sequence

from gaitlib.dask_cluster import dask_client
from gaitlib.generation.backend import BackendFactory
from gaitlib.generation.runner import run_gait
from gaitlib.generation.tasks import GaitOutcome, GaitTask


def run_on_dask(
    chains: Sequence[Sequence[GaitTask]],
    factory: BackendFactory,
    on_outcome: Callable[[GaitOutcome], None],
    *,
    workers: int,
    scheduler: str | None = None,
) -> None:
    """Solves the chains in parallel and calls ``on_outcome`` (in this process) for each gait.

    Args:
        chains: Ordered warm-start chains (:func:`~gaitlib.generation.chains.split_chains`).
        factory: Picklable factory of the back end each worker keeps.
        on_outcome: Called with each outcome as it arrives, in completion order.
        workers: Worker processes of the local cluster (when ``scheduler`` is ``None``).
        scheduler: Address of a running scheduler to use instead of a local cluster.
    """
    from distributed import as_completed

    with dask_client(workers, scheduler) as client:
        addresses = sorted(client.scheduler_info()["workers"])
        token = secrets.token_hex(4)
        tasks = {}
        futures = []
        for k, chain in enumerate(chains):
            pin = [addresses[k % len(addresses)]] if addresses else None
            previous = None
            for task in chain:
                previous = client.submit(
                    run_gait,
                    task,
                    previous,
                    factory,
                    key=f"gait-{task.gait_id}-{token}",
                    workers=pin,
                    allow_other_workers=True,
                    pure=False,
                )
                tasks[previous.key] = task
                futures.append(previous)
        for future in as_completed(futures):
            try:
                outcome = future.result()
            except Exception as err:  # the worker died or the task could not run
                task = tasks[future.key]
                outcome = GaitOutcome(
                    task.gait_id,
                    task.point,
                    False,
                    None,
                    f"worker error: {type(err).__name__}: {err}",
                    "?",
                    0.0,
                    -1,
                )
            on_outcome(outcome)
            future.release()
