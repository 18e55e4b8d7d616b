"""The push sweep: bisection brackets the force a robot survives, checked with a fake robot whose
limits are known, so no walking simulation runs here."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gaitlib.errors import ConfigError
from gaitlib.sim.errors import SimulationError
from gaitlib.sim.pushes import (
    PushDirection,
    PushSweepConfig,
    PushTrial,
    bisect_largest_survived,
    largest_survived_push,
    mid_stance_time,
)
from gaitlib.sim.scenario import Push, load_scenario

RECIPES = Path(__file__).resolve().parents[2] / "recipes" / "scenarios"
FIXED = PushSweepConfig(align_to_mid_stance=False)


class _FakeRobot:
    """A runner stand-in that falls when its one push is stronger than a limit per direction."""

    def __init__(self, limits_N: dict[PushDirection, float], baseline_falls: bool = False):
        self.limits_N = limits_N
        self.baseline_falls = baseline_falls
        self.calls: list[tuple] = []

    def __call__(self, scenario, out_dir: Path) -> dict:
        self.calls.append((scenario, out_dir))
        if not scenario.pushes:
            return {"fell": self.baseline_falls, "fall_time_s": 1.0, "steps_taken": 30}
        (push,) = scenario.pushes
        force = np.array(push.force_N)
        magnitude = float(np.linalg.norm(force))
        direction = next(
            d for d in PushDirection if np.allclose(force, magnitude * np.array(d.unit))
        )
        fell = magnitude > self.limits_N[direction]
        return {"fell": fell, "fall_time_s": push.t_s + 0.5 if fell else None}


def _sweep(limits: dict[PushDirection, float], config=FIXED, **kwargs):
    robot = _FakeRobot(limits, **kwargs)
    scenario = load_scenario(RECIPES / "robust_pushes.toml")
    sweep = largest_survived_push(
        scenario, "walking", Path("unused"), config=config, run=robot, log=lambda _: None
    )
    return sweep, robot


def test_bisection_brackets_known_limits_exactly_with_the_expected_trials():
    """Limits 137 N forward, 90 N backward, above 400 N left, 0 N right: brackets
    (125, 137.5), (87.5, 100), (400, none: max itself tried), (0, 12.5); five halvings of
    [0, 400] N to 12.5 N per direction, one more where nothing fell."""
    F, B, L, R = PushDirection
    sweep, robot = _sweep({F: 137.0, B: 90.0, L: math.inf, R: 0.0})
    got = {r.direction: r for r in sweep.results}
    assert (got[F].largest_survived_N, got[F].smallest_fallen_N) == (125.0, 137.5)
    assert [t.force_N for t in got[F].trials] == [200, 100, 150, 125, 137.5]
    assert (got[B].largest_survived_N, got[B].smallest_fallen_N) == (87.5, 100.0)
    assert (got[L].largest_survived_N, got[L].smallest_fallen_N) == (400.0, None)
    assert [t.force_N for t in got[L].trials] == [200, 300, 350, 375, 387.5, 400]
    assert (got[R].largest_survived_N, got[R].smallest_fallen_N) == (0.0, 12.5)
    assert all(t.fell for t in got[R].trials)
    assert got[F].largest_survived_impulse_Ns == pytest.approx(125.0 * 0.2)
    assert sweep.runs == len(robot.calls) == 1 + 5 + 5 + 6 + 5


def test_bisection_bracket_contains_the_limit_and_is_no_wider_than_the_resolution():
    """Property over 200 seeded limits and resolutions: survived ≤ limit < fallen, fallen −
    survived ≤ resolution, every trial's verdict is the fake robot's."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        limit = float(rng.uniform(0.0, 399.0))
        resolution = float(rng.choice([5.0, 10.0, 12.5, 40.0]))

        def trial(force, limit=limit):
            return PushTrial(force, force > limit)

        survived, fallen, trials = bisect_largest_survived(trial, 400.0, resolution)
        assert fallen is not None and survived <= limit < fallen
        assert fallen - survived <= resolution
        assert all(t.fell == (t.force_N > limit) for t in trials)
        halvings = math.ceil(math.log2(400.0 / resolution))
        # 400 N itself is tried only when every midpoint was survived.
        assert len(trials) == halvings + all(not t.fell for t in trials[:halvings])


def test_each_trial_is_the_scenario_with_one_push_in_its_direction_and_a_recovery_window():
    """Baseline first (no push, long enough for any trial); each trial replaces the pushes by
    one 0.2 s push of the tried force along its world axis at 8 s, lasting 4 s after the push;
    every run writes to its own folder."""
    F, B, L, R = PushDirection
    sweep, robot = _sweep({F: 50.0, B: 50.0, L: 50.0, R: 50.0})
    (baseline, _), *trials = robot.calls
    assert baseline.pushes == () and baseline.duration_s >= 8.0 + 0.2 + 4.0
    for scenario, _ in trials:
        (push,) = scenario.pushes
        assert (push.t_s, push.duration_s) == (8.0, 0.2)
        assert scenario.duration_s == pytest.approx(12.2)
        assert push.force_N[2] == 0.0
    first = {
        d: next(s.pushes[0] for s, out in trials if out.name.startswith(d.value))
        for d in (F, B, L, R)
    }
    assert first == {
        F: Push(8.0, 0.2, (200.0, 0.0, 0.0)),
        B: Push(8.0, 0.2, (-200.0, 0.0, 0.0)),
        L: Push(8.0, 0.2, (0.0, 200.0, 0.0)),
        R: Push(8.0, 0.2, (0.0, -200.0, 0.0)),
    }
    folders = [out for _, out in robot.calls]
    assert len(set(folders)) == len(folders)
    assert sweep.baseline_steps == 30 and sweep.run_duration_s == pytest.approx(12.2)
    data = json.loads(json.dumps(sweep.to_dict()))
    assert [d["direction"] for d in data["directions"]] == ["forward", "backward", "left", "right"]
    assert data["runs"] == len(robot.calls)


