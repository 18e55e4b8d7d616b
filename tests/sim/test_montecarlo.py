"""Monte Carlo experiments: a stable seed derivation, run keys that change with every setting,
resume that skips finished runs, per-row success rates, and the Dask path."""

from __future__ import annotations

import json
import shutil
import zlib
from pathlib import Path

import numpy as np
import pytest

from gaitlib.sim import montecarlo
from gaitlib.sim.experiments import default_perturbations, default_scenario_dir, run_experiments
from gaitlib.sim.montecarlo import make_jobs, row_stats, run_key
from gaitlib.sim.perturbation import load_perturbation_ranges, sample_perturbation

ROW = "paper/walkway_0.8mps"


@pytest.fixture(scope="module")
def ranges():
    return load_perturbation_ranges(default_perturbations())


def test_the_seed_derivation_is_the_documented_one_and_stable(ranges):
    """Seed s of row r: PCG64 seeded by SeedSequence([crc32(r), s]); the first draw is the mass
    scale. Recomputed here from the documented recipe, and the CRC-32 of the row name pinned
    (a change of hash would silently change every table)."""
    crc = zlib.crc32(ROW.encode("utf-8"))
    assert crc == 0x649CEBAF
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([crc, 3])))
    low, high = ranges.ranges["mass_scale"]
    expected = low + (high - low) * rng.random()
    draw = sample_perturbation(ranges, ROW, 3, 20.0)
    assert draw.mass_scale == pytest.approx(expected, abs=1e-15)


def test_a_run_key_changes_with_each_setting_and_not_otherwise():
    base = {"row": ROW, "seed": 1, "library_sha256": "a", "controller_options": {"x": 1}}
    assert run_key(base) == run_key(dict(reversed(base.items())))
    for key, value in (("seed", 2), ("library_sha256", "b"), ("controller_options", {"x": 2})):
        assert run_key({**base, key: value}) != run_key(base)


def _standing_rows(tmp_path, name="walkway_0.5mps", duration="0.5"):
    """A short standing scenario under the file name of ``name`` in its own folder."""
    folder = tmp_path / "scenarios"
    folder.mkdir(exist_ok=True)
    text = (default_scenario_dir() / "standing_flat.toml").read_text()
    (folder / f"{name}.toml").write_text(
        text.replace("duration_s = 2.0", f"duration_s = {duration}")
    )
    return folder


def test_seed_zero_is_the_nominal_run_and_the_others_are_perturbed(tmp_path, ranges):
    folder = _standing_rows(tmp_path)
    jobs = make_jobs(
        [("walkway_0.5mps", folder / "walkway_0.5mps.toml", {})],
        3,
        ranges,
        controller="standing",
        library=None,
        mjcf=None,
        noise_seed=0,
    )
    assert [j.seed for j in jobs] == [0, 1, 2]
    assert jobs[0].perturbation is None and jobs[0].actuation_delay_s == 0.0
    assert jobs[0].scenario.model.mass_scale == 1.0
    assert all(j.perturbation is not None for j in jobs[1:])
    assert jobs[1].scenario.model.mass_scale == jobs[1].perturbation.mass_scale
    assert len({j.key for j in jobs}) == 3


def test_resume_skips_finished_runs_and_reruns_a_changed_or_broken_one(tmp_path, monkeypatch):
    """Second call: every run is kept from its record (no simulation); one more seed runs only
    that seed; a record with another key (here: corrupted) is run again."""
    folder = _standing_rows(tmp_path)
    out = tmp_path / "out"
    calls = []
    real = montecarlo.execute

    def counting(job):
        calls.append((job.row, job.seed))
        return real(job)

    monkeypatch.setattr(montecarlo, "execute", counting)
    kwargs = dict(names=("walkway_0.5mps",), scenario_dir=folder, controller="standing")
    lines = []
    (row,) = run_experiments(out, None, seeds=2, log=lines.append, **kwargs)
    assert calls == [("walkway_0.5mps", 0), ("walkway_0.5mps", 1)]
    assert row.seeds == 2 and (out / "runs/walkway_0.5mps/seed_1.json").is_file()

    calls.clear()
    lines.clear()
    (again,) = run_experiments(out, None, seeds=2, log=lines.append, **kwargs)
    assert calls == [] and all("finished before, kept" in line for line in lines)
    assert again.success_rate == row.success_rate

    run_experiments(out, None, seeds=3, log=lambda _: None, **kwargs)
    assert calls == [("walkway_0.5mps", 2)]

    calls.clear()
    record = out / "runs/walkway_0.5mps/seed_1.json"
    record.write_text(record.read_text()[:100])  # a half-written record is not a finished run
    run_experiments(out, None, seeds=3, log=lambda _: None, **kwargs)
    assert calls == [("walkway_0.5mps", 1)]
    assert json.loads(record.read_text())["seed"] == 1


