"""Monte Carlo scaffolding: the shipped perturbation ranges load, and a draw is a function of
(row, seed) alone."""

from __future__ import annotations

from pathlib import Path

import pytest

from gaitlib.sim.errors import ScenarioError
from gaitlib.sim.perturbation import load_perturbation_ranges, sample_perturbation
from gaitlib.sim.scenario import load_scenario

RECIPES = Path(__file__).resolve().parents[2] / "recipes"


@pytest.fixture(scope="module")
def ranges():
    return load_perturbation_ranges(RECIPES / "experiments" / "perturbations.toml")


def test_a_draw_is_reproducible_per_row_and_seed_and_differs_between_them(ranges):
    """Same (row, seed): the same perturbation; another seed or another row: another one."""
    a = sample_perturbation(ranges, "paper/walkway_0.8mps", 3, 20.0)
    assert a == sample_perturbation(ranges, "paper/walkway_0.8mps", 3, 20.0)
    assert a != sample_perturbation(ranges, "paper/walkway_0.8mps", 4, 20.0)
    assert a.mass_scale != sample_perturbation(ranges, "paper/walkway_1.2mps", 3, 20.0).mass_scale


def test_draws_stay_within_the_shipped_ranges(ranges):
    """Mass and springs ±10 %, friction in [0.6, 1.0], delay 0-1 ms, pushes in their window."""
    for seed in range(50):
        p = sample_perturbation(ranges, "row", seed, 20.0)
        assert 0.9 <= p.mass_scale <= 1.1 and 0.9 <= p.spring_stiffness_scale <= 1.1
        assert 0.6 <= p.friction <= 1.0 and 0.0 <= p.actuation_delay_s <= 0.001
        assert abs(p.start_heading_offset_deg) <= 5.0 and len(p.pushes) <= 2
        for t, duration, fx, fy in p.pushes:
            assert 6.0 <= t <= 20.0 - 4.0 - duration and (fx * fx + fy * fy) ** 0.5 <= 80.0


def test_applying_a_draw_changes_the_model_friction_start_and_noise(ranges, scenario_dir):
    """The perturbed scenario carries the draw; the original is unchanged."""
    scenario = load_scenario(scenario_dir / "treadmill_flat_0.5mps.toml")
    p = sample_perturbation(ranges, "treadmill_flat_0.5mps", 1, scenario.duration_s)
    perturbed = p.apply(scenario)
    assert perturbed.model.mass_scale == p.mass_scale and perturbed.seed == 1
    assert perturbed.robot.sole_friction == p.friction
    assert all(s.friction == p.friction for s in perturbed.surfaces)
    assert perturbed.robot.start_x_m == pytest.approx(p.start_x_offset_m)
    assert len(perturbed.pushes) == len(p.pushes) and scenario.robot.sole_friction is None


def test_a_bad_range_is_refused_naming_the_key(tmp_path):
    text = (
        (RECIPES / "experiments" / "perturbations.toml")
        .read_text()
        .replace("mass_scale = [0.9, 1.1]", "mass_scale = [1.1, 0.9]")
    )
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_perturbation_ranges(path)
    assert info.value.key == "ranges.mass_scale"
