"""The walking controller on the full MuJoCo Cassie: the CI walks (flat ground, 15° incline,
onto a 1.2 m/s walkway).

Needs the shipped gait library ``library/walking.h5`` (skipped without one). These are the
short walks the experiments table's long runs stand on: the weight shift and the first step, a
flat walk at the gait speed, and a treadmill tilting to 15° under the robot.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
WALKING = ROOT / "library" / "walking.h5"
LIBRARIES = [WALKING] if WALKING.exists() else sorted((ROOT / "library").glob("*.h5"))

SCENARIO = """
schema_version = 1
name = "test-walk-flat"
duration_s = 1.5
[robot]
speed_profile = [[0, 0.5]]
[[surfaces]]
name = "ground"
kind = "ground"
start_x_m = -5.0
length_m = 20.0
"""


@pytest.mark.skipif(not LIBRARIES, reason="no optimized gait library in library/")
def test_weight_shift_and_first_step_complete_without_falling(tmp_path):
    """From standing, the launch and the first step end in a detected touchdown, upright."""
    from gaitlib.control.walking import WalkingController
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import load_scenario

    controller = WalkingController(LIBRARIES[0])
    launch_s = controller.config.launch.duration_s
    path = tmp_path / "flat.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    scenario = load_scenario(path)
    T = next(iter(controller.gaits.values())).step_duration_s
    scenario = dataclasses.replace(scenario, duration_s=launch_s + 1.2 * T)
    errors = []
    step = controller.step

    def logged(state, t):
        torques = step(state, t)
        if controller.status.mpc_status != "launch" and controller.status.steps == 0:
            errors.append(np.abs(controller.status.output_error).max())
        return torques

    controller.step = logged
    metrics = run_scenario(scenario, controller, tmp_path / "out", plots=False)
    assert not metrics["fell"], metrics["fall_reason"]
    assert controller.status.steps >= 1  # the first touchdown was detected
    assert controller.status.fallbacks.get("forced_step", 0) == 0
    assert controller.status.fallbacks.get("tick_error", 0) == 0
    assert max(errors) < 0.25  # outputs tracked through the first step [rad, m]
    assert metrics["max_stance_ankle_torque_Nm"] <= 45.0 + 1e-9


@pytest.mark.skipif(not LIBRARIES, reason="no optimized gait library in library/")
def test_walks_flat_ground_at_the_gait_speed_without_falling(tmp_path):
    """4 s on flat ground at the gait's speed: no fall, ≥ 6 touchdowns, the commanded distance
    within 25 %, heading within 0.3 rad of the gait's sway, stance ankle torque within ±23 N·m."""
    from gaitlib.control.walking import WalkingController
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import load_scenario

    controller = WalkingController(LIBRARIES[0])
    speed = controller.start_gait.speed_mps
    path = tmp_path / "flat.toml"
    path.write_text(SCENARIO.replace("[[0, 0.5]]", f"[[0, {speed}]]"), encoding="utf-8")
    scenario = dataclasses.replace(load_scenario(path), duration_s=4.0)
    headings = []
    step = controller.step

    def logged(state, t):
        torques = step(state, t)
        headings.append(abs(controller.status.heading_error_rad))
        return torques

    controller.step = logged
    metrics = run_scenario(scenario, controller, tmp_path / "out", plots=False)
    assert not metrics["fell"], metrics["fall_reason"]
    assert controller.status.steps >= 6
    walking_s = 4.0 - controller.config.launch.duration_s
    distance = metrics["distance_rel_surface_m"]["ground"]
    assert abs(distance - speed * walking_s) < 0.25 * speed * walking_s + 0.05
    assert max(headings) < 0.3  # the gait itself sways ±0.2 rad; no drift
    assert metrics["max_stance_ankle_torque_Nm"] <= 23.0 + 1e-6
    by_side = metrics["max_stance_ankle_demand_by_side_Nm"]  # each side stood: both measured
    assert metrics["max_stance_ankle_demand_Nm"] == max(by_side.values()) > 0.0
    assert 0.0 <= metrics["stance_ankle_saturated_fraction"] <= 1.0
    assert set(metrics["stance_ankle_saturated_fraction_by_side"]) == {"left", "right"}
    assert controller.status.fallbacks.get("tick_error", 0) == 0


INCLINE_15 = """
schema_version = 1
name = "test-walk-incline-15deg"
duration_s = 24.0
[robot]
speed_profile = [[0, 0], [2, 0], [3, 0.5], [24, 0.5]]
[[surfaces]]
name = "treadmill"
kind = "treadmill"
start_x_m = -2.0
length_m = 4.0
width_m = 1.5
pivot = "center"
speed_profile = [[0, 0], [2, 0], [3, 0.5], [24, 0.5]]
incline_profile = [[0, 0], [4, 0], [19, 15], [24, 15]]
"""


@pytest.mark.skipif(not LIBRARIES, reason="no optimized gait library in library/")
def test_walks_a_treadmill_tilting_to_15_degrees_on_the_gait_for_the_estimated_slope(tmp_path):
    """0.5 m/s on a belt tilting 0 → 15° at 1°/s, then 5 s at 15°: no fall, the robot stays on
    the belt, the incline estimate (from the stance foot, no terrain input) ends within 2° of
    15° and the controller walks the 15° gait; stance ankle torque within ±23 N·m."""
    from gaitlib.control import WalkingConfig
    from gaitlib.control.walking import WalkingController
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import load_scenario

    controller = WalkingController(
        LIBRARIES[0], config=WalkingConfig().replace(gait_selection={"nearest_incline": True})
    )
    path = tmp_path / "incline.toml"
    path.write_text(INCLINE_15, encoding="utf-8")
    metrics = run_scenario(load_scenario(path), controller, tmp_path / "out", plots=False)
    assert not metrics["fell"], metrics["fall_reason"]
    status = controller.status
    assert abs(status.incline_estimate_deg - 15.0) < 2.0
    assert controller._gait.incline_deg == 15.0
    assert metrics["max_stance_ankle_torque_Nm"] <= 23.0 + 1e-6
    assert status.fallbacks.get("tick_error", 0) == 0


WALKWAY_12 = ROOT / "recipes" / "scenarios" / "walkway_1.2mps.toml"


@pytest.mark.skipif(not LIBRARIES, reason="no optimized gait library in library/")
def test_boards_a_walkway_moving_faster_than_it_walks_by_taking_the_first_step_back(tmp_path):
    """The experiments' 1.2 m/s walkway, up to 3.5 s after the robot reaches it (walking
    0.5 m/s on the ground): the first foot on the belt is carried off 1.2 m/s faster, the
    step is taken back once (the boarding step) and the robot then walks on the belt, upright,
    forward relative to it, stance ankle torque within ±23 N·m. Without the boarding step it
    fell here at 7.0 s."""
    from gaitlib.control.walking import WalkingController
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import load_scenario

    controller = WalkingController(LIBRARIES[0])
    scenario = dataclasses.replace(load_scenario(WALKWAY_12), duration_s=9.5)
    metrics = run_scenario(scenario, controller, tmp_path / "out", plots=False)
    assert not metrics["fell"], metrics["fall_reason"]
    assert controller.status.boarding_steps == 1
    assert metrics["time_on_surface_s"]["walkway"] > 3.0
    assert metrics["distance_rel_surface_m"]["walkway"] > 0.0
    assert metrics["max_stance_ankle_torque_Nm"] <= 23.0 + 1e-6
    assert controller.status.fallbacks.get("tick_error", 0) == 0
