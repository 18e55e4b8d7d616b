"""Scenario files: every shipped one validates; bad ones are refused naming the file and key."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.sim.errors import ScenarioError
from gaitlib.sim.profile import PEAK_ACCEL_FACTOR, PEAK_RATE_FACTOR, Profile
from gaitlib.sim.scenario import (
    MAX_INCLINE_ACCEL_DEGPS2,
    Gantry,
    ModelScaling,
    SurfaceKind,
    load_scenario,
)

RECIPES = Path(__file__).resolve().parents[2] / "recipes" / "scenarios"
SHIPPED = sorted(RECIPES.rglob("*.toml"))
PAPER = sorted((RECIPES / "paper").glob("*.toml"))
OURS = sorted(RECIPES.glob("*.toml"))

MINIMAL = """
schema_version = 1
name = "t"
duration_s = 2.0

[robot]
start_x_m = 0.0

[[surfaces]]
name = "ground"
kind = "ground"
start_x_m = -1.0
length_m = 2.0
"""


def test_the_paper_scenarios_are_all_shipped():
    """Flat sweep, four inclines, 0-20-0, ground-to-treadmill at four inclines, three walkways."""
    names = {p.stem for p in SHIPPED}
    expected = {f"treadmill_flat_{v}mps" for v in ("0.5", "1.0", "1.5", "2.0", "2.2")}
    expected |= {"treadmill_incline_4deg_2.0mps", "treadmill_incline_8deg_2.0mps"}
    expected |= {"treadmill_incline_15deg_1.5mps", "treadmill_incline_20deg_1.5mps"}
    expected |= {"treadmill_incline_0_20_0deg_0.9mps"}
    expected |= {
        f"ground_to_treadmill_{d}"
        for d in ("4deg_2.0mps", "8deg_2.0mps", "15deg_1.5mps", "20deg_1.5mps")
    }
    expected |= {f"walkway_{v}mps" for v in ("0.5", "0.8", "1.2")}
    expected |= {f"robust_{e}" for e in ("mass_plus10", "mass_minus10", "noise", "pushes")}
    expected |= {"robust_stiffness_plus10", "robust_stiffness_minus10"}
    assert expected <= names


@pytest.mark.parametrize("path", SHIPPED, ids=[p.relative_to(RECIPES).as_posix() for p in SHIPPED])
def test_every_shipped_scenario_loads_and_validates(path):
    """Each recipe parses into a frozen Scenario whose robot starts on a level surface at rest."""
    scenario = load_scenario(path)
    assert scenario.path == path and scenario.duration_s > 0
    start = scenario.surface_at(scenario.robot.start_x_m, 0.0)
    assert start is not None and start.incline_rad(0.0) == 0.0 and start.velocity_x(0.0) == 0.0
    for surface in scenario.surfaces:
        assert surface.incline_profile_deg.peak_acceleration() <= MAX_INCLINE_ACCEL_DEGPS2


def test_paper_speeds_and_inclines_are_reached(tmp_path):
    """The flat 2.2 m/s belt, the 20 deg incline and the 1.2 m/s walkway hold their targets."""
    flat = load_scenario(RECIPES / "treadmill_flat_2.2mps.toml").surfaces[0]
    assert flat.kind is SurfaceKind.TREADMILL and flat.speed_mps.value(29.0) == 2.2
    assert flat.velocity_x(29.0) == pytest.approx(-2.2)  # the belt runs backwards
    steep = load_scenario(RECIPES / "treadmill_incline_20deg_1.5mps.toml").surfaces[0]
    assert math.degrees(steep.incline_rad(35.0)) == pytest.approx(20.0)
    walkway = load_scenario(RECIPES / "walkway_1.2mps.toml").surfaces[1]
    assert walkway.velocity_x(10.0) == pytest.approx(1.2)  # carries the robot forwards
    up_down = load_scenario(RECIPES / "treadmill_incline_0_20_0deg_0.9mps.toml").surfaces[0]
    assert [round(math.degrees(up_down.incline_rad(t)), 9) for t in (4, 25, 50)] == [0, 20, 0]


def test_robustness_scenarios_perturb_one_thing_each_on_the_flat_0_5mps_treadmill():
    """Mass ±10 %, spring stiffness ±10 %, sensor noise: the same 20 s flat treadmill at
    0.5 m/s, and each file changes only its own perturbation."""
    expected = {
        "robust_mass_plus10": ModelScaling(mass_scale=1.1),
        "robust_mass_minus10": ModelScaling(mass_scale=0.9),
        "robust_stiffness_plus10": ModelScaling(spring_stiffness_scale=1.1),
        "robust_stiffness_minus10": ModelScaling(spring_stiffness_scale=0.9),
        "robust_noise": ModelScaling(),
        "robust_pushes": ModelScaling(),
    }
    for stem, model in expected.items():
        scenario = load_scenario(RECIPES / f"{stem}.toml")
        (belt,) = scenario.surfaces
        assert scenario.duration_s == 20.0 and scenario.model == model, stem
        assert belt.kind is SurfaceKind.TREADMILL and belt.incline_rad(15.0) == 0.0
        assert belt.speed_mps.value(15.0) == scenario.robot.speed_profile_mps.value(15.0) == 0.5
        assert scenario.noise.any == (stem == "robust_noise"), stem
        assert bool(scenario.pushes) == (stem == "robust_pushes"), stem
    noise = load_scenario(RECIPES / "robust_noise.toml").noise
    assert noise.joint_position_rad == 1e-3 and noise.pelvis_orientation_rad == 0.005


def _header(path: Path) -> str:
    """The comment block at the top of a scenario file."""
    lines = path.read_text(encoding="utf-8").splitlines()
    end = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    return "\n".join(lines[:end])


def test_paper_scenarios_cite_the_paper_and_ours_do_not_claim_to_be_the_paper():
    """Every file in paper/ opens by naming the paper's section it follows; the others never
    say 'Paper' (they are our own protocols)."""
    assert len(PAPER) == 18
    for path in PAPER:
        assert "Follows the paper, section '" in _header(path), path.name
    for path in OURS:
        assert "Paper" not in path.read_text(encoding="utf-8"), path.name


@pytest.mark.parametrize("mu", ["", "_mu0.6"])
@pytest.mark.parametrize(("incline", "top"), [(4, 2.0), (8, 2.0), (15, 1.5), (20, 1.5)])
def test_paper_ground_to_treadmill_has_a_gap_a_step_and_a_0_2mps_belt_then_the_top_speed(
    incline, top, mu
):
    """A real gap between the ground and the belt, the belt's top above the ground, the belt
    at 0.2 m/s while the robot steps on, then the paper's top speed for that incline; the
    sole and every surface at the row's friction."""
    stem = f"ground_to_treadmill_{incline}deg_{top}mps{mu}"
    scenario = load_scenario(RECIPES / "paper" / f"{stem}.toml")
    ground, belt = scenario.surface("ground"), scenario.surface("treadmill")
    gap = belt.extent_x(0.0)[0] - ground.extent_x(0.0)[1]
    assert gap == pytest.approx(0.10) and belt.height_m - ground.height_m == pytest.approx(0.05)
    assert math.degrees(belt.incline_rad(10.0)) == pytest.approx(incline)
    assert belt.speed_mps.value(10.0) == 0.2 and belt.speed_mps.value(40.0) == top
    assert scenario.robot.speed_profile_mps.value(40.0) == top
    assert scenario.course_names == ("ground", "treadmill")
    mu_value = 0.6 if mu else 1.0
    assert scenario.robot.sole_friction == mu_value
    assert all(s.friction == mu_value for s in scenario.surfaces)


