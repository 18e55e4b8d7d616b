"""The full MuJoCo Cassie against the Pinocchio design model, and loading user MJCF files.

Reference figures (example-robot-data 6.0.0, MuJoCo 4.0.1), asserted below with margins:
total mass 32.94 kg in both; CoM at the standing keyframe 0.33 mm apart; the mass matrices on
the closed-chain-consistent velocities differ by 0.07 % (relative Frobenius norm; 0.70 % on the
leg coordinates alone, worst diagonal entry 0.93 %); connect
anchors stay within 0.47 mm while standing; a 5 s standing hold sinks 39 mm in the first second
(springs taking the weight) then moves < 2 mm.
"""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import null_space

from gaitlib.errors import GaitlibError, ModelError
from gaitlib.model.cassie import internal_constraint_residual, load_cassie
from gaitlib.model.description import load_description
from gaitlib.model.sdf import read_sdf
from gaitlib.model.source import cassie_description_dir, generated_model_dir
from gaitlib.sim.mjcf import MJCF_FILE, TIMESTEP_S
from gaitlib.sim.model import full_mass_matrix, load_mujoco_model
from gaitlib.sim.names import JOINT_NAMES, MOTOR_NAMES, PELVIS_BODY
from gaitlib.sim.pose import efc_jacobian
from gaitlib.sim.runner import run_scenario
from gaitlib.sim.scenario import scenario_from_dict
from gaitlib.sim.standing import StandingController

COM_TOL_M = 1e-3
MASS_MATRIX_REL_TOL = 5e-3  # relative Frobenius norm on the constraint-consistent subspace
LEG_BLOCK_REL_TOL = 2e-2  # the same, leg coordinates only
CONNECT_TOL_M = 1e-3


@pytest.fixture(scope="module")
def cassie():
    return load_mujoco_model()


@pytest.fixture(scope="module")
def design():
    return load_cassie()


@pytest.fixture(scope="module")
def standing(cassie, design):
    """MuJoCo data and the Pinocchio configuration at the standing keyframe."""
    m = cassie.model
    d = mujoco.MjData(m)
    d.qpos[:] = cassie.standing_qpos
    mujoco.mj_forward(m, d)
    qk = cassie.standing_qpos
    q = pin.neutral(design.pinocchio)
    q[0:3] = qk[0:3]
    q[3:7] = (qk[4], qk[5], qk[6], qk[3])  # w x y z -> x y z w
    for name in design.joint_names:
        q[design.joints[name].index + 1] = qk[m.joint(name).qposadr[0]]
    return d, q


def test_shipped_mjcf_reads_its_meshes_from_its_own_assets_folder():
    """Mesh files are bare names under ``meshdir="assets"``: the folder opens in plain MuJoCo
    (its regeneration is tested in tests/model)."""
    text = (generated_model_dir() / MJCF_FILE).read_text(encoding="utf-8")
    assert 'meshdir="assets"' in text
    assert not re.search(r'file="[^"]*[/\\]', text)
    assert not re.search(r'="(/|[A-Za-z]:\\)', text)  # no attribute starts with an absolute path


def test_model_has_all_sdf_links_agility_names_and_a_2khz_step(cassie):
    """23 bodies (every cassie_v2.sdf link), the 20 Agility joints, 10 motors, 4 connects."""
    m = cassie.model
    sdf = read_sdf(cassie_description_dir() / "robots" / "cassie_v2.sdf")
    assert m.nbody - 1 == len(sdf.links) == 23
    assert m.body(1).name == PELVIS_BODY and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    for name in JOINT_NAMES:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0, name
    assert [m.actuator(i).name for i in range(m.nu)] == list(MOTOR_NAMES)
    assert m.neq == 4 and all(m.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT for i in range(4))
    assert m.opt.timestep == TIMESTEP_S == 0.0005


