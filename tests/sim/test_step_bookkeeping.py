"""The runner's per-step bookkeeping, written for speed, against straightforward references.

The contact scan of :class:`~gaitlib.sim.recording.CriteriaRecorder` (per-geom look-up lists,
surfaces as bits), :class:`~gaitlib.sim.world.SurfaceProbe` (fixed surfaces precomputed) and
:class:`~gaitlib.sim.robot_io.RobotIO` (one gather per step, the torques applied as one
vector) must give exactly what the plain code gives: the same contacts, touchdowns and
surface labels on short runs, the same heights and speeds under the robot, the same states
(noise included) and the same ``ctrl``.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import ClassVar

import mujoco
import numpy as np
import pytest

from gaitlib.control.interface import NamedValues
from gaitlib.sim import runner
from gaitlib.sim.model import load_mujoco_model
from gaitlib.sim.names import SIDES
from gaitlib.sim.recording import MIN_FLIGHT_S, CriteriaRecorder
from gaitlib.sim.robot_io import RobotIO
from gaitlib.sim.scenario import load_scenario, scenario_from_dict
from gaitlib.sim.standing import StandingController
from gaitlib.sim.world import SurfaceProbe, World

HERE = Path(__file__).resolve().parent
RECIPES = HERE.parents[1] / "recipes" / "scenarios"


@pytest.fixture(scope="module")
def cassie():
    return load_mujoco_model()


class _ReferenceScan:
    """The contact scan as first written: one MjContact at a time, sets of surface names."""

    def __init__(self, recorder: CriteriaRecorder) -> None:
        m = recorder._model
        self.r = recorder
        self.geom_body, self.root = m.geom_bodyid, m.body_rootid
        self.label = dict.fromkeys(SIDES)
        self.touched = {side: {} for side in SIDES}  # surface → when the foot last touched it
        self.flight_since = dict.fromkeys(SIDES, None)
        self.seen: set[str] = set()
        self.touchdowns, self.foot_contacts, self.body_contacts = [], [], []

    def contacts(self, d, t):
        r = self.r
        on = {side: set() for side in SIDES}
        bad = None
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            surface = r._geom_surface.get(g1)
            other = g2
            if surface is None:
                surface, other = r._geom_surface.get(g2), g1
                if surface is None:
                    continue
            body = int(self.geom_body[other])
            if self.root[body] != r._pelvis:
                continue
            side = r._foot.get(body)
            if side is not None:
                on[side].add(surface)
            else:
                name = mujoco.mj_id2name(r._model, mujoco.mjtObj.mjOBJ_BODY, body)
                bad = bad or name
                if name not in self.seen:
                    self.seen.add(name)
                    self.body_contacts.append((t, name))
        feet = {}
        for side in SIDES:
            surfaces = on[side]
            feet[side] = bool(surfaces)
            # Only a surface the foot starts touching, after MIN_FLIGHT_S off it.
            last = self.touched[side]
            started = {x for x in surfaces if t - last.get(x, -math.inf) >= MIN_FLIGHT_S}
            last.update(dict.fromkeys(surfaces, t))
            if started:
                off_course = sorted(s for s in started if s not in r._rank)
                label = off_course[0] if off_course else max(started, key=r._rank.get)
                if label != self.label[side]:
                    self.label[side] = label
                    self.foot_contacts.append((t, side, label))
            if surfaces:
                since = self.flight_since[side]
                if since is not None and t - since >= MIN_FLIGHT_S:
                    self.touchdowns.append((t, side))
                self.flight_since[side] = None
            elif self.flight_since[side] is None:
                self.flight_since[side] = t
        return feet, bad


class _Checked(CriteriaRecorder):
    """The recorder, its scan compared with the reference's at every step."""

    made: ClassVar[list[_Checked]] = []

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.reference = _ReferenceScan(self)
        self.steps = 0
        _Checked.made.append(self)

    def contacts(self, d, t):
        got = super().contacts(d, t)
        assert got == self.reference.contacts(d, t), f"t = {t}"
        self.steps += 1
        return got


class _Limp:
    def reset(self, state) -> None:
        pass

    def step(self, state, t):
        return {}


def _run_checked(monkeypatch, tmp_path, scenario, controller, cassie):
    _Checked.made.clear()
    monkeypatch.setattr(runner, "CriteriaRecorder", _Checked)
    metrics = runner.run_scenario(scenario, controller, tmp_path, cassie=cassie, plots=False)
    (recorder,) = _Checked.made
    ref = recorder.reference
    assert recorder.steps > 100
    assert recorder.touchdowns == ref.touchdowns
    assert recorder.foot_contacts == ref.foot_contacts
    assert recorder.body_contacts == ref.body_contacts
    return metrics, recorder