def test_paper_flat_treadmill_reaches_2_2mps_and_the_continuous_incline_keeps_0_9mps():
    """Flat belt at 2.2 m/s from 18 s; the incline runs 0 → 20 → 0° on a 0.9 m/s belt."""
    flat = load_scenario(RECIPES / "paper" / "treadmill_flat_2.2mps.toml").surfaces[0]
    assert flat.speed_mps.value(25.0) == 2.2
    path = RECIPES / "paper" / "treadmill_incline_0_20_0deg_0.9mps.toml"
    belt = load_scenario(path).surfaces[0]
    assert all(belt.speed_mps.value(t) == 0.9 for t in (5.0, 20.0, 30.0, 45.0, 55.0))
    assert [round(math.degrees(belt.incline_rad(t)), 9) for t in (5, 25, 50)] == [0, 20, 0]


@pytest.mark.parametrize("speed", ["0.5", "0.8", "1.2"])
def test_paper_walkways_have_a_gantry_tug_and_the_faster_two_a_diagonal_approach(speed):
    """Tug: 0 until 1 m before the walkway's end, 40 N backwards from its end. Diagonal at
    10° for 0.8 and 1.2 m/s (as in the paper), and the crossing stays on the 1.2 m belt."""
    scenario = load_scenario(RECIPES / "paper" / f"walkway_{speed}mps.toml")
    walkway = scenario.surface("walkway")
    end = walkway.extent_x(0.0)[1]
    assert scenario.gantry == Gantry(end - 1.0, end, 40.0)
    assert scenario.gantry.force_x_N(end - 1.0) == 0.0
    assert scenario.gantry.force_x_N(end + 2.0) == -40.0
    heading = scenario.robot.start_heading_deg
    assert heading == (10.0 if speed != "0.5" else 0.0)
    slope = math.tan(math.radians(heading))
    for x in walkway.extent_x(0.0):
        y = scenario.robot.start_y_m + (x - scenario.robot.start_x_m) * slope
        assert abs(y) < 0.5 * walkway.width_m - 0.25, (x, y)
    assert scenario.course_names == ("ground-before", "walkway", "ground-after")


