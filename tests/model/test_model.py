"""The Cassie design model: converter, description, Pinocchio loading and bad input."""

from __future__ import annotations

import hashlib
import re
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from numeric_text import assert_same_up_to_rounding

from gaitlib.errors import GaitlibError, ModelError, UnknownNameError
from gaitlib.model.cassie import (
    CassieModel,
    internal_constraint_residual,
    standing_configuration,
)
from gaitlib.model.description import load_description
from gaitlib.model.design_files import write_design_model
from gaitlib.model.folder import ASSETS_DIR, MJCF_FILE, mesh_files, mujoco_model_text
from gaitlib.model.sdf import read_sdf
from gaitlib.model.source import cassie_description_dir, generated_model_dir

EXPECTED_JOINTS = [
    f"{side}-{j}"
    for side in ("left", "right")
    for j in ("hip-roll", "hip-yaw", "hip-pitch", "knee", "shin", "tarsus", "foot")
]


def test_regenerating_from_the_installed_package_reproduces_the_shipped_files(tmp_path):
    """`gaitlib model convert` output is models/cassie (URDF and TOML) up to the last digits
    of its numbers, which follow the NumPy build (``numeric_text``); the TOML's hash of the
    URDF is left out, and the shipped TOML must hold the shipped URDF's hash."""
    write_design_model(tmp_path)
    shipped = generated_model_dir()
    for name in ("cassie.urdf", "cassie.toml"):
        assert_same_up_to_rounding(
            (tmp_path / name).read_text(encoding="utf-8"),
            (shipped / name).read_text(encoding="utf-8"),
            skip=r"^urdf_sha256 = ",
            name=name,
        )
    digest = hashlib.sha256((shipped / "cassie.urdf").read_bytes()).hexdigest()
    assert f'urdf_sha256 = "{digest}"' in (shipped / "cassie.toml").read_text(encoding="utf-8")


def test_regenerating_reproduces_the_mujoco_model_and_its_assets():
    """The shipped cassie_mujoco.xml is what `gaitlib model convert` writes today (up to the last
    digits of its numbers), and assets/ holds exactly the meshes it names, byte for byte."""
    shipped = generated_model_dir()
    text = (shipped / MJCF_FILE).read_text(encoding="utf-8")
    assert_same_up_to_rounding(mujoco_model_text(), text, name=MJCF_FILE)
    names = mesh_files(text)
    assert sorted(p.name for p in (shipped / ASSETS_DIR).iterdir()) == names
    source = cassie_description_dir() / "meshes"
    for name in names:
        assert (shipped / ASSETS_DIR / name).read_bytes() == (source / name).read_bytes(), name


def test_model_folder_opens_in_plain_mujoco_from_any_working_directory(tmp_path, monkeypatch):
    """mujoco.MjModel.from_xml_path finds the meshes relative to the file (meshdir="assets"),
    with the working directory elsewhere: the folder needs no gaitlib loader."""
    import mujoco

    monkeypatch.chdir(tmp_path)
    model = mujoco.MjModel.from_xml_path(str(generated_model_dir() / MJCF_FILE))
    assert model.nmesh == 23 and model.nu == 10


def test_model_folder_holds_no_machine_specific_path():
    """Mesh files are bare names under the relative meshdir; no attribute is an absolute path."""
    text = (generated_model_dir() / MJCF_FILE).read_text(encoding="utf-8")
    assert f'meshdir="{ASSETS_DIR}"' in text
    assert not re.search(r'file="[^"]*[/\\]', text)
    assert not re.search(r'="(/|[A-Za-z]:\\)', text)


def test_design_model_has_twenty_dof_and_agility_joint_names(robot):
    """Floating base + 7 joints per leg, named as in Agility's MuJoCo model."""
    assert robot.nv == 20 and robot.nq == 21
    assert list(robot.joint_names) == EXPECTED_JOINTS
    assert len(robot.actuator_names) == 10
    assert not {"left-shin", "left-tarsus", "right-shin", "right-tarsus"} & set(
        robot.actuator_names
    )


def test_total_mass_equals_the_sdf_within_one_gram(robot):
    """Lumping rods, crank and heel spring conserves the SDF's 32.94 kg."""
    sdf = read_sdf(cassie_description_dir() / "robots" / "cassie_v2.sdf")
    assert sdf.total_mass == pytest.approx(32.94, abs=1e-9)
    assert robot.total_mass == pytest.approx(sdf.total_mass, abs=1e-3)


def test_effort_limits_are_joint_side_torques(robot):
    """URDF effort = motor torque limit × gear ratio for every actuator."""
    for a in robot.description.actuators:
        assert robot.joints[a.joint].effort_limit == pytest.approx(
            a.motor_torque_limit_Nm * a.gear_ratio
        )
    assert robot.joints["left-knee"].effort_limit == pytest.approx(12.2 * 16)


def test_armature_is_set_on_actuated_joints_only(robot):
    """Rotor inertia × gear² is on the diagonal of actuated joints; passive joints get none."""
    for name in robot.joint_names:
        arm = robot.armature[robot.index(name)]
        assert (arm > 0) == (name in robot.actuator_names)
    assert np.all(robot.pinocchio.armature == robot.armature)


def test_standing_pose_satisfies_the_closures_after_projection(robot):
    """Projected standing pose: springs locked and achilles rods at length, residual < 1e-9."""
    q = standing_configuration(robot)
    residual, _ = internal_constraint_residual(robot, q)
    assert np.abs(residual).max() < 1e-9


