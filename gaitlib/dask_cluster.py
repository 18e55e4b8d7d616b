"""The Dask client every parallel stage uses: a local cluster, or a running scheduler.

A library build (:mod:`gaitlib.generation.dask`) and the Monte Carlo experiments
(:mod:`gaitlib.sim.montecarlo`) both go through :func:`dask_client`, so a local cluster and a
real one (``--scheduler ADDR``, checked first by :func:`gaitlib.cli_checks.scheduler_address`)
take the same code path. Dask is imported only when this is called.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator

__all__ = ["dask_client"]


@contextlib.contextmanager
def dask_client(workers: int, scheduler: str | None = None) -> Iterator:
    """A ``distributed.Client``: on a local cluster of ``workers`` single-threaded processes
    (IPOPT, CasADi and MuJoCo each run one job per process), or on ``scheduler`` when given.

    Leaving the block closes the client and a local cluster (its workers are stopped).
    """
    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        if scheduler is None:
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.WARNING,
                )
            )
            client = stack.enter_context(Client(cluster))
        else:
            client = stack.enter_context(Client(scheduler))
        yield client