def test_schema_1_1_keys_are_refused_in_a_schema_1_file_and_read_in_a_1_1_file(tmp_path):
    """Old files keep loading; the new keys need schema_version = 1.1."""
    extra = "start_heading_deg = 10.0\nsole_friction = 0.6\nstart_y_m = 0.2\n"
    text = MINIMAL.replace("start_x_m = 0.0\n", "start_x_m = 0.0\n" + extra, 1)
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, text))
    assert info.value.key.startswith("robot.") and "1.1" in str(info.value)
    newer = text.replace("schema_version = 1", "schema_version = 1.1")
    robot = load_scenario(_write(tmp_path, newer)).robot
    assert (robot.start_heading_deg, robot.sole_friction, robot.start_y_m) == (10.0, 0.6, 0.2)
    assert load_scenario(_write(tmp_path, MINIMAL)).robot.sole_friction is None


def test_the_default_course_is_the_start_surface_and_those_ahead(tmp_path):
    """A surface behind the start is never on the course unless the file says so."""
    behind = '\n[[surfaces]]\nname = "behind"\nkind = "ground"\nstart_x_m = -3.0\nlength_m = 2.0\n'
    ahead = '\n[[surfaces]]\nname = "ahead"\nkind = "ground"\nstart_x_m = 1.5\nlength_m = 2.0\n'
    scenario = load_scenario(_write(tmp_path, MINIMAL + behind + ahead))
    assert scenario.course_names == ("ground", "ahead")


def test_model_scaling_defaults_to_the_nominal_robot_and_reads_the_model_table(tmp_path):
    """No [model] table: both scales 1 (old files keep their meaning under schema 1); the
    table's keys are read as given."""
    assert load_scenario(_write(tmp_path, MINIMAL)).model == ModelScaling(1.0, 1.0)
    text = MINIMAL + "\n[model]\nmass_scale = 1.1\nspring_stiffness_scale = 0.9\n"
    assert load_scenario(_write(tmp_path, text)).model == ModelScaling(1.1, 0.9)