def test_springs_damping_and_limits_come_from_the_sdf(cassie):
    """Knee/shin 1500 and heel 1250 N·m/rad; damping and ranges as the SDF joints state."""
    m = cassie.model
    sdf = read_sdf(cassie_description_dir() / "robots" / "cassie_v2.sdf")
    pairs = {
        "shin": "knee-shin-joint",
        "heel-spring": "tarsus-spring-joint",
        "knee": "knee-op",
        "tarsus": "shin-tarsus-joint",
        "foot-crank": "tarsus-crank-joint",
        "foot": "foot-op",
    }
    for side in ("left", "right"):
        assert m.jnt_stiffness[m.joint(f"{side}-shin").id] == 1500.0
        assert m.jnt_stiffness[m.joint(f"{side}-heel-spring").id] == 1250.0
        for joint, sdf_name in pairs.items():
            j, s = m.joint(f"{side}-{joint}"), sdf.joint(f"{side}-{sdf_name}")
            assert m.dof_damping[j.dofadr[0]] == pytest.approx(s.damping)
            if s.lower is not None:
                assert tuple(m.jnt_range[j.id]) == pytest.approx((s.lower, s.upper))


def test_motors_have_gears_motor_side_limits_and_the_rotor_armature(cassie):
    """ctrl is motor torque (ctrlrange = motor limit, gear = ratio); armature from cassie.sdf;
    the toe motor drives the foot crank."""
    m = cassie.model
    description = load_description(generated_model_dir() / "cassie.toml")
    by_joint = {a.joint: a for a in description.actuators}
    for motor in cassie.motors:
        a = by_joint[motor.name]
        assert motor.gear == pytest.approx(a.gear_ratio)
        assert motor.motor_torque_limit_Nm == pytest.approx(a.motor_torque_limit_Nm)
        assert m.dof_armature[m.joint(motor.joint).dofadr[0]] == pytest.approx(a.armature_kgm2)
    assert {mo.name: mo.joint for mo in cassie.motors}["left-foot"] == "left-foot-crank"
    assert m.dof_armature[m.joint("left-foot").dofadr[0]] == 0.0


def test_visual_meshes_do_not_collide(cassie):
    """Every mesh geom has contype = conaffinity = 0; contact comes from capsules and spheres."""
    m = cassie.model
    meshes = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    assert len(meshes) == 23
    assert all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in meshes)


def test_total_mass_matches_the_design_model_within_one_gram(cassie, design):
    """32.94 kg in MuJoCo (all 23 links) and in the lumped Pinocchio design model."""
    assert float(np.sum(cassie.model.body_mass)) == pytest.approx(design.total_mass, abs=1e-3)
    assert design.total_mass == pytest.approx(32.94, abs=1e-3)


def test_com_at_the_standing_pose_matches_pinocchio_within_1mm(cassie, design, standing):
    """The design model's lumped rods and frozen crank move the CoM by 0.33 mm."""
    d, q = standing
    com_pin = pin.centerOfMass(design.pinocchio, design.pinocchio.createData(), q)
    com_mj = d.subtree_com[cassie.model.body(PELVIS_BODY).id]
    assert np.linalg.norm(com_mj - com_pin) < COM_TOL_M


def test_standing_keyframe_satisfies_both_models_closures_and_stands_on_its_soles(
    cassie, design, standing
):
    """Knee/heel springs at rest, design closures < 1e-9 m, soles on z = 0, CoM over them."""
    d, q = standing
    residual, _ = internal_constraint_residual(design, design.to_euler_q(q))
    assert np.abs(residual).max() < 1e-9
    m = cassie.model
    soles = [d.site(f"{s}-{p}").xpos for s in ("left", "right") for p in ("toe", "heel")]
    assert np.abs([p[2] for p in soles]).max() < 1e-8
    assert d.subtree_com[1][0] == pytest.approx(np.mean([p[0] for p in soles]), abs=1e-6)
    for side in ("left", "right"):
        assert cassie.standing_qpos[m.joint(f"{side}-heel-spring").qposadr[0]] == 0.0


def test_toe_linkage_transmits_the_crank_to_the_foot_one_to_one(cassie, standing):
    """The crank / plantar rod / foot four-bar is a parallelogram: d(foot)/d(crank) = 1."""
    m = cassie.model
    d, _ = standing
    rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    J = efc_jacobian(m, d)[rows]
    crank, rod, foot = (
        m.joint(f"left-{j}").dofadr[0] for j in ("foot-crank", "plantar-rod", "foot")
    )
    # Left plantar connect rows: J[:, [rod, foot]] v = -J[:, crank] for a unit crank rate.
    plantar = m.equality("left-plantar-rod").id
    mine = d.efc_id[: d.nefc][rows] == plantar
    v = np.linalg.lstsq(J[mine][:, [rod, foot]], -J[mine][:, crank], rcond=None)[0]
    assert v[1] == pytest.approx(1.0, abs=1e-3)


