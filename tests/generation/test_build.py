"""Library builds: ordering, warm-start chains, resume, failures, the build lock, Dask chains.

The solver is replaced by a fake back end that returns synthetic records, so no test here runs
IPOPT except the one marked slow.
"""

from __future__ import annotations

import itertools
import threading
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from gaitlib.generation import (
    BuildReport,
    GaitTask,
    build_library,
    order_points,
    point_distance,
    split_chains,
)
from gaitlib.generation.tasks import record_from_plain, record_to_plain
from gaitlib.library import GaitLibrary, GaitRecord, LibraryFileError, LibraryLockedError
from gaitlib.library.synthetic import synthetic_gait, synthetic_model
from gaitlib.optimization.errors import GaitSolveError

CALLS: list[tuple[str, str | None]] = []
"""(gait id, warm-start id) of every fake solve, in order."""
CALLS_LOCK = threading.Lock()


def fake_solve_error() -> GaitSolveError:
    """What IPOPT raises through the optimizer for an infeasible gait."""
    return GaitSolveError("Infeasible_Problem_Detected", "contact_wrench", 0.3, 17)


@dataclass(frozen=True)
class FakeBackend:
    """Factory of a fake back end; ``fail`` lists gait ids whose solve raises."""

    fail: tuple[str, ...] = ()
    on_solve: object = None  # a callable run inside each solve (e.g. to start a second build)

    def __call__(self) -> _Fake:
        return _Fake(self)


class _Fake:
    def __init__(self, config: FakeBackend) -> None:
        self.config = config

    def model_info(self):
        return synthetic_model()

    def solve_gait(self, task: GaitTask, warm: GaitRecord | None) -> GaitRecord:
        with CALLS_LOCK:
            CALLS.append((task.gait_id, warm.gait_id if warm is not None else None))
        if callable(self.config.on_solve):
            self.config.on_solve()
        if task.gait_id in self.config.fail:
            raise fake_solve_error()
        record = synthetic_gait(*task.point, gait_id=task.gait_id)
        return replace(record, settings=task.spec.settings())


@pytest.fixture(autouse=True)
def _clear_calls():
    CALLS.clear()
    yield
    CALLS.clear()


def write_recipe(tmp_path: Path, body: str, name: str = "r.toml") -> Path:
    path = tmp_path / name
    path.write_text(body)
    return path


GRID_3X2 = """
[defaults]
nodes = 4
[grid]
incline_deg = [0, 5, 10]
speed_mps = [0.2, 0.4]
"""


def test_snake_order_visits_grid_neighbours_consecutively():
    """On a full grid every consecutive pair in the order is one grid step apart."""
    inclines, speeds = [0.0, 5.0, 10.0, 15.0], [0.2, 0.4, 0.6]
    points = [(i, s) for s in speeds for i in inclines]  # deliberately not in snake order
    order = order_points(points)
    assert sorted(order) == list(range(len(points)))
    for a, b in itertools.pairwise(order):
        (ia, sa), (ib, sb) = points[a], points[b]
        one_incline_step = abs(ia - ib) == 5.0 and sa == sb
        one_speed_step = abs(sa - sb) == pytest.approx(0.2) and ia == ib
        assert one_incline_step or one_speed_step, (points[a], points[b])


def test_scattered_points_chain_to_the_nearest_unvisited_neighbour():
    """Scattered points form a nearest-neighbour chain from the lowest point."""
    points = [(20.0, 0.5), (0.0, 0.0), (8.0, 0.5), (0.0, 0.5), (4.0, 0.5), (15.0, 0.5)]
    order = order_points(points)
    assert [points[i] for i in order] == [
        (0.0, 0.0),
        (0.0, 0.5),
        (4.0, 0.5),
        (8.0, 0.5),
        (15.0, 0.5),
        (20.0, 0.5),
    ]


def test_split_chains_is_contiguous_balanced_and_never_empty():
    """Chains are contiguous slices whose lengths differ by at most one."""
    chains = split_chains(list(range(7)), 3)
    assert chains == [[0, 1, 2], [3, 4], [5, 6]]
    assert split_chains([1], 4) == [[1]]
    assert split_chains([], 2) == []


def test_records_survive_the_plain_form_used_to_pickle_tasks():
    """record_from_plain(record_to_plain(r)) == r, so records can travel to Dask workers."""
    record = synthetic_gait(3.0, 0.4)
    assert record_from_plain(record_to_plain(record)) == record


def test_build_warm_starts_each_gait_from_its_predecessor(tmp_path):
    """One chain: the first gait is cold, every other starts from its grid neighbour."""
    recipe = write_recipe(tmp_path, GRID_3X2)
    out = tmp_path / "lib.h5"
    report = build_library(recipe, out, backend=FakeBackend(), log=None, command="test")
    assert isinstance(report, BuildReport) and report.ok
    assert len(report.solved) == 6 and not report.skipped
    assert CALLS[0][1] is None
    ids = [gait_id for gait_id, _ in CALLS]
    assert [warm for _, warm in CALLS[1:]] == ids[:-1]
    library = GaitLibrary.open(out)
    assert len(library) == 6
    assert library.provenance["recipe_sha256"] == report.recipe_sha256
    assert "[grid]" in library.provenance["recipe_text"]
    assert library.provenance["command"] == "test"
    points = [library.gaits[i].point for i in ids]
    for a, b in itertools.pairwise(points):
        assert point_distance(a, b) <= 5.0 + 1e-9