@pytest.mark.parametrize("field", ["mass_scale", "spring_stiffness_scale"])
@pytest.mark.parametrize("value", [0.49, 1.51, math.inf, math.nan])
def test_model_scales_outside_half_to_one_and_a_half_are_refused_naming_field_value_range(
    tmp_path, field, value
):
    """In code a ConfigError, in a file a ScenarioError at model.<field>; both name the value and
    the allowed range [0.5, 1.5]. The ends of the range are allowed."""
    with pytest.raises(ConfigError) as info:
        ModelScaling(**{field: value})
    assert info.value.field == field and "[0.5, 1.5]" in str(info.value)
    assert ModelScaling(**{field: 0.5}) and ModelScaling(**{field: 1.5})
    if math.isfinite(value):
        path = _write(tmp_path, MINIMAL + f"\n[model]\n{field} = {value}\n")
        with pytest.raises(ScenarioError) as err:
            load_scenario(path)
        assert err.value.key == f"model.{field}"
        assert str(value) in str(err.value) and "[0.5, 1.5]" in str(err.value)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "case.toml"
    path.write_text(text, encoding="utf-8")
    return path


BAD_CASES = [
    ("unknown top key", "speed = 1\n" + MINIMAL, "speed"),
    (
        "typo in a surface key",
        MINIMAL.replace("length_m = 2.0", "lenght_m = 2.0"),
        "surfaces[0].lenght_m",
    ),
    ("missing length", MINIMAL.replace("length_m = 2.0", ""), "surfaces[0].length_m"),
    (
        "negative length",
        MINIMAL.replace("length_m = 2.0", "length_m = -2.0"),
        "surfaces[0].length_m",
    ),
    ("string for a number", MINIMAL.replace("duration_s = 2.0", 'duration_s = "2"'), "duration_s"),
    ("bad kind", MINIMAL.replace('kind = "ground"', 'kind = "lava"'), "surfaces[0].kind"),
    ("wrong schema", MINIMAL.replace("schema_version = 1", "schema_version = 7"), "schema_version"),
    (
        "course naming a missing surface",
        MINIMAL.replace("schema_version = 1", 'schema_version = 1.1\ncourse = ["ground", "moon"]'),
        "course",
    ),
    (
        "course not starting where the robot stands",
        MINIMAL.replace("schema_version = 1", 'schema_version = 1.1\ncourse = ["b"]')
        + '\n[[surfaces]]\nname = "b"\nkind = "ground"\nstart_x_m = 1.5\nlength_m = 1.0\n',
        "course",
    ),
    (
        "sole friction out of range",
        MINIMAL.replace("schema_version = 1", "schema_version = 1.1").replace(
            "start_x_m = 0.0\n", "start_x_m = 0.0\nsole_friction = 3.0\n", 1
        ),
        "robot.sole_friction",
    ),
    (
        "gantry full before it is slack",
        MINIMAL.replace("schema_version = 1", "schema_version = 1.1")
        + "\n[gantry]\nfree_until_x_m = 2.0\nfull_at_x_m = 1.0\nmax_force_N = 40\n",
        "gantry.full_at_x_m",
    ),
    (
        "gantry in a schema 1 file",
        MINIMAL + "\n[gantry]\nfree_until_x_m = 2.0\nfull_at_x_m = 3.0\nmax_force_N = 40\n",
        "gantry",
    ),
    (
        "start beside the surface",
        MINIMAL.replace("schema_version = 1", "schema_version = 1.1").replace(
            "start_x_m = 0.0\n", "start_x_m = 0.0\nstart_y_m = 1.0\n", 1
        ),
        "robot.start_y_m",
    ),
    ("start over a gap", MINIMAL.replace("start_x_m = 0.0", "start_x_m = 5.0"), "robot.start_x_m"),
    (
        "times not increasing",
        MINIMAL
        + '\n[[surfaces]]\nname = "belt"\nkind = "walkway"\nstart_x_m = 1.0\nlength_m = 2.0\n'
        "speed_profile = [[0, 0], [3, 0.5], [2, 0.5]]\n",
        "surfaces[1].speed_profile[2]",
    ),
    (
        "incline changing too abruptly",
        MINIMAL
        + '\n[[surfaces]]\nname = "tm"\nkind = "treadmill"\nstart_x_m = 1.0\nlength_m = 2.0\n'
        "incline_profile = [[0, 0], [1, 10]]\n",
        "surfaces[1].incline_profile",
    ),
    (
        "overlapping surfaces",
        MINIMAL + '\n[[surfaces]]\nname = "g2"\nkind = "ground"\nstart_x_m = 0.5\nlength_m = 2.0\n',
        "surfaces",
    ),
    (
        "speed on stationary ground",
        MINIMAL.replace('kind = "ground"', 'kind = "ground"\nspeed_profile = [[0, 1.0]]'),
        "surfaces[0].speed_profile",
    ),
    (
        "push with four numbers",
        MINIMAL.replace("duration_s = 2.0", "duration_s = 2.0\npushes = [[1, 0.1, 10, 0]]"),
        "pushes[0]",
    ),
    (
        "negative push duration",
        MINIMAL.replace("duration_s = 2.0", "duration_s = 2.0\npushes = [[1, -0.1, 10, 0, 0]]"),
        "pushes[0].duration_s",
    ),
    (
        "negative noise",
        MINIMAL + "\n[noise]\njoint_position_rad = -1e-3\n",
        "noise.joint_position_rad",
    ),
    ("unknown noise", MINIMAL + "\n[noise]\nimu_bias = 1e-3\n", "noise.imu_bias"),
    ("unknown model key", MINIMAL + "\n[model]\nmass = 1.1\n", "model.mass"),
    ("string model scale", MINIMAL + '\n[model]\nmass_scale = "1.1"\n', "model.mass_scale"),
    (
        "spring scale out of range",
        MINIMAL + "\n[model]\nspring_stiffness_scale = 2.0\n",
        "model.spring_stiffness_scale",
    ),
]