def test_contact_scan_on_two_moving_surfaces(monkeypatch, tmp_path, cassie):
    """Standing, carried off a belt onto the surface behind it: labels change."""
    scenario = load_scenario(HERE / "data" / "carried_off.toml")
    _, recorder = _run_checked(monkeypatch, tmp_path, scenario, StandingController(cassie), cassie)
    assert {label for _, _, label in recorder.foot_contacts} >= {"treadmill", "behind"}


def test_contact_scan_of_a_fall(monkeypatch, tmp_path, cassie):
    """A limp robot: other bodies than the feet touch the ground."""
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "flat",
            "duration_s": 3.0,
            "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -2.0, "length_m": 4}],
        }
    )
    metrics, _ = _run_checked(monkeypatch, tmp_path, scenario, _Limp(), cassie)
    assert metrics["fell"]


def test_contact_scan_of_a_walk(monkeypatch, tmp_path, cassie, walking_library_path):
    """The walking controller's launch and first steps: touchdowns."""
    from gaitlib.control.walking import WalkingController

    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "flat",
            "duration_s": 1.6,
            "robot": {"speed_profile": [[0, 0.5]]},
            "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -5.0, "length_m": 40}],
        }
    )
    controller = WalkingController(walking_library_path)
    _, recorder = _run_checked(monkeypatch, tmp_path, scenario, controller, cassie)
    assert recorder.touchdowns


@pytest.mark.parametrize(
    "name",
    [
        "steps_and_gaps.toml",
        "walkway_0.8mps.toml",
        "treadmill_incline_0_20_0deg_0.9mps.toml",
        "ground_to_treadmill_8deg_2.0mps.toml",
    ],
)
def test_surface_probe_gives_what_the_world_gives(cassie, name):
    scenario = load_scenario(RECIPES / name)
    world = World(cassie, scenario)
    probe = SurfaceProbe(world)
    lows, highs = zip(*(s.extent_x(0.0) for s in scenario.surfaces), strict=True)
    for t in np.linspace(0.0, scenario.duration_s, 37):
        for x in np.linspace(min(lows) - 1.0, max(highs) + 1.0, 301):
            height, surface = world.surface_height_under(float(x), float(t))
            expected = (height, surface, surface.incline_rad(t), surface.velocity_along(t))
            assert probe.at(float(x), float(t)) == expected, (x, t)


def _reference_read(io: RobotIO, d, noise, rng):
    """RobotIO.read spelled out joint by joint (dicts by name)."""
    port = io.port
    q_model = np.array([d.qpos[a] for a in port.qadr])
    v_model = np.array([d.qvel[a] for a in port.dadr])
    p, quat = d.qpos[0:3].copy(), d.qpos[3:7].copy()
    lin, omega = d.qvel[0:3].copy(), d.qvel[3:6].copy()
    q_model = q_model + rng.normal(0, noise.joint_position_rad, len(q_model))
    v_model = v_model + rng.normal(0, noise.joint_velocity_radps, len(v_model))
    p += rng.normal(0, noise.pelvis_position_m, 3)
    mujoco.mju_quatIntegrate(quat, rng.normal(0, noise.pelvis_orientation_rad, 3), 1.0)
    lin += rng.normal(0, noise.pelvis_linear_velocity_mps, 3)
    omega += rng.normal(0, noise.pelvis_angular_velocity_radps, 3)
    names, motors = port.joint_names, list(zip(port.robot.motors, port.motor_joint, strict=True))
    q = {n: s * a + o for n, s, a, o in zip(names, port.sign, q_model, port.offset, strict=True)}
    v = {n: s * a for n, s, a in zip(names, port.sign, v_model, strict=True)}
    motor_q = {m.name: m.gear * q[names[j]] for m, j in motors}
    motor_v = {m.name: m.gear * v[names[j]] for m, j in motors}
    return q, v, p, quat, lin, omega, motor_q, motor_v