def test_summary_gives_seeds_success_rate_interval_and_failure_histogram(tmp_path):
    """Two rows, 2 seeds: one whose robot is carried off a belt (every run fails with
    left_surface), one that stands (every run passes)."""
    folder = _standing_rows(tmp_path, "walkway_0.5mps")
    shutil.copy(Path(__file__).parent / "data" / "carried_off.toml", folder / "walkway_0.8mps.toml")
    out = tmp_path / "out"
    rows = run_experiments(
        out,
        None,
        names=("walkway_0.5mps", "walkway_0.8mps"),
        scenario_dir=folder,
        controller="standing",
        seeds=2,
        log=lambda _: None,
    )
    stored = {r["scenario"]: r for r in json.loads((out / "summary.json").read_text())}
    assert stored["walkway_0.5mps"]["seeds"] == 2 and stored["walkway_0.5mps"]["success_rate"] == 1
    carried = stored["walkway_0.8mps"]
    assert (
        carried["success_rate"] == 0 and carried["failure_reasons_histogram"]["left_surface"] == 2
    )
    assert carried["success_interval_95"] == pytest.approx([0.0, 0.6576], abs=1e-4)
    summary = (out / "summary.md").read_text()
    assert "1 of 2 rows reach it" in summary and "- walkway_0.8mps: 0 of 2" in summary
    assert (out / "success_vs_push.png").is_file() and (out / "success_vs_friction.png").is_file()
    runs = json.loads((out / "runs.json").read_text())
    assert len(runs) == 4 and sum(r["perturbation"] is None for r in runs) == 2
    assert [r.seeds for r in rows] == [2, 2]


def test_row_stats_count_each_reason_once_per_run():
    records = [
        {"passed": True, "failure_reasons": []},
        {"passed": False, "failure_reasons": ["fell_tilted", "speed_tracking"]},
        {"passed": False, "failure_reasons": ["speed_tracking"]},
    ]
    stats = row_stats(records)
    assert (stats.seeds, stats.successes) == (3, 1)
    assert stats.failure_reasons == {"speed_tracking": 2, "fell_tilted": 1}
    assert not stats.meets_required_rate


def test_the_dask_path_gives_the_runs_the_process_path_gives(tmp_path, ranges):
    """Two runs on a local Dask cluster of 2 workers: the same verdicts and simulated states as
    in this process (the same code computes them; only where it runs differs)."""
    folder = _standing_rows(tmp_path, duration="0.5")
    jobs = make_jobs(
        [("walkway_0.5mps", folder / "walkway_0.5mps.toml", {})],
        2,
        ranges,
        controller="standing",
        library=None,
        mjcf=None,
        noise_seed=0,
    )
    found = {}
    for workers, out in ((1, tmp_path / "here"), (2, tmp_path / "dask")):
        got = {}
        montecarlo.run_jobs(
            out, jobs, lambda j, r, _, got=got: got.update({j.seed: r}), workers=workers
        )
        found[workers] = got
    for seed in (0, 1):
        a, b = found[1][seed]["metrics"], found[2][seed]["metrics"]
        assert a["passed"] == b["passed"] and a["simulated_s"] == b["simulated_s"]
        assert a["max_stance_ankle_torque_Nm"] == b["max_stance_ankle_torque_Nm"]
    assert (tmp_path / "dask/runs/walkway_0.5mps/seed_1.json").is_file()


def test_an_interrupt_keeps_the_finished_runs_and_leaves_no_partial_file(tmp_path, monkeypatch):
    """Ctrl-C during the second run: the first run's record is kept, nothing of the second is
    written (no record, no temporary file), and the next call runs only the second."""
    folder = _standing_rows(tmp_path)
    out = tmp_path / "out"
    real = montecarlo.execute
    calls = []

    def interrupted(job):
        calls.append(job.seed)
        if job.seed == 1:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(montecarlo, "execute", interrupted)
    kwargs = dict(names=("walkway_0.5mps",), scenario_dir=folder, controller="standing")
    with pytest.raises(KeyboardInterrupt):
        run_experiments(out, None, seeds=2, log=lambda _: None, **kwargs)
    runs = out / "runs/walkway_0.5mps"
    assert sorted(p.name for p in runs.iterdir()) == ["seed_0.json"]
    assert not list(out.rglob("*.tmp")) and not (out / "summary.json").exists()
    monkeypatch.setattr(montecarlo, "execute", lambda job: (calls.append(job.seed), real(job))[1])
    calls.clear()
    (row,) = run_experiments(out, None, seeds=2, log=lambda _: None, **kwargs)
    assert calls == [1] and row.seeds == 2


def test_a_run_the_simulation_refuses_counts_as_a_failure_with_its_message(tmp_path, monkeypatch):
    """A GaitlibError inside a perturbed run (here forced) is that run's failure, `run_error`,
    with the message in its record; the row still has its seeds and its rate."""
    from gaitlib.sim import runner
    from gaitlib.sim.errors import SimulationError

    folder = _standing_rows(tmp_path)
    real = runner.run_scenario

    def refusing(scenario, *args, **kwargs):
        if scenario.seed == 1:
            raise SimulationError("the controller returned a non-finite torque")
        return real(scenario, *args, **kwargs)

    monkeypatch.setattr(runner, "run_scenario", refusing)
    out = tmp_path / "out"
    kwargs = dict(names=("walkway_0.5mps",), scenario_dir=folder, controller="standing")
    (row,) = run_experiments(out, None, seeds=2, log=lambda _: None, **kwargs)
    record = json.loads((out / "runs/walkway_0.5mps/seed_1.json").read_text())
    assert record["failure_reasons"] == ["run_error"] and "non-finite" in record["error"]
    assert row.seeds == 2 and row.failure_reasons_histogram.get("run_error") == 1
