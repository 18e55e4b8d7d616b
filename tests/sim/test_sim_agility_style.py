"""Agility-style MJCF files load and simulate: gaitlib's model written as Menagerie writes it
(freejoint, ``home`` keyframe), as cassie-mujoco-sim writes it (slides + ball pelvis, degrees,
no keyframe, PGS), and with its meshes missing; the simulator speaks Agility's conventions."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

from gaitlib.control.walking import WalkingController
from gaitlib.robot.conventions import PelvisJoint, agility_conventions
from gaitlib.sim.agility_style import write_agility_style_mjcf
from gaitlib.sim.model import MissingMeshWarning, load_mujoco_model
from gaitlib.sim.pose import connect_errors
from gaitlib.sim.robot_io import RobotIO
from gaitlib.sim.runner import run_scenario
from gaitlib.sim.scenario import SensorNoise, load_scenario, scenario_from_dict
from gaitlib.sim.world import World

SOLES = tuple(f"{s}-{p}" for s in ("left", "right") for p in ("toe", "heel"))


@pytest.fixture(scope="module")
def gaitlib_model():
    return load_mujoco_model()


@pytest.fixture(scope="module")
def menagerie_style(tmp_path_factory):
    return load_mujoco_model(write_agility_style_mjcf(tmp_path_factory.mktemp("menagerie")))


@pytest.fixture(scope="module")
def osu_style(tmp_path_factory):
    path = write_agility_style_mjcf(
        tmp_path_factory.mktemp("osu"), pelvis=PelvisJoint.SLIDES_BALL, keyframe=False
    )
    return load_mujoco_model(path)


def _sites(cassie, qpos) -> np.ndarray:
    m = cassie.model
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    return np.array([d.site_xpos[m.site(s).id] for s in SOLES]), connect_errors(m, d)


def test_a_freejoint_file_with_a_home_keyframe_stands_in_its_keyframe(
    menagerie_style, gaitlib_model
):
    """Menagerie's form: the ``home`` keyframe is the standing pose; soles where gaitlib's are."""
    assert menagerie_style.pelvis is PelvisJoint.FREE
    key = menagerie_style.model.key("home").qpos
    assert np.abs(menagerie_style.standing_qpos - key).max() < 1e-9
    ours, _ = _sites(gaitlib_model, gaitlib_model.standing_qpos)
    theirs, errors = _sites(menagerie_style, menagerie_style.standing_qpos)
    assert np.abs(ours - theirs).max() < 1e-9 and errors.max() < 1e-6


def test_a_slides_ball_degree_file_without_keyframe_gets_a_standing_pose(osu_style, gaitlib_model):
    """cassie-mujoco-sim's form: no keyframe, so the closed chains are solved with all four sole
    points on the ground; the result is gaitlib's standing pose, in its coordinates."""
    m = osu_style.model
    assert osu_style.pelvis is PelvisJoint.SLIDES_BALL and m.nkey == 0
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_PGS
    soles, errors = _sites(osu_style, osu_style.standing_qpos)
    assert np.abs(soles[:, 2]).max() < 1e-6 and errors.max() < 1e-6
    ours, _ = _sites(gaitlib_model, gaitlib_model.standing_qpos)
    assert np.abs(ours - soles).max() < 1e-6
    knee = osu_style.standing_qpos[m.joint("left-knee").qposadr[0]]
    design_knee = gaitlib_model.standing_qpos[gaitlib_model.model.joint("left-knee").qposadr[0]]
    assert knee == pytest.approx(agility_conventions().joint("left-knee").to_robot(design_knee))