def _projection(cassie, design, d, q):
    """``T`` (32 × 20): design velocities to full-model velocities at the standing pose.

    Design joints map one to one; heel springs do not move (welded in the design model); the
    rods' and cranks' rates follow from the connect constraints (minimum norm, which leaves the
    achilles rods' spin at zero). The base maps Pinocchio's local linear velocity to MuJoCo's
    world-frame one.
    """
    m = cassie.model
    T = np.zeros((m.nv, design.nv))
    T[0:3, 0:3] = d.xmat[1].reshape(3, 3)
    T[3:6, 3:6] = np.eye(3)
    for name in design.joint_names:
        T[m.joint(name).dofadr[0], design.joints[name].index] = 1.0
    passive = []
    for side in ("left", "right"):
        ball = m.joint(f"{side}-achilles-rod").dofadr[0]
        passive += [ball, ball + 1, ball + 2]
        passive += [m.joint(f"{side}-{j}").dofadr[0] for j in ("foot-crank", "plantar-rod")]
    rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    J = efc_jacobian(m, d)[rows]
    active = [i for i in range(m.nv) if i not in passive]
    T[passive] = -np.linalg.pinv(J[:, passive], rcond=1e-6) @ J[:, active] @ T[active]
    return T, J


def test_mass_matrix_on_the_design_coordinates_agrees_with_pinocchio(cassie, design, standing):
    """``Nᵀ Tᵀ M_mujoco T N`` vs ``Nᵀ M_pinocchio N``: within 0.5 % overall (measured 0.07 %)
    and 2 % on the leg coordinates (measured 0.70 %).

    ``N`` spans the design velocities that respect the design model's own constraints (knee
    springs locked, achilles closures); ``T`` maps them to the full model (see _projection).
    What remains is the design model's lumping: rods as end point masses (their rotational
    inertia dropped), crank frozen into the tarsus.
    """
    d, q = standing
    m = cassie.model
    T, J = _projection(cassie, design, d, q)
    _, J_int = internal_constraint_residual(design, design.to_euler_q(q))
    N = np.zeros((design.nv, design.nv - J_int.shape[0]))
    N[:6, :6] = np.eye(6)
    N[6:, 6:] = null_space(J_int[:, 6:])
    assert (
        np.abs(J @ T @ N).max() < 1e-6
    )  # the mapped velocities keep the full model's chains closed
    M_mj = full_mass_matrix(m, d)
    M_pin = pin.crba(design.pinocchio, design.pinocchio.createData(), q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    A_mj, A_pin = N.T @ T.T @ M_mj @ T @ N, N.T @ M_pin @ N
    relative = np.linalg.norm(A_mj - A_pin) / np.linalg.norm(A_pin)
    assert relative < MASS_MATRIX_REL_TOL, f"relative difference {relative:.2e}"
    # The base block (32.94 kg) dominates that norm; the 10 leg coordinates alone: 0.70 %.
    legs = np.linalg.norm((A_mj - A_pin)[6:, 6:]) / np.linalg.norm(A_pin[6:, 6:])
    assert legs < LEG_BLOCK_REL_TOL, f"leg block relative difference {legs:.2e}"


@pytest.fixture(scope="module")
def hold(cassie, tmp_path_factory):
    """5 s of the standing controller on flat ground: metrics and the 100 Hz time series."""
    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "hold",
            "duration_s": 5.0,
            "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -2.0, "length_m": 4.0}],
        }
    )
    out = tmp_path_factory.mktemp("hold")
    metrics = run_scenario(scenario, StandingController(cassie), out, cassie=cassie, plots=False)
    rows = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    return metrics, rows


def test_closed_chains_hold_within_1mm_while_standing(hold):
    """The achilles and plantar connects stay closed under the standing load (0.47 mm)."""
    metrics, rows = hold
    assert metrics["max_connect_error_m"] < CONNECT_TOL_M
    assert rows[:, -1].max() < CONNECT_TOL_M


def test_standing_hold_for_5s_does_not_drift(hold):
    """After the springs take the weight (first second), the pelvis moves < 5 mm in height and
    < 1 cm horizontally over the next 4 s; the robot does not fall."""
    metrics, rows = hold
    assert not metrics["fell"]
    t, x, y, h = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    after = t >= 1.0
    assert np.ptp(h[after]) < 5e-3
    assert math.hypot(np.ptp(x[after]), np.ptp(y[after])) < 1e-2
    assert h[0] - h[after][0] < 0.06  # the initial sag on the springs (39 mm)


