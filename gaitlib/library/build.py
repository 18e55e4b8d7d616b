"""Building a gait library from a recipe: ordered, warm-started, resumable, optionally on Dask.

:func:`build_library` reads a recipe (:mod:`gaitlib.library.recipe`), orders its gaits so that
neighbours are close (:func:`order_points`), splits the order into one contiguous warm-start
chain per worker (:func:`split_chains`) and solves each gait starting from its nearest solved
neighbour. Each worker keeps one built :class:`~gaitlib.optimization.problem.GaitProblem` per
problem structure and re-aims it with ``retarget`` (set-up once per worker, not per gait).

Results are written by the calling (client) process only, one gait at a time, with
``write_library(mode="update")``: the writer is atomic, so an interrupted build leaves the last
good file, and a second build of the same file refuses to start (:class:`LibraryLockedError`,
from the build lock ``FILE.build.lock``). Gaits already in the file with the same settings are
not solved again. A gait that fails is reported with its reason and the build goes on.

The optimizer is imported lazily, inside :class:`OptimizerBackend`; importing this module does
not import :mod:`gaitlib.optimization`.
"""

from __future__ import annotations

import math
import sys
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

import gaitlib
from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.library.domain import DomainRecord
from gaitlib.library.errors import LibraryFileError, LibraryLockedError, ModelMismatchError
from gaitlib.library.interpolation import INCLINE_SCALE_DEG, SPEED_SCALE_MPS
from gaitlib.library.lock import library_lock
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.reader import GaitLibrary
from gaitlib.library.recipe import (
    IGNORED_IN_SETTINGS_HASH,
    Recipe,
    RecipeGait,
    load_recipe,
    settings_sha256,
)
from gaitlib.library.records import POINT_TOLERANCE, GaitRecord, SolverStats
from gaitlib.library.writer import WriteMode, write_library

if TYPE_CHECKING:
    from gaitlib.optimization.spec import GaitSpec

SETTINGS_HASH_KEY = "build.settings_sha256"
RECIPE_HASH_KEY = "build.recipe_sha256"
WARM_START_KEY = "build.warm_start"
COLD = "cold"
WRITE_RETRIES = 20
WRITE_RETRY_DELAY_S = 0.25


# ---------------------------------------------------------------------------------------------
# Ordering


def _scaled(points: Sequence[tuple[float, float]]) -> np.ndarray:
    return np.asarray(points, dtype=float).reshape(-1, 2) / [INCLINE_SCALE_DEG, SPEED_SCALE_MPS]


def point_distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Distance between two (incline [deg], speed [m/s]) points in normalised units.

    One unit is ``INCLINE_SCALE_DEG`` of incline or ``SPEED_SCALE_MPS`` of speed, the scales
    the library's interpolation uses.
    """
    return float(np.linalg.norm(_scaled([a])[0] - _scaled([b])[0]))


def order_points(points: Sequence[tuple[float, float]]) -> list[int]:
    """Visiting order of (incline, speed) points in which consecutive points are neighbours.

    A full grid is walked in snake (boustrophedon) order along its finer axis (the one with the
    smaller step in normalised units), so consecutive points are always grid neighbours.
    Scattered points form a nearest-neighbour chain from the lowest (incline, speed) point.

    Returns:
        Indices into ``points``.
    """
    n = len(points)
    if n <= 1:
        return list(range(n))
    scaled = _scaled(points)
    inclines = sorted({round(p[0], 9) for p in points})
    speeds = sorted({round(p[1], 9) for p in points})
    index = {(round(p[0], 9), round(p[1], 9)): i for i, p in enumerate(points)}
    if len(index) == n == len(inclines) * len(speeds) and len(inclines) > 1 and len(speeds) > 1:
        incline_step = np.min(np.diff(inclines)) / INCLINE_SCALE_DEG
        speed_step = np.min(np.diff(speeds)) / SPEED_SCALE_MPS
        outer, inner = (inclines, speeds) if speed_step <= incline_step else (speeds, inclines)
        order = []
        for k, a in enumerate(outer):
            row = inner if k % 2 == 0 else inner[::-1]
            for b in row:
                key = (a, b) if outer is inclines else (b, a)
                order.append(index[key])
        return order
    start = min(range(n), key=lambda i: (points[i][0], points[i][1]))
    order, left = [start], set(range(n)) - {start}
    while left:
        here = scaled[order[-1]]
        nearest = min(left, key=lambda i: (float(np.linalg.norm(scaled[i] - here)), i))
        order.append(nearest)
        left.remove(nearest)
    return order


def split_chains(items: Sequence[Any], n_chains: int) -> list[list[Any]]:
    """Splits an ordered list into ``n_chains`` contiguous chains of near-equal length.

    Fewer chains are returned when there are fewer items; no chain is empty.
    """
    n_chains = max(1, min(n_chains, len(items)))
    size, extra = divmod(len(items), n_chains)
    chains, start = [], 0
    for k in range(n_chains):
        stop = start + size + (1 if k < extra else 0)
        chains.append(list(items[start:stop]))
        start = stop
    return [c for c in chains if c]


# ---------------------------------------------------------------------------------------------
# Tasks, outcomes and the solver back end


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
    from gaitlib.library.records import Table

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
        from gaitlib.optimization.export import model_info

        return model_info(self.robot)

    def problem(self, spec: GaitSpec):
        """The cached problem of ``spec``'s structure (everything but incline and speed)."""
        from gaitlib.optimization.problem import build_gait_problem

        key = replace(spec, incline_deg=0.0, speed_mps=0.5)
        if key not in self._problems:
            self._problems[key] = build_gait_problem(key, self.robot)
        return self._problems[key]

    def solve_gait(self, task: GaitTask, warm: GaitRecord | None) -> GaitRecord:
        from gaitlib.optimization.export import solution_from_record, to_gait_record
        from gaitlib.optimization.solve import optimize_gait, solve

        spec = task.spec
        problem = self.problem(spec)
        if warm is None:
            start = None
            if spec.nodes > self.coarse_nodes:
                coarse = replace(spec, nodes=self.coarse_nodes)
                start = optimize_gait(coarse, robot=self.robot, verbose=False)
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
    if hasattr(err, "status") and hasattr(err, "worst_group"):
        return (
            f"solver status {err.status} after {getattr(err, 'iterations', '?')} iterations; "
            f"worst constraint group {err.worst_group} "
            f"({getattr(err, 'worst_violation', math.nan):.2e})"
        )
    if hasattr(err, "failures"):
        checks = ", ".join(f"{c.name} = {c.value:.3g} (limit {c.limit:.3g})" for c in err.failures)
        return f"verification failed: {checks}"
    return f"{type(err).__name__}: {err}"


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


