"""The solver back end of a build: the one place that calls the optimizer.

A :class:`GaitBackend` solves and verifies one gait into a library record. Each worker process
keeps one per factory (:func:`backend_for`), with its caches: the robot model, one built
:class:`~gaitlib.optimization.problem.GaitProblem` per problem structure, coarse and fine
(re-aimed with ``retarget``, so a worker sets a problem up once, not per gait; by default the
solver is the compiled NLP loaded from the user cache, :mod:`gaitlib.optimization.compiled_nlp`,
decision 0601) and its last few solutions.
:class:`OptimizerBackend` is the real one (IPOPT); tests pass a fake factory.

CasADi and IPOPT are imported when the first gait is solved, not at import time: the client
of a Dask build plans and writes without them.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Protocol

from gaitlib.generation.errors import UnverifiedGaitError
from gaitlib.generation.tasks import GaitTask
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.records import GaitRecord
from gaitlib.optimization.errors import GaitSolveError

if TYPE_CHECKING:
    from gaitlib.optimization.spec import GaitSpec


class GaitBackend(Protocol):
    """Solves gaits; one instance lives in each worker process and keeps its caches."""

    def model_info(self) -> ModelInfo:
        """The ``/model`` group of the library the gaits go into."""
        ...

    def solve_gait(self, task: GaitTask, warm: GaitRecord | None) -> GaitRecord:
        """Solves and verifies ``task`` (cold if ``warm`` is ``None``); raises on failure."""
        ...


BackendFactory = Callable[[], GaitBackend]
"""A picklable, hashable zero-argument callable that makes a :class:`GaitBackend`."""

_BACKENDS: dict[Hashable, GaitBackend] = {}
"""One back end per factory per process: the per-worker cache of robot model and problems."""


def backend_for(factory: BackendFactory) -> GaitBackend:
    """The process's back end for ``factory``, made on first use."""
    if factory not in _BACKENDS:
        _BACKENDS[factory] = factory()
    return _BACKENDS[factory]


@dataclass(frozen=True)
class OptimizerBackend:
    """Factory of the real back end: IPOPT through :mod:`gaitlib.optimization`.

    Attributes:
        coarse_nodes: Intervals per step of the coarse solve that precedes a cold start.
    """

    coarse_nodes: int = 5

    def __call__(self) -> GaitBackend:
        return _Optimizer(self.coarse_nodes)


class _Optimizer:
    """Keeps the robot, one built problem per structure and the last few solutions."""

    KEPT_SOLUTIONS = 4

    def __init__(self, coarse_nodes: int) -> None:
        self.coarse_nodes = coarse_nodes
        self._robot = None
        self._problems: dict[GaitSpec, Any] = {}
        self._solutions: OrderedDict[str, Any] = OrderedDict()

    @property
    def robot(self):
        if self._robot is None:
            from gaitlib.model.cassie import load_cassie

            self._robot = load_cassie()
        return self._robot

    def model_info(self) -> ModelInfo:
        from gaitlib.generation.records import model_info

        return model_info(self.robot)

    def problem(self, spec: GaitSpec):
        """The cached problem of ``spec``'s structure (everything but incline and speed)."""
        from gaitlib.optimization.problem import build_gait_problem

        key = replace(spec, incline_deg=0.0, speed_mps=0.5)
        if key not in self._problems:
            self._problems[key] = build_gait_problem(key, self.robot)
        return self._problems[key]

    def solve_gait(self, task: GaitTask, warm: GaitRecord | None) -> GaitRecord:
        from gaitlib.generation.records import solution_from_record, to_gait_record
        from gaitlib.optimization.solve import solve

        spec = task.spec
        problem = self.problem(spec)
        if warm is None:
            start = None
            if spec.nodes > self.coarse_nodes:
                coarse = self.problem(replace(spec, nodes=self.coarse_nodes))
                coarse.retarget(spec.incline_deg, spec.speed_mps)
                start = solve(coarse, verbose=False)
        elif warm.gait_id in self._solutions:
            start = self._solutions[warm.gait_id]
        else:
            start = solution_from_record(warm, self.robot)
        problem.retarget(spec.incline_deg, spec.speed_mps)
        solution = solve(problem, warm_start=start)
        self._solutions[task.gait_id] = solution
        while len(self._solutions) > self.KEPT_SOLUTIONS:
            self._solutions.popitem(last=False)
        return to_gait_record(solution, solution.verify(), task.gait_id)


def failure_reason(err: BaseException) -> str:
    """One line saying why a gait failed: solver status and worst group, or failed checks."""
    if isinstance(err, GaitSolveError):
        return (
            f"solver status {err.status} after {err.iterations} iterations; "
            f"worst constraint group {err.worst_group} ({err.worst_violation:.2e})"
        )
    if isinstance(err, UnverifiedGaitError):
        checks = ", ".join(f"{c.name} = {c.value:.3g} (limit {c.limit:.3g})" for c in err.failures)
        return f"verification failed: {checks}"
    return f"{type(err).__name__}: {err}"
