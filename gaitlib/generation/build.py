"""Building a gait library from a recipe: ordered, warm-started, resumable, optionally on Dask.

:func:`build_library` reads a recipe (:mod:`gaitlib.generation.recipe`), orders its gaits so
that neighbours are close and splits the order into one contiguous warm-start chain per worker
(:mod:`gaitlib.generation.chains`), and solves each gait starting from its nearest solved
neighbour (:mod:`gaitlib.generation.runner`, :mod:`gaitlib.generation.backend`).

Results are written by the calling (client) process only, one gait at a time, with
``write_library(mode="update")``: the writer is atomic, so an interrupted build leaves the last
good file, and a second build of the same file refuses to start (:class:`LibraryLockedError`,
from the build lock ``FILE.build.lock``). Gaits already in the file with the same settings are
not solved again. A gait that fails is reported with its reason and the build goes on.

CasADi, IPOPT and Dask are imported only when a gait is solved or a cluster is started:
importing this module loads neither (the client plans and writes without them).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import gaitlib
from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.generation.backend import BackendFactory, OptimizerBackend, backend_for
from gaitlib.generation.chains import order_points, point_distance, split_chains
from gaitlib.generation.recipe import (
    IGNORED_IN_SETTINGS_HASH,
    Recipe,
    RecipeGait,
    load_recipe,
    settings_sha256,
)
from gaitlib.generation.report import BuildProgress, BuildReport
from gaitlib.generation.runner import run_chain
from gaitlib.generation.tasks import COLD, GaitOutcome, GaitTask
from gaitlib.library.errors import LibraryFileError, LibraryLockedError, ModelMismatchError
from gaitlib.library.lock import library_lock
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.reader import GaitLibrary
from gaitlib.library.records import POINT_TOLERANCE, GaitRecord
from gaitlib.library.writer import WriteMode, write_library

WRITE_RETRIES = 20
WRITE_RETRY_DELAY_S = 0.25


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

    The settings are compared through :func:`~gaitlib.generation.recipe.settings_sha256` of the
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
            run_chain(chains[0], factory, build.record)
        elif chains:
            from gaitlib.generation.dask import run_on_dask

            run_on_dask(chains, factory, build.record, workers=workers, scheduler=scheduler)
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