# ---------------------------------------------------------------------------------------------
# Reports and progress


@dataclass(frozen=True)
class BuildProgress:
    """Where a build stands; passed to the ``progress`` callback after each gait.

    Attributes:
        done: Gaits solved and written so far in this build.
        failed: Gaits that failed so far.
        skipped: Gaits kept from the file (same settings), not solved again.
        total: Gaits in the recipe.
        elapsed_s: Time since the build started [s].
        eta_s: Estimated time to finish [s] (NaN before the first gait ends).
        outcome: The gait that just ended, if any.
    """

    done: int
    failed: int
    skipped: int
    total: int
    elapsed_s: float
    eta_s: float
    outcome: GaitOutcome | None = None

    def line(self) -> str:
        """``[ 3/25] done 2, failed 1, kept 0; ETA 4.1 min; <gait>: <what>``."""
        finished = self.done + self.failed + self.skipped
        eta = "?" if math.isnan(self.eta_s) else _duration(self.eta_s)
        head = (
            f"[{finished:>{len(str(self.total))}}/{self.total}] done {self.done}, failed "
            f"{self.failed}, kept {self.skipped}; elapsed {_duration(self.elapsed_s)}, ETA {eta}"
        )
        o = self.outcome
        if o is None:
            return head
        if o.ok:
            what = (
                f"ok, {o.iterations} iterations, {o.wall_time_s:.1f} s (warm start: {o.warm_from})"
            )
        else:
            what = f"FAILED ({o.reason})"
        return f"{head}; {o.gait_id}: {what}"


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


@dataclass(frozen=True)
class BuildReport:
    """The result of :func:`build_library`.

    Attributes:
        path: The library file.
        recipe_sha256: Hash of the recipe built.
        total: Gaits in the recipe.
        solved: Outcomes of the gaits solved and written in this build, in completion order.
        failed: Outcomes of the gaits that failed, with their reasons.
        skipped: Ids of the gaits kept from the file because their settings were unchanged.
        wall_time_s: Duration of the build [s].
        workers: Number of worker chains used.
    """

    path: Path
    recipe_sha256: str
    total: int
    solved: tuple[GaitOutcome, ...]
    failed: tuple[GaitOutcome, ...]
    skipped: tuple[str, ...]
    wall_time_s: float
    workers: int

    @property
    def ok(self) -> bool:
        """Whether every gait of the recipe is now in the file."""
        return not self.failed

    @property
    def gaits_per_minute(self) -> float:
        """Gaits solved per minute of build time."""
        return 60.0 * len(self.solved) / self.wall_time_s if self.wall_time_s > 0 else math.nan

    def summary(self) -> str:
        """A few lines: counts, time, throughput, and each failure with its reason."""
        lines = [
            f"{self.path}: {len(self.solved)} solved, {len(self.skipped)} kept, "
            f"{len(self.failed)} failed of {self.total} gaits in {_duration(self.wall_time_s)} "
            f"with {self.workers} worker(s) ({self.gaits_per_minute:.2f} gaits/min)"
        ]
        lines += [f"  FAILED {o.gait_id}: {o.reason}" for o in self.failed]
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# The build


