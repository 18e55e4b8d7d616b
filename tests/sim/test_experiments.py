"""The experiments table: one row per experiment, pass/fail by the measured criteria with the
reasons of a failure, the paper's protocols beside ours, and the push sweep's table."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import mujoco

from gaitlib.cli import build_parser
from gaitlib.sim import experiments
from gaitlib.sim.experiments import (
    CONTROLLER_OPTIONS,
    PAPER_EXPERIMENTS,
    PUSH_SCENARIO,
    default_scenario_dir,
    run_experiments,
)
from gaitlib.sim.pushes import DirectionResult, PushDirection, PushSweep, PushSweepConfig, PushTrial


def test_experiments_write_a_summary_row_per_scenario_with_its_verdict(tmp_path):
    """A 2 s standing scenario under an experiment's name: a passing row in md and json."""
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    shutil.copy(default_scenario_dir() / "standing_flat.toml", scenarios / "walkway_0.5mps.toml")
    rows = run_experiments(
        tmp_path / "results",
        None,
        names=("walkway_0.5mps",),
        scenario_dir=scenarios,
        controller="standing",
        log=lambda _: None,
    )
    assert [r.scenario for r in rows] == ["walkway_0.5mps"]
    assert rows[0].passed and not rows[0].fell
    summary = (tmp_path / "results" / "summary.md").read_text()
    assert "| ours 5 moving walkway | walkway_0.5mps | paper bands | pass | — |" in summary
    assert f"MuJoCo {mujoco.__version__}" in summary  # results depend on the release
    data = json.loads((tmp_path / "results" / "summary.json").read_text())
    assert data[0]["scenario"] == "walkway_0.5mps"
    assert (tmp_path / "results" / "walkway_0.5mps" / "metrics.json").is_file()


def test_a_row_whose_robot_leaves_the_belt_fails_with_the_reason_in_md_and_json(tmp_path):
    """The standing robot carried off the back of a belt onto a surface moving with it (it
    never falls): the row fails with left_surface, in summary.md and summary.json."""
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    shutil.copy(
        Path(__file__).parent / "data" / "carried_off.toml", scenarios / "walkway_0.8mps.toml"
    )
    (row,) = run_experiments(
        tmp_path / "results",
        None,
        names=("walkway_0.8mps",),
        scenario_dir=scenarios,
        controller="standing",
        log=lambda _: None,
    )
    assert not row.passed and not row.fell and row.reasons == ["left_surface"]
    assert row.criteria["on_surface"] == "FAIL" and row.criteria["no_fall"] == "pass"
    assert row.criteria["ankle_torque"] == "pass (not measured)"
    summary = (tmp_path / "results" / "summary.md").read_text()
    assert "| walkway_0.8mps | paper bands | FAIL | left_surface |" in summary
    assert "0 of 1 experiments pass." in summary
    stored = json.loads((tmp_path / "results" / "summary.json").read_text())
    assert stored[0]["reasons"] == ["left_surface"]


def test_the_paper_rows_run_the_paper_files_at_both_frictions_beside_ours():
    """Paper rows: flat 2.2 m/s, four ground-to-treadmill, the continuous incline on the three
    0.5 m/s gaits and beside it on the speed ladder, three walkways; at μ 1.0 and 0.6. Every
    row's controller setting is a key of the one options table."""
    paper = [e for e in PAPER_EXPERIMENTS if e.group.startswith("paper")]
    assert len(paper) == 20 and all(e.scenario.startswith("paper/") for e in paper)
    assert len({e.name for e in PAPER_EXPERIMENTS}) == len(PAPER_EXPERIMENTS)
    assert all(e.controller in CONTROLLER_OPTIONS for e in PAPER_EXPERIMENTS)
    incline = [e for e in paper if "0_20_0" in e.scenario and "mu" not in e.scenario]
    assert {e.controller for e in incline} == {"paper 0.5 m/s gaits", "paper bands"}
    assert CONTROLLER_OPTIONS["paper 0.5 m/s gaits"]["gait_selection"]["select_by_speed"] is False
    assert sum("_mu0.6" in e.scenario for e in paper) == 10