def test_a_file_whose_meshes_are_missing_loads_without_them_with_one_warning(tmp_path):
    path = write_agility_style_mjcf(tmp_path, meshes=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cassie = load_mujoco_model(path)
    ours = [w for w in caught if issubclass(w.category, MissingMeshWarning)]
    assert len(ours) == 1 and len(str(ours[0].message).splitlines()) == 1
    assert not (cassie.model.geom_type == mujoco.mjtGeom.mjGEOM_MESH).any()
    assert cassie.model.nmesh == 0


def test_every_recipe_scenario_builds_on_the_slides_ball_degree_model(osu_style, scenario_dir):
    """Ground, treadmills, walkways, incline profiles and model scales all build; the joints
    the world adds stay unlimited despite the file's ``<joint limited="true"/>``."""
    files = sorted(scenario_dir.glob("*.toml"))
    assert len(files) > 10
    for path in files:
        world = World(osu_style, load_scenario(path))
        m = world.model
        for j in range(m.njnt):
            if m.body_rootid[m.jnt_bodyid[j]] != world.pelvis:
                assert not m.jnt_limited[j], f"{path.name}: joint {j} limited"
        world.place_robot(osu_style.standing_qpos)


def test_a_treadmill_world_on_a_degree_model_tilts_and_its_surface_collides(osu_style):
    """A tilting treadmill on the degree-angle model: its hinge follows the profile in radians
    and its belt collides with the feet (contype/conaffinity not taken from the file)."""
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "tilt",
            "duration_s": 4.0,
            "surfaces": [
                {
                    "name": "belt",
                    "kind": "treadmill",
                    "start_x_m": -1.0,
                    "length_m": 3.0,
                    "incline_profile": [[0, 0], [1, 0], [3, 2], [4, 2]],
                }
            ],
        }
    )
    world = World(osu_style, scenario)
    m, d = world.model, world.data
    surface = m.geom("belt-surface")
    assert surface.contype[0] and surface.conaffinity[0] and surface.condim[0] == 3
    world.place_robot(osu_style.standing_qpos)
    world.drive(4.0)
    assert d.qpos[m.joint("belt-incline").qposadr[0]] == pytest.approx(np.radians(2.0))


def test_the_simulator_reports_one_pose_alike_on_gaitlibs_and_an_agility_style_model(
    gaitlib_model, menagerie_style
):
    """Standing, both models report the same RobotState (Agility's readings, e.g. the knee
    near −1.2 rad); motor positions are gear × joint angle."""
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "still",
            "duration_s": 1.0,
            "surfaces": [{"name": "g", "kind": "ground", "start_x_m": -1.0, "length_m": 2.0}],
        }
    )
    states = []
    for cassie in (gaitlib_model, menagerie_style):
        world = World(cassie, scenario)
        world.place_robot(cassie.standing_qpos)
        states.append(RobotIO(world, cassie, SensorNoise(), np.random.default_rng(0)).read())
    ours, theirs = states
    assert set(ours.joint_position_rad) == set(theirs.joint_position_rad)
    for name, value in ours.joint_position_rad.items():
        assert value == pytest.approx(theirs.joint_position_rad[name], abs=1e-9), name
    assert ours.joint_position_rad["left-knee"] == pytest.approx(-1.2, abs=0.1)
    for motor in agility_conventions().motors:
        assert ours.motor_position_rad[motor.name] == pytest.approx(
            motor.gear * ours.joint_position_rad[motor.joint]
        )


def test_agility_torques_push_both_models_the_same_way(gaitlib_model, menagerie_style):
    """The same Agility motor torques give the same joint torques on both models (the left hip
    yaw included, whose axis gaitlib's model has the other way round)."""
    torques = {m.name: 0.1 * (k + 1) for k, m in enumerate(agility_conventions().motors)}
    forces = []
    for cassie in (gaitlib_model, menagerie_style):
        scenario = scenario_from_dict(
            {
                "schema_version": 1,
                "name": "push",
                "duration_s": 1.0,
                "surfaces": [{"name": "g", "kind": "ground", "start_x_m": -1.0, "length_m": 2.0}],
            }
        )
        world = World(cassie, scenario)
        world.place_robot(cassie.standing_qpos)
        io = RobotIO(world, cassie, SensorNoise(), np.random.default_rng(0))
        io.apply(torques)
        m, d = world.model, world.data
        mujoco.mj_forward(m, d)
        conventions = cassie.conventions
        forces.append(
            {
                name: conventions.joint(name).sign * d.qfrc_actuator[m.joint(name).dofadr[0]]
                for name in ("left-hip-yaw", "right-hip-yaw", "left-knee", "left-hip-roll")
            }
        )
    assert forces[0] == pytest.approx(forces[1], abs=1e-12)


def test_ci_walk_on_the_agility_convention_model(menagerie_style, walking_library_path, tmp_path):
    """CI walk: 3 s at 0.5 m/s on flat ground, walking controller, on gaitlib's model written
    in Agility's conventions: it does not fall and covers at least 0.8 m."""
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "ci-walk-agility",
            "duration_s": 3.0,
            "robot": {"speed_profile": [[0, 0.5]]},
            "surfaces": [{"name": "g", "kind": "ground", "start_x_m": -2.0, "length_m": 20.0}],
        }
    )
    controller = WalkingController(walking_library_path)
    metrics = run_scenario(scenario, controller, tmp_path, cassie=menagerie_style, plots=False)
    assert not metrics["fell"], metrics["fall_reason"]
    assert metrics["distance_rel_surface_m"]["g"] > 0.8