def test_robot_io_reads_and_applies_like_the_reference(cassie):
    noise = {
        "joint_position_rad": 1e-3,
        "joint_velocity_radps": 1e-2,
        "pelvis_position_m": 1e-3,
        "pelvis_orientation_rad": 1e-3,
        "pelvis_linear_velocity_mps": 1e-2,
        "pelvis_angular_velocity_radps": 1e-2,
    }
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "flat",
            "duration_s": 1.0,
            "noise": noise,
            "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -2.0, "length_m": 4}],
        }
    )
    world = World(cassie, scenario)
    world.place_robot(cassie.standing_qpos)
    d = world.data
    d.qvel[:] = np.random.default_rng(3).normal(0, 0.1, len(d.qvel))
    io = RobotIO(world, cassie, scenario.noise, np.random.default_rng(7))
    state = io.read()
    q, v, p, quat, lin, omega, motor_q, motor_v = _reference_read(
        io, d, scenario.noise, np.random.default_rng(7)
    )
    assert isinstance(state.joint_position_rad, NamedValues)
    assert dict(state.joint_position_rad) == q and dict(state.joint_velocity_radps) == v
    assert dict(state.motor_position_rad) == motor_q
    assert dict(state.motor_velocity_radps) == motor_v
    for got, expected in zip(
        (
            state.pelvis_position_in_world_m,
            state.pelvis_quaternion_in_world,
            state.pelvis_linear_velocity_in_world_mps,
            state.pelvis_angular_velocity_in_pelvis_radps,
        ),
        (p, quat, lin, omega),
        strict=True,
    ):
        np.testing.assert_array_equal(got, expected)

    names = io.port.motor_names
    torques = np.random.default_rng(5).normal(0, 200.0, len(names))  # some beyond the limits
    io.apply(dict(zip(names, torques.tolist(), strict=True)))
    by_name = d.ctrl.copy()
    io.apply(NamedValues(tuple(names), torques))
    np.testing.assert_array_equal(d.ctrl, by_name)
    torques[3] = math.nan
    with pytest.raises(runner.SimulationError, match="non-finite"):
        io.apply(NamedValues(tuple(names), torques))


def test_named_values_behave_as_a_read_only_mapping():
    values = NamedValues(("a", "b", "c"), np.array([1.0, -2.0, 3.5]))
    assert dict(values) == {"a": 1.0, "b": -2.0, "c": 3.5} == values
    assert list(values.values()) == [1.0, -2.0, 3.5] and list(values.items())[1] == ("b", -2.0)
    assert values.get("d", 0.0) == 0.0 and "c" in values and "d" not in values
    assert len(values) == 3 and isinstance(values["a"], float)
    with pytest.raises(KeyError):
        values["d"]
    np.testing.assert_array_equal(values.take(values.positions(("c", "a"))), [3.5, 1.0])
    with pytest.raises(TypeError):
        values["a"] = 2.0  # type: ignore[index]


def _course_recorder(cassie) -> tuple[CriteriaRecorder, dict[str, int]]:
    """A recorder on ground → treadmill, and the geom ids of the right sole and the surfaces."""
    scenario = load_scenario(RECIPES / "paper" / "ground_to_treadmill_4deg_2.0mps.toml")
    world = World(cassie, scenario)
    m = world.model
    recorder = CriteriaRecorder(world, scenario, [], np.zeros(0))
    names = ("right-sole", "ground-surface", "treadmill-surface")
    geoms = {name: m.geom(name).id for name in names}
    return recorder, geoms


def _scan(recorder: CriteriaRecorder, steps: list[list[tuple[int, int]]]) -> list[tuple]:
    """Feed one contact list (geom pairs) per 0.5 ms step; the foot contacts recorded."""
    for k, pairs in enumerate(steps):
        contact = SimpleNamespace(geom=np.array(pairs, dtype=int).reshape(-1, 2))
        recorder.contacts(SimpleNamespace(ncon=len(pairs), contact=contact), 5e-4 * k)
    return [(side, label) for _, side, label in recorder.foot_contacts]


def test_a_foot_that_only_stops_touching_one_of_two_surfaces_has_not_stepped_back(cassie):
    """A foot put down across the end of the ground with its toe on the belt's edge touches
    both; when the toe leaves the belt it starts touching nothing new, so no contact with the
    ground is recorded (criterion on_surface: it never stepped back), nor when a sole across
    the edge chatters back onto the ground within MIN_FLIGHT_S. A foot on the belt that is
    carried back until it touches the ground does start touching it, and that is recorded."""
    recorder, g = _course_recorder(cassie)
    sole, ground, belt = g["right-sole"], g["ground-surface"], g["treadmill-surface"]
    straddle = [[(sole, ground)], [(sole, ground), (sole, belt)], [(sole, ground)]]
    assert _scan(recorder, straddle) == [("right", "ground"), ("right", "treadmill")]
    recorder, _ = _course_recorder(cassie)
    chatter = [[(sole, ground), (sole, belt)], [(sole, belt)], [(sole, ground), (sole, belt)]]
    assert _scan(recorder, chatter) == [("right", "treadmill")]  # ground again within 1 ms
    recorder, _ = _course_recorder(cassie)
    carried = [[(belt, sole)], [(belt, sole), (ground, sole)], [(ground, sole)]]
    assert _scan(recorder, carried) == [("right", "treadmill"), ("right", "ground")]
