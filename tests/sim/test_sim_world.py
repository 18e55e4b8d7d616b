"""The scenario world in MuJoCo: surfaces where the scenario says, belts that carry by friction,
treadmills that tilt along their incline profile with bounded angular acceleration."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from gaitlib.sim.model import load_mujoco_model
from gaitlib.sim.names import SPRING_JOINTS
from gaitlib.sim.profile import PEAK_ACCEL_FACTOR
from gaitlib.sim.scenario import MAX_INCLINE_ACCEL_DEGPS2, scenario_from_dict
from gaitlib.sim.world import FLOOR_GEOM, World


@pytest.fixture(scope="module")
def cassie():
    return load_mujoco_model()


def _scenario_dict(*belts: dict, duration_s: float = 4.0) -> dict:
    ground = {"name": "ground", "kind": "ground", "start_x_m": -1.0, "length_m": 2.0}
    return {
        "schema_version": 1,
        "name": "world",
        "duration_s": duration_s,
        "surfaces": [ground, *belts],
    }


def _scenario(*belts: dict, duration_s: float = 4.0):
    return scenario_from_dict(_scenario_dict(*belts, duration_s=duration_s))


def _box(x: float):
    def add(spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name="box", pos=[x, 0.0, 0.06])
        body.add_freejoint()
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.1, 0.1, 0.05],
            mass=5.0,
            contype=2,
            conaffinity=1,
        )

    return add


def _run_box(cassie, scenario, x: float, until_s: float) -> tuple[World, list[tuple[float, float]]]:
    world = World(cassie, scenario, _box(x))
    world.place_robot(cassie.standing_qpos)
    m, d = world.model, world.data
    dof = m.jnt_dofadr[m.body_jntadr[m.body("box").id]]
    speeds = []
    while d.time < until_s:
        world.drive(d.time)
        mujoco.mj_step(m, d)
        speeds.append((d.time, float(d.qvel[dof])))
    return world, speeds


@pytest.mark.parametrize(("kind", "sign"), [("treadmill", -1.0), ("walkway", 1.0)])
def test_a_box_on_a_moving_belt_is_carried_at_the_belt_speed(cassie, kind, sign):
    """A 5 kg box resting on a belt that ramps to 1.2 m/s moves with it within 2 % (friction,
    not teleporting): backwards on a treadmill, forwards on a walkway."""
    belt = {
        "name": "belt",
        "kind": kind,
        "start_x_m": 1.5,
        "length_m": 8.0,
        "speed_profile": [[0, 0], [0.3, 0], [1.3, 1.2], [3, 1.2]],
    }
    start = 5.5 if kind == "treadmill" else 2.5
    _, speeds = _run_box(cassie, _scenario(belt), start, 2.5)
    settled = [v for t, v in speeds if t > 1.8]
    assert np.mean(settled) == pytest.approx(sign * 1.2, rel=0.02)
    # At rest before the belt starts, once landed: the box drops 1 cm onto the belt at ~0.05 s
    # and (elliptic cones) the landing leaves it 7 mm/s for a few ms, gone by 0.1 s.
    early = [v for t, v in speeds if 0.15 < t < 0.3]
    assert max(abs(v) for v in early) < 1e-3


def test_surfaces_are_where_the_scenario_says(cassie):
    """Rays cast down onto the built world hit the heights the scenario computes: a step up,
    a ramp, a gap with nothing but the floor below."""
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "course",
            "duration_s": 1.0,
            "surfaces": [
                {"name": "a", "kind": "ground", "start_x_m": -1.0, "length_m": 2.0},
                {
                    "name": "b",
                    "kind": "ground",
                    "start_x_m": 1.0,
                    "length_m": 1.0,
                    "height_m": 0.05,
                },
                {
                    "name": "c",
                    "kind": "ground",
                    "start_x_m": 2.2,
                    "length_m": 2.0,
                    "incline_deg": 6.0,
                },
            ],
        }
    )
    world = World(cassie, scenario)
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    group = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # ground geoms only
    geom = np.zeros(1, dtype=np.int32)
    for x in (0.5, 1.5, 2.5, 3.5):
        start = np.array([x, 0.5, 2.0])  # beside the robot
        distance = mujoco.mj_ray(m, d, start, np.array([0, 0, -1.0]), group, 1, -1, geom)
        surface = scenario.surface_at(x, 0.0)
        assert 2.0 - distance == pytest.approx(surface.height_at(x, 0.0), abs=1e-9)
    gap = mujoco.mj_ray(m, d, np.array([2.1, 0.5, 2.0]), np.array([0, 0, -1.0]), group, 1, -1, geom)
    assert m.geom(int(geom[0])).name == FLOOR_GEOM and 2.0 - gap < -0.5


def test_treadmill_follows_its_incline_profile_with_bounded_angular_acceleration(cassie):
    """The belt's box tilts as the profile says (read back from its world orientation) and its
    angular acceleration stays within the profile's analytic peak and the scenario bound."""
    belt = {
        "name": "tm",
        "kind": "treadmill",
        "start_x_m": 1.5,
        "length_m": 4.0,
        "pivot": "center",
        "incline_profile": [[0, 0], [0.5, 0], [3.0, 3.0], [3.5, 3.0]],
    }
    scenario = _scenario(belt, duration_s=3.5)
    world = World(cassie, scenario)
    world.place_robot(cassie.standing_qpos)
    m, d = world.model, world.data
    geom = m.geom("tm-surface").id
    profile = scenario.surfaces[1].incline_profile_deg
    times, angles = [], []
    while d.time < 3.5:
        world.drive(d.time)
        mujoco.mj_step(m, d)
        mujoco.mj_kinematics(m, d)
        R = d.geom_xmat[geom].reshape(3, 3)
        angles.append(math.atan2(R[2, 0], R[0, 0]))  # rotation of the box's x axis up from +x
        times.append(d.time)
    times, angles = np.array(times), np.array(angles)
    expected = np.radians([profile.value(t) for t in times])
    assert np.abs(angles - expected).max() < 1e-7  # within a step the rate is held: O(dt²)
    dt = m.opt.timestep
    acceleration = np.diff(angles, 2) / dt**2
    bound = math.radians(PEAK_ACCEL_FACTOR * 3.0 / 2.5**2)
    assert np.abs(acceleration).max() <= 1.01 * bound
    assert bound <= math.radians(MAX_INCLINE_ACCEL_DEGPS2)
    assert math.degrees(angles[-1]) == pytest.approx(3.0, abs=1e-6)