def test_resume_skips_gaits_already_in_the_file_with_the_same_settings(tmp_path):
    """A second build solves nothing; changing one setting re-solves only what it changes."""
    recipe = write_recipe(tmp_path, GRID_3X2)
    out = tmp_path / "lib.h5"
    build_library(recipe, out, backend=FakeBackend(), log=None)
    CALLS.clear()
    again = build_library(recipe, out, backend=FakeBackend(), log=None)
    assert CALLS == [] and len(again.skipped) == 6 and again.ok
    # A new gait next to the grid is solved warm from the nearest stored gait.
    extended = GRID_3X2 + "[[gait]]\nincline_deg = 12.0\nspeed_mps = 0.4\n"
    recipe.write_text(extended)
    report = build_library(recipe, out, backend=FakeBackend(), log=None)
    assert CALLS == [("incline_12.0deg_speed_0.40mps", "incline_10.0deg_speed_0.40mps")]
    assert len(report.skipped) == 6
    # A changed setting changes every gait's settings hash: all are solved again.
    CALLS.clear()
    recipe.write_text(extended.replace("nodes = 4", "nodes = 5"))
    report = build_library(recipe, out, backend=FakeBackend(), log=None)
    assert len(CALLS) == 7 and not report.skipped
    assert GaitLibrary.open(out).gaits["incline_00.0deg_speed_0.20mps"].settings["nodes"] == 5


def test_a_failed_gait_is_reported_with_its_reason_and_the_build_goes_on(tmp_path):
    """The failing gait is absent, named with solver status and worst group; others are built."""
    recipe = write_recipe(tmp_path, GRID_3X2)
    out = tmp_path / "lib.h5"
    bad = "incline_05.0deg_speed_0.40mps"
    lines: list[str] = []
    report = build_library(recipe, out, backend=FakeBackend(fail=(bad,)), log=lines.append)
    assert not report.ok and [o.gait_id for o in report.failed] == [bad]
    reason = report.failed[0].reason
    assert "Infeasible_Problem_Detected" in reason and "contact_wrench" in reason
    assert len(report.solved) == 5
    library = GaitLibrary.open(out)
    assert bad not in library and len(library) == 5
    # The gait after the failure starts from the last gait that succeeded.
    position = [gait_id for gait_id, _ in CALLS].index(bad)
    assert CALLS[position + 1][1] == CALLS[position][1]
    assert any("FAILED" in line and bad in line for line in lines)
    assert "ETA" in lines[-1] and f"FAILED {bad}" in report.summary()


def test_progress_callback_counts_up_to_the_total(tmp_path):
    """The callback sees done + failed + kept reach the total, and a finite ETA after a gait."""
    recipe = write_recipe(tmp_path, GRID_3X2)
    seen = []
    build_library(recipe, tmp_path / "lib.h5", backend=FakeBackend(), log=None,
                  progress=seen.append)  # fmt: skip
    last = seen[-1]
    assert last.done + last.failed + last.skipped == last.total == 6
    assert np.isfinite(seen[1].eta_s)


def test_a_second_build_of_the_same_file_refuses_while_the_first_runs(tmp_path):
    """While a build runs, another build of the same output raises LibraryLockedError."""
    recipe = write_recipe(tmp_path, GRID_3X2)
    out = tmp_path / "lib.h5"
    refused: list[Exception] = []

    def second_build() -> None:
        if refused:
            return
        try:
            build_library(recipe, out, backend=FakeBackend(), log=None)
        except LibraryLockedError as err:
            refused.append(err)

    report = build_library(recipe, out, backend=FakeBackend(on_solve=second_build), log=None)
    assert report.ok
    assert refused and str(out) in str(refused[0])


def test_a_corrupt_output_file_stops_the_build_with_the_library_error(tmp_path):
    """A damaged existing library is reported by the reader's LibraryFileError, unsolved."""
    recipe = write_recipe(tmp_path, GRID_3X2)
    out = tmp_path / "lib.h5"
    out.write_bytes(b"this is not an HDF5 file")
    with pytest.raises(LibraryFileError):
        build_library(recipe, out, backend=FakeBackend(), log=None)
    assert CALLS == []


def test_dask_chains_write_every_gait_from_the_client(tmp_path):
    """With two Dask workers (threads here) each chain warm-starts within itself."""
    distributed = pytest.importorskip("distributed")
    recipe = write_recipe(tmp_path, GRID_3X2)
    out = tmp_path / "lib.h5"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        report = build_library(
            recipe, out, workers=2, scheduler=cluster.scheduler_address,
            backend=FakeBackend(), log=None,
        )  # fmt: skip
    assert report.ok and len(report.solved) == 6 and report.workers == 2
    assert len(GaitLibrary.open(out)) == 6
    cold = [gait_id for gait_id, warm in CALLS if warm is None]
    assert len(cold) == 2  # one cold start per chain


TINY_REAL = """
name = "tiny"
[defaults]
nodes = 4
speed_mps = 0.5
[defaults.solver]
print_level = 0
[grid]
incline_deg = [0.0, 2.0]
speed_mps = [0.5]
"""


@pytest.mark.slow
def test_real_two_gait_build_is_verified_warm_started_and_resumable(tmp_path):
    """IPOPT builds two coarse gaits (second warm from the first); a rebuild keeps both."""
    from gaitlib.library.inspect import validate_library

    recipe = write_recipe(tmp_path, TINY_REAL)
    out = tmp_path / "tiny.h5"
    report = build_library(recipe, out, log=None)
    assert report.ok, report.summary()
    library = GaitLibrary.open(out)
    first, second = (library.gaits[o.gait_id] for o in report.solved)
    assert first.settings["build.warm_start"] == "cold"
    assert second.settings["build.warm_start"] == first.gait_id
    assert second.solver.iterations < first.solver.iterations
    ok, text = validate_library(out)
    assert ok, text
    again = build_library(recipe, out, log=None)
    assert len(again.skipped) == 2 and not again.solved