def test_a_robot_that_falls_without_a_push_is_refused():
    """If the unpushed baseline falls, no limit is measured: a SimulationError, and no trial."""
    with pytest.raises(SimulationError, match="falls without any push"):
        _sweep(dict.fromkeys(PushDirection, 100.0), baseline_falls=True)


def _alternating(period_s=0.4, double_s=0.04, until_s=10.0, dt=0.01):
    """Foot contacts of a walk: single support on alternating feet, short double support."""
    n = np.arange(round(until_s / dt))  # integer samples: no rounding at the phase edges
    t = n * dt
    per_step = round(period_s / dt)
    step = n // per_step
    double = n % per_step < round(double_s / dt)
    left = double | (step % 2 == 0)
    right = double | (step % 2 == 1)
    return t.tolist(), left.tolist(), right.tolist()


def test_mid_stance_is_the_middle_of_the_first_single_support_after_the_time_asked():
    """Steps of 0.4 s with 0.04 s double support: after 8.0 s (a touchdown) the first single
    support runs 8.04–8.39 s (samples), so mid-stance is 8.215 s; asked after 8.05 s it is the
    next one, 8.615 s."""
    t, left, right = _alternating()
    assert mid_stance_time(t, left, right, 8.0) == pytest.approx(8.215)
    assert mid_stance_time(t, left, right, 8.05) == pytest.approx(8.615)
    with pytest.raises(SimulationError, match="no single-support"):
        mid_stance_time(t, [True] * len(t), [True] * len(t), 1.0)  # standing: never single


def test_aligned_pushes_are_centred_on_the_baseline_mid_stance(tmp_path):
    """With alignment on, the push is centred on the mid-stance read from the baseline's
    timeseries.csv: 0.2 s from 8.115 s around the 8.215 s mid-stance."""
    t, left, right = _alternating(until_s=14.0)

    def run(scenario, out_dir: Path) -> dict:
        if not scenario.pushes:
            out_dir.mkdir(parents=True)
            with (out_dir / "timeseries.csv").open("w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(["t_s", "left_contact", "right_contact"])
                writer.writerows(zip(t, map(float, left), map(float, right), strict=True))
            return {"fell": False}
        assert scenario.pushes[0].t_s == pytest.approx(8.115)
        return {"fell": True}

    config = PushSweepConfig(directions=(PushDirection.LEFT,))
    sweep = largest_survived_push(
        load_scenario(RECIPES / "robust_pushes.toml"),
        "walking",
        tmp_path,
        config=config,
        run=run,
        log=lambda _: None,
    )
    assert sweep.push_time_s == pytest.approx(8.115)
    assert sweep.results[0].smallest_fallen_N == 12.5


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"push_duration_s": 0.0}, "push_duration_s"),
        ({"max_force_N": -1.0}, "max_force_N"),
        ({"resolution_N": 500.0}, "resolution_N"),
        ({"directions": ()}, "directions"),
        ({"directions": (PushDirection.LEFT, PushDirection.LEFT)}, "directions"),
        ({"push_after_s": 700.0}, "push_after_s"),
    ],
)
def test_bad_sweep_settings_are_refused_naming_the_field(kwargs, field):
    """A ConfigError names the field and what is allowed."""
    with pytest.raises(ConfigError) as info:
        PushSweepConfig(**kwargs)
    assert info.value.field == field


def test_a_rerun_removes_the_run_folders_of_an_earlier_sweep_it_did_not_visit(tmp_path):
    """Folders named like a run that this sweep did not produce are removed; the baseline, the
    visited runs and anything not named like a run are kept."""
    out = tmp_path / "pushes"
    for name in ("forward_87.5N", "left_1000N", "baseline", "notes", "forward_200N"):
        (out / name).mkdir(parents=True)

    def run(scenario, out_dir: Path) -> dict:
        out_dir.mkdir(parents=True, exist_ok=True)
        return _FakeRobot({d: 50.0 for d in PushDirection})(scenario, out_dir)

    scenario = load_scenario(RECIPES / "robust_pushes.toml")
    largest_survived_push(scenario, "walking", out, config=FIXED, run=run, log=lambda _: None)
    names = {p.name for p in out.iterdir()}
    assert "forward_87.5N" not in names and "left_1000N" not in names
    assert {"baseline", "notes", "forward_200N"} <= names