def test_moving_surfaces_keep_their_place_while_their_surface_moves(cassie):
    """The endless-belt slide is re-centred every step: after 2 s at 1 m/s the box geometry is
    within one step's travel of where it started, yet its surface velocity is the belt speed."""
    belt = {
        "name": "belt",
        "kind": "walkway",
        "start_x_m": 1.5,
        "length_m": 3.0,
        "speed_profile": [[0, 1.0]],
    }
    world = World(cassie, _scenario(belt, duration_s=2.0))
    m, d = world.model, world.data
    geom = m.geom("belt-surface").id
    mujoco.mj_forward(m, d)
    x0 = d.geom_xpos[geom][0]
    while d.time < 2.0:
        world.drive(d.time)
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    assert abs(d.geom_xpos[geom][0] - x0) <= 1.0 * m.opt.timestep + 1e-12
    slide = m.joint("belt-belt").dofadr[0]
    assert d.qvel[slide] == pytest.approx(1.0, rel=1e-4)


def _robot_bodies(world: World) -> np.ndarray:
    m = world.model
    return np.flatnonzero(m.body_rootid == world.pelvis)


def test_mass_scale_scales_every_robot_body_and_the_total_robot_mass_exactly(cassie):
    """[model] mass_scale = 1.1: each robot body's mass and principal inertia are 1.1 times the
    nominal world's, centre of mass and axes unchanged; the compiled robot subtree mass and the
    gravity force MuJoCo computes on the free joint are 1.1 × 32.94 kg; the surfaces keep their
    masses."""
    belt = {"name": "tm", "kind": "treadmill", "start_x_m": 1.5, "length_m": 2.0}
    nominal = World(cassie, _scenario(belt))
    scaled = World(
        cassie,
        scenario_from_dict(
            {**_scenario_dict(belt), "model": {"mass_scale": 1.1}},
        ),
    )
    m0, m1 = nominal.model, scaled.model
    robot = _robot_bodies(nominal)
    assert np.array_equal(robot, _robot_bodies(scaled)) and len(robot) == cassie.model.nbody - 1
    total = cassie.model.body_subtreemass[cassie.model.body("cassie-pelvis").id]
    assert m0.body_subtreemass[nominal.pelvis] == pytest.approx(total, rel=1e-12)
    assert m1.body_subtreemass[scaled.pelvis] == pytest.approx(1.1 * total, rel=1e-12)
    assert m1.body_mass[robot].sum() == pytest.approx(1.1 * m0.body_mass[robot].sum(), rel=1e-12)
    np.testing.assert_allclose(m1.body_mass[robot], 1.1 * m0.body_mass[robot], rtol=1e-12)
    np.testing.assert_allclose(m1.body_inertia[robot], 1.1 * m0.body_inertia[robot], rtol=1e-9)
    np.testing.assert_allclose(m1.body_ipos[robot], m0.body_ipos[robot], atol=1e-12)
    others = np.setdiff1d(np.arange(m0.nbody), robot)
    assert np.array_equal(m1.body_mass[others], m0.body_mass[others])
    assert np.array_equal(m1.dof_armature, m0.dof_armature)  # rotors are not body inertia
    # Dynamics see it: at rest the free joint's vertical bias force is the robot's weight.
    for world, mass in ((nominal, total), (scaled, 1.1 * total)):
        world.place_robot(cassie.standing_qpos)
        g = -world.model.opt.gravity[2]
        assert world.data.qfrc_bias[2] == pytest.approx(mass * g, rel=1e-9)


def test_spring_stiffness_scale_scales_the_knee_and_heel_springs_and_nothing_else(cassie):
    """[model] spring_stiffness_scale = 0.9: the shin (1500 N·m/rad) and heel-spring
    (1250 N·m/rad) joints of both legs are at 0.9 times that in the compiled arrays; every other
    joint's stiffness, every damping and spring rest position and the masses are unchanged."""
    nominal = World(cassie, _scenario())
    scaled = World(
        cassie, scenario_from_dict({**_scenario_dict(), "model": {"spring_stiffness_scale": 0.9}})
    )
    m0, m1 = nominal.model, scaled.model
    springs = [m0.joint(name).id for name in SPRING_JOINTS]
    assert sorted(m0.jnt_stiffness[springs]) == [1250.0, 1250.0, 1500.0, 1500.0]
    np.testing.assert_allclose(m1.jnt_stiffness[springs], 0.9 * m0.jnt_stiffness[springs])
    rest = np.setdiff1d(np.arange(m0.njnt), springs)
    assert np.array_equal(m1.jnt_stiffness[rest], m0.jnt_stiffness[rest])
    assert np.all(m0.jnt_stiffness[rest] == 0.0)  # the springs are the only stiff joints
    assert np.array_equal(m1.dof_damping, m0.dof_damping)
    assert np.array_equal(m1.qpos_spring, m0.qpos_spring)
    assert np.array_equal(m1.body_mass, m0.body_mass)
