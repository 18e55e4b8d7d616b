"""Agility's conventions as data: derived by matching body frames, round trips, forward
kinematics of gaitlib's model written in Agility's conventions."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from gaitlib.control.state_map import StateMap
from gaitlib.errors import ConfigError, ModelError
from gaitlib.robot.conventions import (
    AGILITY_CONVENTIONS_FILE,
    BallConvention,
    JointConvention,
    PelvisJoint,
    RobotConventions,
    agility_conventions,
)
from gaitlib.robot.derive import derive_conventions
from gaitlib.sim.agility_style import write_agility_style_mjcf
from gaitlib.sim.model import design_kinematics, load_mujoco_model

# Points compared by the forward-kinematics checks: sole points and both ends of each rod cut.
POINTS = tuple(
    f"{side}-{p}"
    for side in ("left", "right")
    for p in (
        "toe",
        "heel",
        "achilles-rod-end",
        "heel-spring-end",
        "plantar-rod-end",
        "foot-plantar",
    )
)
N_POSES = 120


@pytest.fixture(scope="module")
def agility():
    return agility_conventions()


@pytest.fixture(scope="module")
def agility_style(tmp_path_factory):
    return load_mujoco_model(write_agility_style_mjcf(tmp_path_factory.mktemp("agility")))


def test_stored_agility_conventions_are_agilitys_known_zeros_and_signs(agility):
    """Knee −45°, tarsus +58° (Agility's ``ref``), the left hip yaw turning the other way, the
    SDF's right foot 1.15° off Agility's; the motors in Agility's order with its gears."""
    deg = {j.name: math.degrees(j.offset_rad) for j in agility.joints}
    for side in ("left", "right"):
        assert deg[f"{side}-knee"] == pytest.approx(-45.0, abs=1e-3)
        assert deg[f"{side}-tarsus"] == pytest.approx(58.0, abs=1e-3)
    assert agility.joint("left-hip-yaw").sign == -1
    assert [j.name for j in agility.joints if j.sign < 0] == ["left-hip-yaw"]
    assert deg["right-foot"] == pytest.approx(-1.15, abs=0.01)
    assert agility.motor_names[:5] == (
        "left-hip-roll",
        "left-hip-yaw",
        "left-hip-pitch",
        "left-knee",
        "left-foot",
    )
    assert [m.gear for m in agility.motors[:5]] == [25.0, 25.0, 16.0, 16.0, 50.0]
    assert agility.motors[4].joint == "left-foot" and agility.pelvis is PelvisJoint.FREE


def test_conventions_file_round_trips_exactly(agility, tmp_path):
    """Written and read back, the conventions are equal field by field (floats by repr)."""
    path = tmp_path / "c.toml"
    path.write_text(agility.to_toml(), encoding="utf-8")
    assert RobotConventions.from_toml(path) == agility
    assert RobotConventions.from_toml(AGILITY_CONVENTIONS_FILE).to_toml() == agility.to_toml()


def test_a_conventions_file_of_another_schema_version_is_refused(agility, tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(agility.to_toml().replace("schema_version = 1", "schema_version = 9"))
    with pytest.raises(ModelError, match="version 9"):
        RobotConventions.from_toml(path)


def test_a_joint_sign_other_than_plus_or_minus_one_is_refused():
    with pytest.raises(ConfigError, match="sign"):
        JointConvention("left-knee", 0, 0.0)


def test_joint_maps_round_trip_to_rounding_and_rates_exactly(agility):
    """design → robot → design returns the angle to within one rounding of the offset
    (≤ 4e-16 rad); rates and signs return exactly."""
    rng = np.random.default_rng(0)
    for j in agility.joints:
        for q in rng.uniform(-3, 3, 200):
            assert abs(j.to_design(j.to_robot(q)) - q) <= 4e-16
        rates = {j.name: float(rng.normal(0, 5))}
        assert agility.rates_to_design(agility.rates_to_robot(rates)) == rates


def test_state_map_inverts_the_simulator_state_to_rounding(robot, agility):
    """``StateMap.design_state(robot_state(q, v)) == (q, v)``: joint angles to one rounding of
    the offsets, joint and angular rates exactly, the linear velocity (rotated to the world and
    back) to 1e-14 m/s."""
    state_map = StateMap(robot, agility)
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = np.concatenate(
            [rng.normal(0, 1, 3), (lambda u: u / np.linalg.norm(u))(rng.normal(size=4))]
        )
        q = np.concatenate([q, rng.uniform(-1, 1, robot.nq - 7)])
        v = rng.normal(0, 1, robot.nv)
        q2, v2 = state_map.design_state(state_map.robot_state(q, v))
        assert np.abs(q2 - q).max() <= 4e-16
        assert np.array_equal(v2[3:], v[3:]) and np.abs(v2[:3] - v[:3]).max() < 1e-14


def test_torques_go_to_agilitys_order_and_signs_and_back_exactly(robot, agility):
    """Design motor torques → Agility's (left hip yaw flips) → design joint torques / gear."""
    state_map = StateMap(robot, agility)
    design = np.arange(1.0, 11.0)
    out = state_map.robot_torques(design)
    assert tuple(out) == agility.motor_names
    by_name = dict(zip(robot.actuator_names, design, strict=True))
    for name, value in out.items():
        assert value == agility.joint(name).sign * by_name[name]
    gears = {a.joint: a.gear_ratio for a in robot.description.actuators}
    back = agility.motor_torques_to_design(out)
    assert all(back[n] == by_name[n] * gears[n] for n in robot.actuator_names)


def test_matching_gaitlibs_model_against_itself_gives_the_identity():
    design = design_kinematics()
    conventions, agreement = derive_conventions(design, design, "self")
    assert all(j.sign == 1 and j.offset_rad == 0.0 for j in conventions.joints)
    assert agreement.worst_position_m[1] == 0.0 and agreement.worst_rotation_rad[1] < 1e-7


def test_matching_the_agility_style_model_recovers_the_stored_conventions(agility, agility_style):
    """The file written with Agility's conventions derives them back (degrees, 12 digits)."""
    derived = agility_style.conventions
    assert [j.name for j in derived.joints] == [j.name for j in agility.joints]
    for a, b in zip(derived.joints, agility.joints, strict=True):
        assert a.sign == b.sign and abs(a.offset_rad - b.offset_rad) < 1e-10
    # Same motors and gears; gaitlib's toe motor drives the foot crank (1:1 to the foot).
    assert [(m.name, m.gear) for m in derived.motors] == [(m.name, m.gear) for m in agility.motors]


def _random_design_qpos(model: mujoco.MjModel, rng) -> np.ndarray:
    """gaitlib's model at a random pose: pelvis anywhere, hinges within their ranges, balls
    within 0.3 rad of identity."""
    q = model.qpos0.copy()
    q[0:3] = rng.normal(0, 1, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    for j in range(1, model.njnt):
        adr = model.jnt_qposadr[j]
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            low, high = model.jnt_range[j] if model.jnt_limited[j] else (-1.0, 1.0)
            q[adr] = rng.uniform(low, high)
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            mujoco.mju_axisAngle2Quat(q[adr : adr + 4], rng.normal(size=3), rng.uniform(0, 0.3))
    return q


def _in_conventions(design, other, conventions, q: np.ndarray) -> np.ndarray:
    """``other``'s qpos for gaitlib's ``q``: each named joint through ``conventions``."""
    out = other.qpos0.copy()
    out[0:7] = q[0:7]
    for j in range(1, design.njnt):
        name = mujoco.mj_id2name(design, mujoco.mjtObj.mjOBJ_JOINT, j)
        a, b = design.jnt_qposadr[j], other.joint(name).qposadr[0]
        if design.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            out[b] = conventions.joint(name).to_robot(q[a])
        else:
            out[b : b + 4] = conventions.ball_to_robot(name, q[a : a + 4])
    return out


def _points(model, qpos, names) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return np.array([data.site_xpos[model.site(n).id] for n in names])


def test_gaitlibs_model_in_agilitys_conventions_has_the_same_feet_and_rod_ends(
    agility, agility_style
):
    """Over 120 random poses, the model written in Agility's conventions and driven with the
    mapped coordinates puts soles and rod ends where gaitlib's model does, to 1e-6 m."""
    design = load_mujoco_model().model
    other = agility_style.model
    # An MJCF ball has no ref: the written file keeps gaitlib's rod zeros (identity balls).
    identity = tuple(BallConvention(b.name, (1.0, 0.0, 0.0, 0.0)) for b in agility.balls)
    agility = replace(agility, balls=identity)
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(N_POSES):
        q = _random_design_qpos(design, rng)
        q_other = _in_conventions(design, other, agility, q)
        error = _points(design, q, POINTS) - _points(other, q_other, POINTS)
        worst = max(worst, np.abs(error).max())
    assert worst < 1e-6


def test_importing_the_conventions_does_not_import_mujoco():
    """The controller reads the conventions: the module needs NumPy only."""
    code = "import sys, gaitlib.robot.conventions; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


AGILITY_MJCF = os.environ.get("GAITLIB_AGILITY_MJCF")


@pytest.mark.skipif(not AGILITY_MJCF, reason="set GAITLIB_AGILITY_MJCF to Agility's cassie.xml")
def test_agilitys_own_file_derives_the_stored_conventions(agility):
    """Regenerating from Agility's published MJCF (not shipped) gives the stored joints."""
    with pytest.warns(UserWarning):  # its meshes are not fetched
        cassie = load_mujoco_model(Path(AGILITY_MJCF))
    derived = cassie.conventions
    assert derived.joints == agility.joints
    assert replace(derived, name=agility.name, source=agility.source).motors == agility.motors