def test_standing_pose_puts_both_contact_lines_on_the_ground(robot):
    """Toe and heel of both feet at z = 0, pelvis near 1.0 m, toes ahead of heels."""
    q = standing_configuration(robot)
    model, data = robot.pinocchio_euler, robot.pinocchio_euler.createData()
    pin.framesForwardKinematics(model, data, q)
    for side in ("left", "right"):
        c = robot.description.contact(side)
        toe = data.oMf[model.getFrameId(c.toe_frame)].translation
        heel = data.oMf[model.getFrameId(c.heel_frame)].translation
        assert abs(toe[2]) < 1e-9 and abs(heel[2]) < 1e-9
        assert toe[0] > heel[0], "the toe must be ahead of the heel when standing"
        frame = data.oMf[model.getFrameId(c.frame)]
        assert frame.rotation[:, 2] @ np.array([0, 0, 1]) > 0.99, "contact z is the sole normal"
    assert 0.95 < q[2] < 1.05
    com = pin.centerOfMass(model, data, q)
    assert abs(com[0]) < 0.05 and abs(com[1]) < 0.01, "CoM above the support"


def test_euler_and_pinocchio_layouts_describe_the_same_motion(robot):
    """Converted (q, v) give the same frame velocity in both Pinocchio models."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.5, 0.5, 20)
    v = rng.uniform(-1, 1, 20)
    a = rng.uniform(-1, 1, 20)
    qp, vp, ap = robot.to_pinocchio_state(q[None], v[None], a[None])
    np.testing.assert_allclose(robot.to_euler_q(qp[0]), q, atol=1e-12)
    me, de = robot.pinocchio_euler, robot.pinocchio_euler.createData()
    mf, df = robot.pinocchio, robot.pinocchio.createData()
    fid = me.getFrameId("left-toe")
    pin.forwardKinematics(me, de, q, v, a)
    pin.forwardKinematics(mf, df, qp[0], vp[0], ap[0])
    for m, d in ((me, de), (mf, df)):
        pin.updateFramePlacements(m, d)
    ve = pin.getFrameVelocity(me, de, fid, pin.LOCAL_WORLD_ALIGNED).vector
    vf = pin.getFrameVelocity(mf, df, fid, pin.LOCAL_WORLD_ALIGNED).vector
    np.testing.assert_allclose(ve, vf, atol=1e-12)
    ae = pin.getFrameClassicalAcceleration(me, de, fid, pin.LOCAL_WORLD_ALIGNED).vector
    af = pin.getFrameClassicalAcceleration(mf, df, fid, pin.LOCAL_WORLD_ALIGNED).vector
    np.testing.assert_allclose(ae, af, atol=1e-10)
    # Same joint torques from the same motion.
    tau_e = pin.rnea(me, de, q, v, a)
    tau_f = pin.rnea(mf, df, qp[0], vp[0], ap[0])
    np.testing.assert_allclose(tau_e[6:], tau_f[6:], atol=1e-9)


def test_missing_sdf_is_a_clear_model_error(tmp_path):
    """A missing SDF names the file; no XML traceback."""
    with pytest.raises(ModelError, match="not found") as info:
        read_sdf(tmp_path / "nope.sdf")
    assert info.value.path == tmp_path / "nope.sdf"


def test_unreadable_sdf_is_a_clear_model_error(tmp_path):
    """Broken XML is reported as a ModelError naming the file."""
    bad = tmp_path / "bad.sdf"
    bad.write_text("<sdf><model name='x'><link name='a'>")
    with pytest.raises(ModelError, match=r"bad\.sdf"):
        read_sdf(bad)


def test_sdf_with_bad_number_names_the_field(tmp_path):
    """A malformed pose names the link and the element."""
    bad = tmp_path / "bad.sdf"
    bad.write_text(
        "<sdf version='1.6'><model name='x'><link name='a'><pose>0 0 one 0 0 0</pose>"
        "<inertial><mass>1</mass></inertial></link></model></sdf>"
    )
    with pytest.raises(ModelError, match="link a pose"):
        read_sdf(bad)


def _copy_model(tmp_path: Path) -> Path:
    dst = tmp_path / "cassie"
    shutil.copytree(generated_model_dir(), dst)
    return dst


def test_description_naming_an_unknown_joint_is_refused(tmp_path):
    """A description whose actuator joint is not in the URDF raises UnknownNameError."""
    folder = _copy_model(tmp_path)
    toml = folder / "cassie.toml"
    toml.write_text(toml.read_text().replace('joint = "left-knee"', 'joint = "left-kneee"', 1))
    with pytest.raises(UnknownNameError, match="left-kneee") as info:
        CassieModel(folder)
    assert info.value.path == toml


def test_description_disagreeing_with_the_urdf_is_refused(tmp_path):
    """An edited URDF no longer matches the description's sha256: a ModelError says so."""
    folder = _copy_model(tmp_path)
    urdf = folder / "cassie.urdf"
    urdf.write_text(urdf.read_text().replace('<mass value="10.33"/>', '<mass value="11"/>'))
    with pytest.raises(ModelError, match="sha256"):
        CassieModel(folder)


def test_description_missing_a_key_names_the_key(tmp_path):
    """Removing a required key names the table and key in the error."""
    folder = _copy_model(tmp_path)
    toml = folder / "cassie.toml"
    toml.write_text(toml.read_text().replace("half_length_m =", "half_len =", 1))
    with pytest.raises(ModelError, match=r"contacts\[0\]\.half_length_m"):
        load_description(toml)


def test_unknown_coordinate_lists_the_known_ones(robot):
    """Asking for a misspelt joint raises an error that is also a GaitlibError."""
    with pytest.raises(GaitlibError, match="left-hip-roll"):
        robot.index("left-hip-rol")
