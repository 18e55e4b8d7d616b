"""Recipes: every error names the file and key before anything is solved; hashes are stable."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from gaitlib.errors import GaitlibError
from gaitlib.generation.recipe import RecipeError, load_recipe, parse_recipe
from gaitlib.resources import Kind, shipped

ROOT = Path(__file__).resolve().parents[2]


def error_of(text: str) -> RecipeError:
    with pytest.raises(RecipeError) as info:
        parse_recipe(text, path="bad.toml")
    return info.value


def test_every_listed_recipe_is_a_build_recipe():
    """`gaitlib list recipes` shows only files `gaitlib build` takes (not the Monte Carlo
    ranges, which live in recipes/experiments/)."""
    listed = shipped(Kind.RECIPES)
    assert {"paper", "walking", "grid_5x5"} <= set(listed)
    for path in listed.values():
        assert load_recipe(path).gaits


def test_shipped_recipes_are_valid_and_hold_the_expected_gaits():
    """paper.toml holds marching plus 0/4/8/15/20 deg at 0.5 m/s; grid_5x5 25 (mesh 10)."""
    paper = load_recipe(ROOT / "recipes" / "paper.toml")
    points = sorted(g.point for g in paper.gaits)
    assert points == [(0, 0), (0, 0.5), (4, 0.5), (8, 0.5), (15, 0.5), (20, 0.5)]
    assert all(g.spec.step_duration_s == 0.4 and g.spec.nodes == 10 for g in paper.gaits)
    grid = load_recipe(ROOT / "recipes" / "grid_5x5.toml")
    assert len(grid.gaits) == 25 and {g.spec.nodes for g in grid.gaits} == {10}
    assert sorted({g.point[1] for g in grid.gaits}) == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])


def test_unknown_key_is_named_with_file_table_and_line():
    """A misspelt key gives RecipeError naming it, its table and its line."""
    err = error_of("[defaults]\nnodes = 5\nclearence_m = 0.1\n")
    assert err.key == "defaults.clearence_m" and err.line == 3
    assert "bad.toml:3" in str(err) and "clearance_m" in str(err)  # lists the allowed keys
    err = error_of(
        "[[gait]]\nincline_deg = 0\nspeed_mps = 0.5\n[gait.overrides.solver]\ntol2 = 1\n"
    )
    assert err.key == "gait[0].overrides.solver.tol2" and err.line == 5
    assert error_of("colour = 'red'\n").key == "colour"


def test_out_of_range_value_reuses_gait_spec_validation_naming_the_gait():
    """An incline of 30 deg in the second entry names gait[1].incline_deg and its line."""
    text = (
        "[[gait]]\nincline_deg = 2\nspeed_mps = 0.5\n[[gait]]\nincline_deg = 30\nspeed_mps = 0.5\n"
    )
    err = error_of(text)
    assert err.key == "gait[1].incline_deg" and err.line == 5
    assert "[0.0, 20.0]" in str(err)
    assert isinstance(err, GaitlibError)
    err = error_of(
        "[defaults]\nspeed_mps = 0.5\n[grid]\nincline_deg = [0, 25]\nspeed_mps = [0.5]\n"
    )
    assert err.key == "grid.incline_deg" and "25" in str(err)


def test_empty_grid_is_refused():
    """An empty list, or stop < start, leaves no gait and is refused naming the axis."""
    assert error_of("[grid]\nincline_deg = []\nspeed_mps = [0.5]\n").key == "grid.incline_deg"
    err = error_of("[grid]\nincline_deg = [0]\nspeed_mps = {start = 1.0, stop = 0.5, step = 0.1}\n")
    assert err.key == "grid.speed_mps" and "empty" in str(err)
    assert error_of("name = 'nothing'\n").key == "gait"


def test_duplicate_points_and_ids_are_refused():
    """Two gaits at one (incline, speed), or with one id, are refused."""
    grid = "[grid]\nincline_deg = [0, 5]\nspeed_mps = [0.5]\n"
    err = error_of("[[gait]]\nincline_deg = 5.0\nspeed_mps = 0.5\n" + grid)
    assert "duplicate point" in str(err)
    both = "[[gait]]\nid = 'a'\nincline_deg = 1\nspeed_mps = 0.5\n"
    err = error_of(both + both.replace("incline_deg = 1", "incline_deg = 2"))
    assert "duplicate gait id 'a'" in str(err)


def test_recipe_hash_ignores_formatting_but_not_settings():
    """Comments and key order do not change recipe_sha256; a setting does."""
    a = parse_recipe("[defaults]\nnodes = 5\nspeed_mps = 0.5\n[grid]\nincline_deg=[0, 5]\n"
                     "speed_mps=[0.5]\n")  # fmt: skip
    b = parse_recipe("# comment\n[grid]\nspeed_mps = [0.5]\nincline_deg = [0.0, 5.0]\n"
                     "[defaults]\nspeed_mps = 0.5\nnodes = 5\n")  # fmt: skip
    c = parse_recipe("[defaults]\nnodes = 6\n[grid]\nincline_deg=[0, 5]\nspeed_mps=[0.5]\n")
    assert a.sha256 == b.sha256 != c.sha256


def test_a_missing_recipe_file_is_a_recipe_error(tmp_path):
    """A missing file raises RecipeError with the path."""
    with pytest.raises(RecipeError, match=r"nope\.toml"):
        load_recipe(tmp_path / "nope.toml")


def test_checking_a_recipe_and_planning_a_build_load_no_solver():
    """Importing the recipe and build modules loads neither CasADi, Pinocchio nor Dask."""
    code = (
        "import sys\n"
        "import gaitlib.generation, gaitlib.generation.recipe, gaitlib.generation.build\n"
        "heavy = {'casadi', 'pinocchio', 'distributed', 'gaitlib.optimization.solve'}\n"
        "assert not heavy & set(sys.modules), sorted(heavy & set(sys.modules))\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