@pytest.mark.parametrize(("case", "text", "key"), BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_scenario_files_are_refused_naming_the_file_and_key(tmp_path, case, text, key):
    """A ScenarioError (a GaitlibError) whose message names the file and the offending key."""
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert isinstance(err, GaitlibError)
    assert err.path == path and err.key == key, str(err)
    assert str(path) in str(err) and f"[{key}]" in str(err)


def test_unreadable_scenario_files_are_refused(tmp_path):
    """Missing file and broken TOML name the file."""
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "missing.toml")
    path = _write(tmp_path, "name = [")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)


def test_profile_passes_through_its_knots_with_zero_rate_there():
    """Values at the knots are the knots; rate and acceleration vanish there."""
    p = Profile(((0.0, 0.0), (2.0, 1.5), (5.0, -0.5), (6.0, -0.5)))
    for t, v in p.knots:
        assert p.value(t) == pytest.approx(v)
        assert p.rate(t) == pytest.approx(0.0, abs=1e-12)
    assert p.value(-1.0) == 0.0 and p.value(99.0) == -0.5


def test_profile_rate_and_acceleration_match_finite_differences_and_their_bounds():
    """Analytic derivatives equal central differences; peaks equal 15/8 Δ/T and 10/√3 Δ/T²."""
    p = Profile(((0.0, 0.0), (4.0, 20.0), (9.0, 5.0)))
    t = np.linspace(0.01, 8.99, 2001)
    h = 1e-5
    fd_rate = [(p.value(x + h) - p.value(x - h)) / (2 * h) for x in t]
    fd_acc = [(p.rate(x + h) - p.rate(x - h)) / (2 * h) for x in t]
    assert np.allclose([p.rate(x) for x in t], fd_rate, atol=1e-5)
    assert np.allclose([p.acceleration(x) for x in t], fd_acc, atol=1e-4)
    assert max(abs(p.rate(x)) for x in t) == pytest.approx(PEAK_RATE_FACTOR * 20 / 4, rel=1e-3)
    assert max(abs(p.acceleration(x)) for x in t) == pytest.approx(p.peak_acceleration(), rel=1e-3)
    assert p.peak_acceleration() == pytest.approx(PEAK_ACCEL_FACTOR * 20 / 16)


