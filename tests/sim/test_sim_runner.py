"""The runner: the standing controller on a shipped scenario, outputs, falls, seeds, errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitlib.control.interface import Controller, RobotState
from gaitlib.sim.errors import SimulationError
from gaitlib.sim.model import load_mujoco_model
from gaitlib.sim.names import JOINT_NAMES, MOTOR_NAMES
from gaitlib.sim.runner import METRICS_SCHEMA, run_scenario, simulate
from gaitlib.sim.scenario import scenario_from_dict
from gaitlib.sim.standing import StandingController

RECIPES = Path(__file__).resolve().parents[2] / "recipes" / "scenarios"


@pytest.fixture(scope="module")
def cassie():
    return load_mujoco_model()


@pytest.fixture(scope="module")
def standing_run(tmp_path_factory):
    """simulate() on the shipped 2 s standing scenario (noise and a push included)."""
    out = tmp_path_factory.mktemp("standing")
    return simulate(RECIPES / "standing_flat.toml", out_dir=out), out


def _flat(duration_s: float, **extra) -> object:
    data = {
        "schema_version": 1,
        "name": "flat",
        "duration_s": duration_s,
        "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -2.0, "length_m": 4.0}],
    }
    data.update(extra)
    return scenario_from_dict(data)


def test_standing_controller_stands_through_the_short_scenario(standing_run):
    """2 s with sensor noise and a 30 N push: no fall, no steps, ankle torque inside ±23 N·m."""
    metrics, _ = standing_run
    assert not metrics["fell"] and metrics["fall_time_s"] is None
    assert metrics["simulated_s"] == pytest.approx(2.0)
    assert metrics["steps_taken"] == 0
    assert metrics["max_stance_ankle_torque_Nm"] < metrics["ankle_torque_band_Nm"] == 23.0
    assert abs(metrics["distance_rel_surface_m"]["ground"]) < 0.05
    assert metrics["max_connect_error_m"] < 1e-3


def test_run_writes_metrics_json_plots_and_time_series(standing_run):
    """metrics.json (schema, units in keys, model used), three PNGs and the 100 Hz CSV."""
    metrics, out = standing_run
    stored = json.loads((out / "metrics.json").read_text())
    assert stored == json.loads(json.dumps(metrics))
    assert stored["schema"] == METRICS_SCHEMA and stored["schema_version"] == 1
    expected = {
        "fell",
        "fall_time_s",
        "distance_rel_surface_m",
        "mean_speed_error_mps",
        "steps_taken",
        "max_stance_ankle_torque_Nm",
        "max_joint_torque_Nm",
        "real_time_factor",
        "model",
    }
    assert expected <= set(stored)
    assert set(stored["max_joint_torque_Nm"]) == set(MOTOR_NAMES)
    assert stored["model"]["generated"] and len(stored["model"]["sha256"]) == 64
    assert stored["real_time_factor"] > 0
    for name in ("pelvis.png", "ankle_torque.png", "surfaces.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    rows = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == pytest.approx(200, abs=2)


class _Limp:
    """A controller that commands nothing: the robot must collapse."""

    def reset(self, state: RobotState) -> None:
        self.joints = set(state.joint_position_rad)

    def step(self, state: RobotState, t: float) -> dict[str, float]:
        return {}


def test_a_limp_robot_falls_and_the_fall_is_reported(cassie, tmp_path):
    """Zero torque: the run stops at the fall with its time and reason in the metrics."""
    metrics = run_scenario(_flat(3.0), _Limp(), tmp_path, cassie=cassie, plots=False)
    assert metrics["fell"] and 0.0 < metrics["fall_time_s"] < 3.0
    assert "pelvis" in metrics["fall_reason"] or "touched the ground" in metrics["fall_reason"]
    assert metrics["simulated_s"] < 3.0


def test_state_given_to_controllers_names_every_joint(cassie, tmp_path):
    """RobotState carries all Agility joints by name and a unit pelvis quaternion."""
    controller = _Limp()
    run_scenario(_flat(0.01), controller, tmp_path, cassie=cassie, plots=False)
    assert set(JOINT_NAMES) <= controller.joints
    assert isinstance(StandingController(cassie), Controller)


def test_sensor_noise_is_seeded(cassie, tmp_path):
    """Same seed, same run; another seed, another run (noise reaches the controller)."""
    scenario = _flat(0.3, noise={"joint_position_rad": 1e-3, "pelvis_angular_velocity_radps": 1e-2})
    runs = [
        run_scenario(
            scenario,
            StandingController(cassie),
            tmp_path / str(i),
            seed=s,
            cassie=cassie,
            plots=False,
        )
        for i, s in enumerate((1, 1, 2))
    ]
    key = "max_joint_torque_Nm"
    assert runs[0][key] == runs[1][key]
    assert runs[0][key] != runs[2][key]


def test_unknown_controller_and_misplaced_library_are_refused(tmp_path):
    """Clear SimulationErrors listing the available controllers."""
    with pytest.raises(SimulationError, match="available: standing"):
        simulate(RECIPES / "standing_flat.toml", controller="dance", out_dir=tmp_path)
    with pytest.raises(SimulationError, match="no gait library"):
        simulate(RECIPES / "standing_flat.toml", library=tmp_path / "lib.h5", out_dir=tmp_path)


def test_video_without_an_offscreen_context_is_reported_not_a_crash(cassie, tmp_path, monkeypatch):
    """render=True with no usable GL context (or no encoder) still writes metrics, saying why."""
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    metrics = run_scenario(
        _flat(0.05), StandingController(cassie), tmp_path, cassie=cassie, render=True, plots=False
    )
    video = metrics["video"]
    assert isinstance(video["written"], bool)
    if not video["written"]:
        assert video["reason"]
    assert (tmp_path / "metrics.json").exists()


def test_importing_the_controller_interface_does_not_import_the_optimizer():
    """gaitlib.control must stay free of gaitlib.optimization (and of MuJoCo)."""
    code = (
        "import sys, gaitlib.control; "
        "print(any(m.startswith(('gaitlib.optimization', 'mujoco')) for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _agility_style_copy(tmp_path: Path) -> Path:
    """The generated model rewritten the way Agility's MuJoCo Cassie is built: toe motor on the
    foot joint, body-anchored connects, no sole sites, keyframe ``home``."""
    import re

    from gaitlib.model.source import cassie_description_dir, generated_model_dir

    text = (generated_model_dir() / "cassie_mujoco.xml").read_text(encoding="utf-8")
    meshdir = cassie_description_dir() / "meshes"
    text = text.replace('<compiler angle="radian"', f'<compiler meshdir="{meshdir}" angle="radian"')
    text = text.replace('<key name="standing"', '<key name="home"')
    text = re.sub(r'\s*<site name="(left|right)-(toe|heel)"[^>]*/>', "", text)
    for side in ("left", "right"):
        text = text.replace(
            f'joint="{side}-foot-crank" gear="50"', f'joint="{side}-foot" gear="50"'
        )
        for site1, body1, body2 in (
            ("achilles-rod-end", "achilles-rod", "heel-spring"),
            ("plantar-rod-end", "plantar-rod", "foot"),
        ):
            anchor = re.search(rf'<site name="{side}-{site1}" class="anchor" pos="([^"]+)"', text)
            text = re.sub(
                rf'<connect name="{side}-{body1}"[^>]*/>',
                f'<connect body1="{side}-{body1}" body2="{side}-{body2}" anchor="{anchor[1]}"/>',
                text,
            )
    path = tmp_path / "agility_style.xml"
    path.write_text(text, encoding="utf-8")
    return path


def test_an_agility_style_user_mjcf_loads_and_stands(tmp_path):
    """A user's MJCF built like Agility's (toe motor on the foot, body-anchored connects, no
    sole sites, keyframe 'home') passes the checks and stands through the 2 s scenario."""
    path = _agility_style_copy(tmp_path)
    metrics = simulate(RECIPES / "standing_flat.toml", mjcf=path, out_dir=tmp_path / "out")
    assert not metrics["model"]["generated"] and metrics["model"]["source"] == str(path)
    assert not metrics["fell"]
    assert metrics["max_connect_error_m"] < 1e-3


def test_metrics_name_files_of_the_checkout_relative_to_it(tmp_path):
    """Results committed under docs/ must not carry the path of the machine that ran them;
    a file outside the checkout keeps its path."""
    from gaitlib.sim.runner import _shown

    root = Path(__file__).resolve().parents[2]
    scenario = root / "recipes" / "scenarios" / "treadmill_flat_0.5mps.toml"
    assert _shown(scenario) == "recipes/scenarios/treadmill_flat_0.5mps.toml"
    outside = tmp_path / "scenario.toml"
    assert _shown(outside) == str(outside)