def test_every_experiment_has_a_shipped_scenario_and_robustness_is_ours_group_6():
    """Each row names a file in recipes/scenarios; group 6 holds the five perturbations and the
    push sweep's base scenario is shipped too."""
    folder = default_scenario_dir()
    for e in PAPER_EXPERIMENTS:
        assert (folder / f"{e.scenario}.toml").is_file(), e.name
    robust = [e.name for e in PAPER_EXPERIMENTS if e.group == "ours 6 robustness"]
    assert sorted(robust) == sorted(
        f"robust_{e}"
        for e in ("mass_plus10", "mass_minus10", "stiffness_plus10", "stiffness_minus10", "noise")
    )
    assert (folder / f"{PUSH_SCENARIO}.toml").is_file()
    assert build_parser().parse_args(["experiments", "--pushes"]).pushes
    assert not build_parser().parse_args(["experiments"]).pushes


def test_the_push_sweep_adds_a_table_of_survived_and_fallen_forces_per_direction(
    tmp_path, monkeypatch
):
    """pushes=True: summary.md gets one row per direction (largest survived, smallest fallen or
    'none ≤ max', impulse) and push_sweep.json the trials; the sweep itself is faked here."""
    F, B, L = PushDirection.FORWARD, PushDirection.BACKWARD, PushDirection.LEFT
    config = PushSweepConfig()

    def bracket(d, survived, fallen):
        return DirectionResult(d, survived, fallen, survived * 0.2, (PushTrial(200.0, True),))

    sweep = PushSweep(
        "robust-pushes",
        8.115,
        config,
        (bracket(F, 125.0, 137.5), bracket(B, 87.5, 100.0), bracket(L, 400.0, None)),
        baseline_steps=20,
    )
    seen = {}

    def fake(scenario, controller, out_dir, **kwargs):
        seen.update(scenario=scenario.name, out_dir=out_dir, **kwargs)
        return sweep

    monkeypatch.setattr(experiments, "largest_survived_push", fake)
    rows = run_experiments(tmp_path, "lib.h5", names=(), pushes=True, seed=3, log=lambda _: None)
    assert rows == [] and seen["scenario"] == "robust-pushes" and seen["seed"] == 3
    assert seen["library"] == "lib.h5" and seen["out_dir"] == tmp_path / "pushes"
    summary = (tmp_path / "summary.md").read_text()
    assert "| direction | largest survived [N] | smallest fallen [N] | impulse [N·s] |" in summary
    assert "| forward (+x) | 125 | 137.5 | 25 |" in summary
    assert "| backward (−x) | 87.5 | 100 | 17.5 |" in summary
    assert "| left (+y) | 400 | none ≤ 400 | 80 |" in summary
    stored = json.loads((tmp_path / "push_sweep.json").read_text())
    assert stored["push_time_s"] == 8.115 and stored["directions"][0]["smallest_fallen_N"] == 137.5


def test_the_summary_says_which_robot_model_ran(tmp_path):
    """gaitlib's generated Cassie by default, else the MJCF file given (``--mjcf``), by its
    name, the SHA-256 of its bytes and the path it was read from."""
    import hashlib

    from gaitlib.sim.experiments import _write_summary

    _write_summary(tmp_path, [], "walking.h5", 0)
    assert "Robot model: gaitlib's generated Cassie" in (tmp_path / "summary.md").read_text()
    mjcf = tmp_path / "agility" / "cassie.xml"
    mjcf.parent.mkdir()
    mjcf.write_text("<mujoco model='cassie'/>\n")
    sha = hashlib.sha256(b"<mujoco model='cassie'/>\n").hexdigest()
    _write_summary(tmp_path, [], "walking.h5", 0, mjcf=mjcf)
    expected = f"Robot model: the MJCF `cassie.xml` (sha256 `{sha}`, read from `{mjcf}`)."
    assert expected in (tmp_path / "summary.md").read_text()
