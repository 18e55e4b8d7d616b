"""A standing controller for the MuJoCo Cassie: joint PD about the standing pose, balanced.

Plain joint PD cannot hold Cassie up: as the knee and heel springs take the weight, the passive
tarsus rotates by about 0.2 rad, a stiff toe PD rotates the foot with it onto its heel, and the
robot tips over its toes within 1.5 s (measured). So three PD terms are added to the joint PD,
all in the sagittal plane (about the pelvis y axis):

* **foot flat**: the toe's PD target is shifted by the change of the tarsus pitch in the world
  (pelvis pitch plus the hip-pitch, knee, shin and tarsus angles), so that spring deflection
  does not tilt the foot;
* **pelvis pitch**: both hip-pitch motors add ``kp_pitch · Δpitch + kd_pitch · ω_y``;
* **balance (ankle strategy)**: both toe motors add ``kp_balance · Δx + kd_balance · Δv``, where
  ``Δx, Δv`` are the centre of mass position and velocity relative to the middle of the four
  sole points (toe and heel of both feet), along the pelvis heading, measured from their values
  at :meth:`StandingController.reset`.

The state arrives in Agility's conventions and the torques leave in them; a
:class:`~gaitlib.sim.robot_io.ModelPort` maps both to and from the model's own coordinates,
in which the PD laws are written. Kinematics come from the robot's own MuJoCo model (joint
positions and velocities from the state; the rod joints stay at the standing pose, which
moves the CoM by well under 1 mm). The toe motor is assumed to move the foot 1:1 (true for
gaitlib's model, whose crank/rod/foot linkage is a parallelogram, and for Agility's, whose
toe motor drives the foot joint).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np

from gaitlib.control.interface import RobotState
from gaitlib.errors import ConfigError
from gaitlib.sim.model import MujocoCassie
from gaitlib.sim.names import LEG_MOTORS, PELVIS_BODY, SIDES
from gaitlib.sim.pose import project_onto_equalities
from gaitlib.sim.robot_io import ModelPort

_CHAIN = ("hip-pitch", "knee", "shin", "tarsus")  # joints between the pelvis and the foot


def _default_kp() -> dict[str, float]:
    return {"hip-roll": 400.0, "hip-yaw": 400.0, "hip-pitch": 600.0, "knee": 800.0, "foot": 400.0}


def _default_kd() -> dict[str, float]:
    return {"hip-roll": 10.0, "hip-yaw": 10.0, "hip-pitch": 20.0, "knee": 20.0, "foot": 5.0}


@dataclass(frozen=True)
class StandingGains:
    """Joint-side gains of :class:`StandingController` (the same for both legs).

    Attributes:
        kp_Nm_per_rad: Joint stiffness by motor (``hip-roll``, ``hip-yaw``, ``hip-pitch``,
            ``knee``, ``foot``) [N·m/rad].
        kd_Nms_per_rad: Joint damping by motor [N·m·s/rad].
        kp_pitch_Nm_per_rad: Pelvis pitch stiffness per hip [N·m/rad].
        kd_pitch_Nms_per_rad: Pelvis pitch damping per hip [N·m·s/rad].
        kp_balance_Nm_per_m: CoM-over-feet stiffness per ankle [N·m/m].
        kd_balance_Nms_per_m: CoM-over-feet damping per ankle [N·m·s/m].
    """

    kp_Nm_per_rad: Mapping[str, float] = field(default_factory=_default_kp)
    kd_Nms_per_rad: Mapping[str, float] = field(default_factory=_default_kd)
    kp_pitch_Nm_per_rad: float = 300.0
    kd_pitch_Nms_per_rad: float = 20.0
    kp_balance_Nm_per_m: float = 1500.0
    kd_balance_Nms_per_m: float = 150.0
    kp_roll_Nm_per_rad: float = 1000.0
    kd_roll_Nms_per_rad: float = 50.0
    kp_lateral_Nm_per_m: float = 300.0
    kd_lateral_Nms_per_m: float = 30.0
    balance_filter_hz: float = 20.0

    def __post_init__(self) -> None:
        for table in ("kp_Nm_per_rad", "kd_Nms_per_rad"):
            gains = getattr(self, table)
            if set(gains) != set(LEG_MOTORS):
                raise ConfigError(
                    table, sorted(gains), f"exactly the motors {', '.join(LEG_MOTORS)}"
                )
            for motor, value in gains.items():
                if not np.isfinite(value) or value < 0:
                    raise ConfigError(f"{table}[{motor}]", value, "a finite number >= 0")
        for name in (
            "kp_pitch_Nm_per_rad",
            "kd_pitch_Nms_per_rad",
            "kp_balance_Nm_per_m",
            "kd_balance_Nms_per_m",
            "kp_roll_Nm_per_rad",
            "kd_roll_Nms_per_rad",
            "kp_lateral_Nm_per_m",
            "kd_lateral_Nms_per_m",
        ):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ConfigError(name, value, "a finite number >= 0")


@dataclass(frozen=True)
class _Law:
    """Precomputed PD law of one motor."""

    name: str
    kind: str  # the motor's short name: hip-roll, hip-yaw, hip-pitch, knee, foot
    joint: str  # joint whose angle the PD acts on (the foot joint for the toe motor)
    target: float
    kp: float
    kd: float
    gear: float
    sign: (
        float  # sagittal sign (hip pitch, foot), extension sign × side (knee), roll sign (hip roll)
    )
    chain: tuple[tuple[str, float, float], ...] = ()  # (joint, standing angle, sagittal sign)


class StandingController:
    """Hold the standing pose of a :class:`~gaitlib.sim.model.MujocoCassie` (see module doc).

    Implements :class:`gaitlib.control.interface.Controller`.
    """

    def __init__(self, cassie: MujocoCassie, gains: StandingGains | None = None) -> None:
        self.gains = gains or StandingGains()
        m = self._model = cassie.model
        self._port = ModelPort(m, cassie)
        d = self._data = mujoco.MjData(m)
        # Views into the data, cached (each attribute access builds a new numpy view).
        self._qpos, self._qvel, self._xpos, self._xmat = d.qpos, d.qvel, d.xpos, d.xmat
        self._site_xpos, self._subtree_com, self._subtree_linvel = (
            d.site_xpos,
            d.subtree_com,
            d.subtree_linvel,
        )
        self._vel6 = np.zeros(6)
        self._standing = cassie.standing_qpos.copy()
        self._pelvis = m.body(PELVIS_BODY).id
        self._scalar = [
            (
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j),
                int(m.jnt_qposadr[j]),
                int(m.jnt_dofadr[j]),
            )
            for j in range(m.njnt)
            if int(m.jnt_type[j]) in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        ]
        self._points = self._sole_points()
        self._point_ids = np.array([ident for _, ident in self._points], dtype=int)
        self._laws = self._build_laws(cassie)
        dt = float(m.opt.timestep)
        self._alpha = dt / (dt + 1.0 / (2 * np.pi * self.gains.balance_filter_hz))
        self._reference = np.zeros(4)
        self._attitude0 = np.zeros(4)
        self._balance: np.ndarray | None = None

    # --- setup ------------------------------------------------------------------------------
    def _q0(self, joint: str) -> float:
        return float(self._standing[self._model.joint(joint).qposadr[0]])

    def _sole_points(self) -> list[tuple[int, int]]:
        """(object type, id) of the sole sites, or of the foot bodies if there are none."""
        m = self._model
        sites = [
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{s}-{p}")
            for s in SIDES
            for p in ("toe", "heel")
        ]
        if min(sites) >= 0:
            return [(mujoco.mjtObj.mjOBJ_SITE, s) for s in sites]
        return [(mujoco.mjtObj.mjOBJ_BODY, m.body(f"{s}-foot").id) for s in SIDES]

    def _build_laws(self, cassie: MujocoCassie) -> tuple[_Law, ...]:
        m, d, g = self._model, self._data, self.gains
        d.qpos[:] = self._standing
        mujoco.mj_kinematics(m, d)
        frame = d.xmat[self._pelvis].reshape(3, 3)
        forward, lateral = frame[:, 0].copy(), frame[:, 1].copy()

        def along(joint: str, axis: np.ndarray) -> float:
            return float(np.sign(d.xaxis[m.joint(joint).id] @ axis))

        laws = []
        for motor in cassie.motors:
            side, kind = motor.name.split("-", 1)
            joint = f"{side}-foot" if kind == "foot" else motor.joint
            sign, chain = 1.0, ()
            if kind in ("hip-pitch", "foot"):
                sign = along(joint, lateral)
            if kind == "foot":
                chain = tuple(
                    (f"{side}-{j}", self._q0(f"{side}-{j}"), along(f"{side}-{j}", lateral))
                    for j in _CHAIN
                )
            elif kind == "knee":
                sign = (1.0 if side == "left" else -1.0) * self._knee_extension_sign(side)
            elif kind == "hip-roll":
                sign = along(joint, forward)
            laws.append(
                _Law(
                    name=motor.name,
                    kind=kind,
                    joint=joint,
                    target=self._q0(joint),
                    kp=g.kp_Nm_per_rad[kind],
                    kd=g.kd_Nms_per_rad[kind],
                    gear=motor.gear,
                    sign=sign,
                    chain=chain,
                )
            )
        return tuple(laws)

    def _knee_extension_sign(self, side: str) -> float:
        """+1 if a positive knee rotation lengthens the leg (tarsus following its closure)."""
        m = self._model
        keep = {
            f"{side}-{j}"
            for j in ("hip-roll", "hip-yaw", "hip-pitch", "knee", "shin", "heel-spring")
        }
        free = [
            name
            for j in range(m.njnt)
            if int(m.jnt_type[j]) != mujoco.mjtJoint.mjJNT_FREE
            and (name := mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)) is not None
            and name.startswith(side)
            and name not in keep
        ]
        lengths = []
        for delta in (-1e-3, 1e-3):
            q = self._standing.copy()
            q[m.joint(f"{side}-knee").qposadr[0]] += delta
            self._data.qpos[:] = project_onto_equalities(m, q, free)
            mujoco.mj_kinematics(m, self._data)
            foot = self._data.xpos[m.body(f"{side}-foot").id]
            lengths.append(np.linalg.norm(foot - self._data.xpos[self._pelvis]))
        return float(np.sign(lengths[1] - lengths[0]))

    # --- measurement ------------------------------------------------------------------------
    def _balance_error(self, state: RobotState) -> np.ndarray:
        """CoM minus sole centre, along and across the heading: ``x, vx, y, vy`` [m, m/s]."""
        m, d = self._model, self._data
        qpos, qvel = self._qpos, self._qvel
        qpos[:] = self._standing
        qvel[:] = 0.0
        qpos[0:3] = state.pelvis_position_in_world_m
        qpos[3:7] = state.pelvis_quaternion_in_world
        qvel[0:3] = state.pelvis_linear_velocity_in_world_mps
        qvel[3:6] = state.pelvis_angular_velocity_in_pelvis_radps
        q = self._port.model_positions(state.joint_position_rad)
        qd = self._port.model_velocities(state.joint_velocity_radps)
        known = [(qa, da, q[name], qd.get(name, 0.0)) for name, qa, da in self._scalar if name in q]
        if known:
            qa, da, values, rates = zip(*known, strict=True)
            qpos[list(qa)] = values
            qvel[list(da)] = rates
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_subtreeVel(m, d)
        vel, centre_vel = self._vel6, np.zeros(3)
        for kind, ident in self._points:
            mujoco.mj_objectVelocity(m, d, kind, ident, vel, 0)
            centre_vel += vel[3:]
        centre_vel /= len(self._points)
        positions = (
            self._site_xpos if self._points[0][0] == mujoco.mjtObj.mjOBJ_SITE else self._xpos
        )
        centre = positions[self._point_ids].mean(axis=0)
        heading = self._xmat[self._pelvis, [0, 3]]  # pelvis x axis, horizontal part
        heading = np.array([heading[0], heading[1], 0.0]) / np.hypot(heading[0], heading[1])
        lateral = np.array([-heading[1], heading[0], 0.0])
        dp = self._subtree_com[self._pelvis] - centre
        dv = self._subtree_linvel[self._pelvis] - centre_vel
        return np.array([heading @ dp, heading @ dv, lateral @ dp, lateral @ dv])

    @staticmethod
    def _attitude(state: RobotState) -> np.ndarray:
        """Pelvis roll and pitch [rad] (Z-Y-X Euler, pitch nose down positive) and their rates."""
        w, x, y, z = state.pelvis_quaternion_in_world
        roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
        omega = state.pelvis_angular_velocity_in_pelvis_radps
        return np.array([roll, pitch, omega[0], omega[1]])

    # --- Controller -------------------------------------------------------------------------
    def reset(self, state: RobotState) -> None:
        """Take the balance and attitude references from the initial state."""
        self._reference = self._balance_error(state)
        self._reference[1::2] = 0.0
        self._attitude0 = self._attitude(state)
        self._attitude0[2:] = 0.0
        self._balance = None

    def step(self, state: RobotState, t: float) -> dict[str, float]:
        """Motor-side torques [N·m] by actuator name."""
        g = self.gains
        q = self._port.model_positions(state.joint_position_rad)
        qd = self._port.model_velocities(state.joint_velocity_radps)
        droll, dpitch, roll_rate, pitch_rate = self._attitude(state) - self._attitude0
        raw = self._balance_error(state) - self._reference
        if self._balance is None:
            self._balance = raw
        else:
            self._balance += self._alpha * (raw - self._balance)
        bx, bvx, by, bvy = self._balance
        torques = {}
        for law in self._laws:
            target = law.target
            if law.kind == "foot":  # keep the foot's world pitch: undo the chain's rotation
                tilt = dpitch + sum(s * (q[j] - j0) for j, j0, s in law.chain)
                target -= law.sign * tilt
            tau = law.kp * (target - q[law.joint]) - law.kd * qd[law.joint]
            if law.kind == "hip-pitch":
                tau += law.sign * (
                    g.kp_pitch_Nm_per_rad * dpitch + g.kd_pitch_Nms_per_rad * pitch_rate
                )
            elif law.kind == "foot":
                tau += law.sign * (g.kp_balance_Nm_per_m * bx + g.kd_balance_Nms_per_m * bvx)
            elif law.kind == "knee":
                tau -= law.sign * (g.kp_roll_Nm_per_rad * droll + g.kd_roll_Nms_per_rad * roll_rate)
            elif law.kind == "hip-roll":
                tau += law.sign * (g.kp_lateral_Nm_per_m * by + g.kd_lateral_Nms_per_m * bvy)
            torques[law.name] = self._port.robot_torque_of(law.name, tau / law.gear)
        return torques