def test_profile_is_a_c1_hermite_curve_through_its_knots():
    """Independent reference: scipy's cubic Hermite spline with zero knot slopes has the same
    knot values and rates (the quintic differs between knots, not at them)."""
    p = Profile(((0.0, 1.0), (3.0, 2.0), (4.0, 0.0)))
    ref = CubicHermiteSpline([0.0, 3.0, 4.0], [1.0, 2.0, 0.0], [0.0, 0.0, 0.0])
    for t in (0.0, 3.0, 4.0):
        assert p.value(t) == pytest.approx(float(ref(t)))
        assert p.rate(t) == pytest.approx(float(ref(t, 1)), abs=1e-12)
    # Symmetry of the smoothstep: the midpoint of a segment is the mean of its knots.
    assert p.value(1.5) == pytest.approx(1.5)


def test_the_world_starts_the_robot_turned_and_with_the_scenario_sole_friction():
    """start_heading_deg turns the pelvis about the vertical, start_y_m moves it, and
    sole_friction reaches the compiled foot geoms (the surfaces keep their own)."""
    from gaitlib.sim.model import load_mujoco_model
    from gaitlib.sim.world import World

    text = MINIMAL.replace("schema_version = 1", "schema_version = 1.1").replace(
        "start_x_m = 0.0\n",
        "start_x_m = 0.0\nstart_y_m = 0.1\nstart_heading_deg = 30.0\nsole_friction = 0.6\n",
        1,
    )
    import tomllib

    from gaitlib.sim.scenario import scenario_from_dict

    cassie = load_mujoco_model()
    world = World(cassie, scenario_from_dict(tomllib.loads(text)))
    world.place_robot(cassie.standing_qpos)
    m, d = world.model, world.data

    def yaw_deg(q):
        w, x, y, z = q
        return math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))

    turned = yaw_deg(d.qpos[3:7]) - yaw_deg(cassie.standing_qpos[3:7])
    assert turned == pytest.approx(30.0, abs=1e-6)
    assert d.qpos[1] == pytest.approx(0.1)
    feet = {m.body(f"{side}-foot").id for side in ("left", "right")}
    soles = [g for g in range(m.ngeom) if m.geom_bodyid[g] in feet and m.geom_contype[g]]
    assert soles and all(m.geom_friction[g, 0] == pytest.approx(0.6) for g in soles)
    assert m.geom_friction[m.geom("ground-surface").id, 0] == pytest.approx(1.0)


def test_the_gantry_tugs_the_standing_robot_backwards(tmp_path):
    """A 60 N tug from the start: the standing robot's pelvis moves towards -x (0.6 s run);
    without it, it does not."""
    import tomllib

    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import scenario_from_dict

    base = MINIMAL.replace("schema_version = 1", "schema_version = 1.1").replace(
        "duration_s = 2.0", "duration_s = 0.6"
    )
    tugged = base + "\n[gantry]\nfree_until_x_m = -1.0\nfull_at_x_m = -0.5\nmax_force_N = 60\n"
    moved = {}
    for label, text in (("still", base), ("tugged", tugged)):
        metrics = run_scenario(
            scenario_from_dict(tomllib.loads(text)), "standing", tmp_path / label, plots=False
        )
        moved[label] = metrics["distance_rel_surface_m"]["ground"]
    assert moved["tugged"] < -0.05 and abs(moved["still"]) < 0.01, moved
