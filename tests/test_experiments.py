"""The experiments table: one row per scenario, pass/fail by the paper's criteria."""

from __future__ import annotations

import json
import shutil

from gaitlib.sim.experiments import default_scenario_dir, run_experiments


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
    assert "| 5 moving walkway | walkway_0.5mps | pass |" in summary
    data = json.loads((tmp_path / "results" / "summary.json").read_text())
    assert data[0]["scenario"] == "walkway_0.5mps"
    assert (tmp_path / "results" / "walkway_0.5mps" / "metrics.json").is_file()