def build_lock_path(out: Path | str) -> Path:
    """The file whose write lock a build holds for its whole duration (``FILE.build``).

    The lock itself is its sidecar ``FILE.build.lock`` (see :mod:`gaitlib.library.lock`).
    """
    out = Path(out)
    return out.with_name(out.name + ".build")


def default_output(recipe: Recipe) -> Path:
    """``library/<recipe name>.h5``."""
    return Path("library") / f"{recipe.name}.h5"


def kept_from_file(gait: RecipeGait, stored: GaitRecord | None) -> bool:
    """Whether ``stored`` is a verified gait with exactly the settings ``gait`` asks for.

    The settings are compared through :func:`~gaitlib.library.recipe.settings_sha256` of the
    stored :meth:`GaitSpec.settings` keys, so gaits written by ``gaitlib generate`` count too.
    """
    if stored is None or not stored.verified:
        return False
    wanted = gait.spec.settings()
    try:
        found = {k: stored.settings[k] for k in wanted if k not in IGNORED_IN_SETTINGS_HASH}
    except KeyError:
        return False
    return settings_sha256(found) == settings_sha256(wanted)


def build_library(
    recipe_path: Path | str,
    out: Path | str | None = None,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[BuildProgress], None] | None = None,
    log: Callable[[str], None] | None = print,
    command: str | None = None,
    backend: BackendFactory | None = None,
) -> BuildReport:
    """Builds (or completes) the library a recipe describes.

    Args:
        recipe_path: The TOML recipe (validated completely before anything is solved).
        out: The library file; ``library/<recipe name>.h5`` by default. Its directory is
            created. An existing file is updated: its gaits with unchanged settings are kept.
        workers: Parallel warm-start chains. 1 solves in this process without Dask; more
            start a local Dask cluster of that many single-threaded worker processes (unless
            only one gait is left to solve).
        scheduler: Address of a running Dask scheduler (``tcp://host:8786``) to use instead of
            a local cluster; the chains are spread over its workers.
        progress: Called with a :class:`BuildProgress` after each gait.
        log: Called with one progress line per gait (``print`` by default; ``None`` is quiet).
        command: Command line stored in the provenance (``sys.argv`` by default).
        backend: Factory of the solver back end (tests pass a fake one);
            :class:`OptimizerBackend` by default.

    Returns:
        What was solved, kept and failed, and how fast.

    Raises:
        ConfigError: ``workers`` is not a positive integer.
        RecipeError: The recipe is invalid (nothing was solved).
        LibraryLockedError: Another build is writing ``out``.
        LibraryFileError: ``out`` exists but is not a readable library.
        ModelMismatchError: ``out`` holds gaits of another robot model.
    """
    t0 = time.perf_counter()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError("workers", workers, "an integer >= 1")
    recipe = load_recipe(recipe_path)
    out = Path(out) if out is not None else default_output(recipe)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise LibraryFileError(out, f"cannot create the directory: {err}") from err
    factory = backend or OptimizerBackend()
    with library_lock(build_lock_path(out)):
        existing = GaitLibrary.open(out) if out.exists() else None
        model = backend_for(factory).model_info()
        if existing is not None:
            different = existing.model.first_difference(model)
            if different is not None:
                in_file, given = getattr(existing.model, different), getattr(model, different)
                raise ModelMismatchError(out, different, in_file, given)
        build = _Build(recipe, out, model, existing, t0, progress, log, command)
        chains = build.plan(workers)
        if len(chains) == 1 and scheduler is None:  # no cluster for a single chain
            previous = None
            for task in chains[0]:
                previous = run_gait(task, previous, factory)
                build.record(previous)
        elif chains:
            from gaitlib.library.cluster import run_chains

            run_chains(chains, factory, build.record, workers=workers, scheduler=scheduler)
        return build.report(len(chains) or 1)