def test_a_users_agility_style_mjcf_is_accepted(tmp_path):
    """A copy of the generated model, loaded as a user file, passes the name checks."""
    text = (generated_model_dir() / MJCF_FILE).read_text(encoding="utf-8")
    meshdir = cassie_description_dir() / "meshes"
    path = tmp_path / "mine.xml"
    path.write_text(
        text.replace('<compiler angle="radian"', f'<compiler meshdir="{meshdir}" angle="radian"')
    )
    user = load_mujoco_model(path)
    assert not user.generated and user.source == path
    assert np.allclose(user.standing_qpos, load_mujoco_model().standing_qpos, atol=1e-9)


def test_mjcf_missing_agility_names_is_refused_listing_them(tmp_path):
    """The error is a GaitlibError naming the file and every missing joint and actuator."""
    path = tmp_path / "not_cassie.xml"
    path.write_text(
        '<mujoco><worldbody><body name="cassie-pelvis"><freejoint/><geom size="0.1"/>'
        '<body name="left-hip-roll"><joint name="left-hip-roll"/><geom size="0.05"/></body>'
        "</body></worldbody>"
        '<actuator><motor name="left-hip-roll" joint="left-hip-roll"/></actuator></mujoco>'
    )
    with pytest.raises(ModelError) as info:
        load_mujoco_model(path)
    message = str(info.value)
    assert isinstance(info.value, GaitlibError) and str(path) in message
    assert "left-knee" in message and "right-foot-crank" in message and "right-hip-roll" in message
    assert (
        "actuators" in message
        and "left-hip-roll," not in message.split("actuators")[1].split(";")[0]
    )


def test_missing_or_invalid_mjcf_is_a_clear_model_error(tmp_path):
    """Missing file and broken XML both raise ModelError with the path."""
    with pytest.raises(ModelError, match="not found"):
        load_mujoco_model(tmp_path / "nope.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody>")
    with pytest.raises(ModelError, match=r"bad\.xml"):
        load_mujoco_model(bad)


def _sole_on_a_plane(cassie, *, pyramidal: bool) -> float:
    """Yaw [rad] of a 34 kg block standing on the model's sole capsule after 1 s of a 10 N·m
    yaw moment, with the model's contact options (or MuJoCo's pyramidal default, impratio 1)."""
    m = cassie.model
    sole = m.geom("left-sole")
    opt = m.opt
    elliptic = opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and not pyramidal
    cone = "elliptic" if elliptic else "pyramidal"
    impratio = 1.0 if pyramidal else float(opt.impratio)
    half = float(sole.size[1])
    friction = " ".join(str(float(f)) for f in sole.friction)
    solref = " ".join(str(float(f)) for f in sole.solref)
    xml = f"""<mujoco>
      <option timestep="{opt.timestep}" cone="{cone}" impratio="{impratio}"/>
      <worldbody>
        <geom type="plane" size="0 0 1" condim="3" friction="1 0.005 0.0001"/>
        <body pos="0 0 {float(sole.size[0]) + 0.001}">
          <freejoint/>
          <geom type="capsule" size="{float(sole.size[0])}" fromto="{-half} 0 0 {half} 0 0"
                condim="{int(sole.condim[0])}" friction="{friction}" solref="{solref}" mass="34"/>
        </body>
      </worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    for _ in range(round(0.2 / model.opt.timestep)):  # settle
        mujoco.mj_step(model, data)
    yaw0 = 2 * math.atan2(data.qpos[6], data.qpos[3])
    data.xfrc_applied[1, 5] = 10.0  # below μ N half-length ≈ 30 N·m
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return abs(2 * math.atan2(data.qpos[6], data.qpos[3]) - yaw0)


def test_a_loaded_sole_holds_a_yaw_moment_below_its_friction_limit(cassie):
    """The model's elliptic cones, impratio and torsional friction keep a loaded sole from
    creeping (MuJoCo's pyramidal default at impratio 1 lets the same sole turn, shown too)."""
    held = _sole_on_a_plane(cassie, pyramidal=False)
    crept = _sole_on_a_plane(cassie, pyramidal=True)
    assert held < 0.005, held
    assert crept > 20 * held and crept > 0.01, (held, crept)