class _Build:
    """The client side of a build: planning, writing each result, progress and the report."""

    def __init__(
        self,
        recipe: Recipe,
        out: Path,
        model: ModelInfo,
        existing: GaitLibrary | None,
        t0: float,
        progress: Callable[[BuildProgress], None] | None,
        log: Callable[[str], None] | None,
        command: str | None,
    ) -> None:
        self.recipe, self.out, self.model, self.existing = recipe, out, model, existing
        self.t0, self.progress, self.log = t0, progress, log
        self.sha256 = recipe.sha256
        self.provenance = {
            "recipe_sha256": self.sha256,
            "recipe_name": recipe.name,
            "recipe_text": recipe.text,
            "recipe_path": str(recipe.path) if recipe.path else "",
            "gaitlib_version": gaitlib.__version__,
            "command": command if command is not None else " ".join(sys.argv),
        }
        self.solved: list[GaitOutcome] = []
        self.failed: list[GaitOutcome] = []
        self.skipped: list[str] = []
        self.pending = 0

    def plan(self, n_chains: int) -> list[list[GaitTask]]:
        """Orders the gaits, keeps those already in the file and chains the others."""
        gaits = self.recipe.gaits
        stored = dict(self.existing.gaits) if self.existing is not None else {}
        order = [gaits[i] for i in order_points([g.point for g in gaits])]
        todo = []
        for gait in order:
            if kept_from_file(gait, stored.get(gait.gait_id)):
                self.skipped.append(gait.gait_id)
                continue
            clash = next(
                (
                    r.gait_id
                    for r in stored.values()
                    if r.gait_id != gait.gait_id
                    and point_distance(r.point, gait.point) <= POINT_TOLERANCE
                ),
                None,
            )
            if clash is not None:
                reason = (
                    f"the file already holds gait {clash!r} at this point; give the recipe gait "
                    f"that id, or remove {clash!r} from the file"
                )
                self.failed.append(
                    GaitOutcome(gait.gait_id, gait.point, False, None, reason, COLD, 0.0, -1)
                )
                continue
            todo.append(gait)
        self.pending = len(todo)
        warm_pool = [
            r for r in stored.values() if r.verified and r.gait_id not in {g.gait_id for g in todo}
        ]
        chains = []
        for chain in split_chains(todo, n_chains):
            tasks, previous = [], None
            for gait in chain:
                nearest = min(
                    warm_pool, key=lambda r: point_distance(r.point, gait.point), default=None
                )
                previous_nearer = previous is not None and (
                    nearest is None
                    or point_distance(previous.point, gait.point)
                    <= point_distance(nearest.point, gait.point)
                )
                use = None if previous_nearer else nearest
                tasks.append(GaitTask(gait.gait_id, gait.spec, self.sha256, use))
                previous = gait
            chains.append(tasks)
        self._emit(None)
        return chains

    def record(self, outcome: GaitOutcome) -> None:
        """Writes a solved gait into the file (client process only) and reports progress."""
        if outcome.ok:
            try:
                self._write(outcome.record)
            except GaitlibError as err:
                outcome = replace(outcome, ok=False, reason=f"not written: {err}", record=None)
        (self.solved if outcome.ok else self.failed).append(outcome)
        self._emit(outcome)

    def _write(self, record: GaitRecord) -> None:
        for attempt in range(WRITE_RETRIES):
            mode = WriteMode.UPDATE if self.out.exists() else WriteMode.REPLACE
            try:
                write_library(self.out, self.model, [record], provenance=self.provenance, mode=mode)
                return
            except LibraryLockedError:  # e.g. a `gaitlib generate` writing the same file
                if attempt == WRITE_RETRIES - 1:
                    raise
                time.sleep(WRITE_RETRY_DELAY_S)

    def _emit(self, outcome: GaitOutcome | None) -> None:
        elapsed = time.perf_counter() - self.t0
        new = [o for o in (*self.solved, *self.failed) if o.wall_time_s > 0]
        remaining = self.pending - len(new)
        eta = elapsed / len(new) * remaining if new else math.nan
        state = BuildProgress(
            len(self.solved),
            len(self.failed),
            len(self.skipped),
            len(self.recipe.gaits),
            elapsed,
            max(eta, 0.0) if not math.isnan(eta) else eta,
            outcome,
        )
        if self.log is not None:
            self.log(state.line())
        if self.progress is not None:
            self.progress(state)

    def report(self, workers: int) -> BuildReport:
        return BuildReport(
            self.out,
            self.sha256,
            len(self.recipe.gaits),
            tuple(self.solved),
            tuple(self.failed),
            tuple(self.skipped),
            time.perf_counter() - self.t0,
            workers,
        )


__all__ = [
    "BuildProgress",
    "BuildReport",
    "GaitBackend",
    "GaitOutcome",
    "GaitTask",
    "OptimizerBackend",
    "build_library",
    "build_lock_path",
    "kept_from_file",
    "order_points",
    "run_gait",
    "split_chains",
]
