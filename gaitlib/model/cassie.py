"""The Cassie design model as Pinocchio models, with names, limits and coordinate conversions.

Two generalized-coordinate layouts are used:

* **Pinocchio layout** (``nq = 21``, ``nv = 20``): a free-flyer base (position [m] in the world,
  quaternion ``x y z w``; velocity linear then angular, both in the *pelvis* frame), then the 14
  leg joints in URDF order. Library files store this layout.
* **Euler layout** (``n = 20`` for both q and v): the base as six 1-DoF joints ``x, y, z`` in the
  world, then ``yaw, pitch, roll`` (Z-Y-X Euler angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``), then
  the same 14 joints; here ``v = dq/dt``. The optimizer works in this layout because it needs no
  quaternion normalisation. :meth:`CassieModel.to_pinocchio_state` converts.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaitlib.errors import ModelError, UnknownNameError
from gaitlib.model.description import ModelDescription, check_against_urdf, load_description
from gaitlib.model.source import generated_model_dir, sha256_of

BASE_COORDINATES = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch", "base_roll")
N_BASE = 6


def euler_root_joint() -> pin.JointModelComposite:
    """The six-joint base of the Euler layout as a Pinocchio composite joint."""
    root = pin.JointModelComposite()
    for joint in (
        pin.JointModelPX(),
        pin.JointModelPY(),
        pin.JointModelPZ(),
        pin.JointModelRZ(),
        pin.JointModelRY(),
        pin.JointModelRX(),
    ):
        root.addJoint(joint)
    return root


def rotation_from_euler(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cy, sy, cp, sp, cr, sr = (
        np.cos(yaw),
        np.sin(yaw),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(roll),
        np.sin(roll),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def euler_from_rotation(R: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (yaw, pitch, roll) [rad] of a rotation matrix."""
    pitch = float(np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])))
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    roll = float(np.arctan2(R[2, 1], R[2, 2]))
    return yaw, pitch, roll


def euler_rate_matrix(pitch: float, roll: float) -> np.ndarray:
    """``E`` with ``omega_body = E @ (yaw_rate, pitch_rate, roll_rate)`` for ``Rz Ry Rx``."""
    cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    return np.array([[-sp, 0.0, 1.0], [cp * sr, cr, 0.0], [cp * cr, -sr, 0.0]])


@dataclass(frozen=True)
class JointInfo:
    """One leg joint: name, index in the Euler layout, limits."""

    name: str
    index: int  # index in the Euler q / v (and Pinocchio v); Pinocchio q index is index + 1
    lower: float
    upper: float
    velocity_limit: float
    effort_limit: float


class CassieModel:
    """The Cassie design model: description, Pinocchio models (both layouts), names.

    Use :func:`load_cassie` to get the cached default instance.
    """

    def __init__(self, model_dir: Path | str | None = None) -> None:
        model_dir = Path(model_dir) if model_dir is not None else generated_model_dir()
        self.description: ModelDescription = load_description(model_dir / "cassie.toml")
        self.urdf_path = self.description.urdf_path
        if not self.urdf_path.is_file():
            raise ModelError("the URDF named by the description does not exist", self.urdf_path)
        self.urdf_sha256 = sha256_of(self.urdf_path)
        if self.urdf_sha256 != self.description.urdf_sha256:
            raise ModelError(
                f"URDF sha256 {self.urdf_sha256[:12]}… differs from the description's "
                f"{self.description.urdf_sha256[:12]}…; regenerate both with "
                "`gaitlib model convert`",
                self.description.path,
                "model.urdf_sha256",
            )
        try:
            self.pinocchio = pin.buildModelFromUrdf(str(self.urdf_path), pin.JointModelFreeFlyer())
            self.pinocchio_euler = pin.buildModelFromUrdf(str(self.urdf_path), euler_root_joint())
        except Exception as err:  # Pinocchio raises plain RuntimeError/ValueError
            raise ModelError(f"Pinocchio cannot load the URDF ({err})", self.urdf_path) from err
        model = self.pinocchio
        self.joint_names: tuple[str, ...] = tuple(model.names[i] for i in range(2, model.njoints))
        frame_names = {f.name for f in model.frames}
        check_against_urdf(self.description, set(self.joint_names), frame_names)
        self.joints: dict[str, JointInfo] = {}
        for i, name in enumerate(self.joint_names):
            jid = model.getJointId(name)
            iq = model.idx_qs[jid]
            self.joints[name] = JointInfo(
                name=name,
                index=N_BASE + i,
                lower=float(model.lowerPositionLimit[iq]),
                upper=float(model.upperPositionLimit[iq]),
                velocity_limit=float(model.velocityLimit[model.idx_vs[jid]]),
                effort_limit=float(model.effortLimit[model.idx_vs[jid]]),
            )
        self.coordinate_names: tuple[str, ...] = BASE_COORDINATES + self.joint_names
        self.actuator_names: tuple[str, ...] = self.description.actuator_names
        self.actuator_indices = np.array([self.joints[n].index for n in self.actuator_names])
        armature = np.zeros(model.nv)
        for actuator in self.description.actuators:
            armature[self.joints[actuator.joint].index] = actuator.armature_kgm2
        self.armature = armature
        model.armature = armature.copy()
        self.pinocchio_euler.armature = armature.copy()
        self.total_mass = float(pin.computeTotalMass(model))

    # --- names -----------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Configuration size in the Pinocchio layout (21)."""
        return self.pinocchio.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (20)."""
        return self.pinocchio.nv

    def index(self, coordinate: str) -> int:
        """Index of a coordinate (``base_*`` or a joint name) in the Euler layout."""
        try:
            return self.coordinate_names.index(coordinate)
        except ValueError:
            raise UnknownNameError(
                f"unknown coordinate {coordinate!r}; known: {', '.join(self.coordinate_names)}",
                self.urdf_path,
                "joint",
            ) from None

    def frame_id(self, name: str) -> int:
        if not self.pinocchio.existFrame(name):
            raise UnknownNameError(f"unknown frame {name!r}", self.urdf_path, "frame")
        return self.pinocchio.getFrameId(name)

    def input_matrix(self) -> np.ndarray:
        """``B`` (nv × n_act): joint torques from actuator torques, ``tau_joint = B @ u``."""
        B = np.zeros((self.nv, len(self.actuator_names)))
        B[self.actuator_indices, np.arange(len(self.actuator_names))] = 1.0
        return B

    def torque_limits(self) -> np.ndarray:
        """Joint-side torque limits [N·m] in actuator order."""
        return np.array([self.joints[n].effort_limit for n in self.actuator_names])

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint limits [rad] of the 14 leg joints, in coordinate order."""
        lower = np.array([self.joints[n].lower for n in self.joint_names])
        upper = np.array([self.joints[n].upper for n in self.joint_names])
        return lower, upper

    # --- coordinate conversions ------------------------------------------------------------
    def to_pinocchio_q(self, q_euler: np.ndarray) -> np.ndarray:
        """Euler-layout configuration(s) (..., 20) to the Pinocchio layout (..., 21)."""
        q_euler = np.asarray(q_euler, dtype=float)
        if q_euler.ndim == 2:
            return np.stack([self.to_pinocchio_q(row) for row in q_euler])
        R = rotation_from_euler(q_euler[3], q_euler[4], q_euler[5])
        quat = pin.Quaternion(R).coeffs()  # x y z w
        return np.concatenate([q_euler[:3], quat, q_euler[N_BASE:]])

    def to_euler_q(self, q_pin: np.ndarray) -> np.ndarray:
        """Pinocchio-layout configuration(s) (..., 21) to the Euler layout (..., 20)."""
        q_pin = np.asarray(q_pin, dtype=float)
        if q_pin.ndim == 2:
            return np.stack([self.to_euler_q(row) for row in q_pin])
        R = pin.Quaternion(q_pin[6], q_pin[3], q_pin[4], q_pin[5]).normalized().matrix()
        return np.concatenate([q_pin[:3], euler_from_rotation(R), q_pin[7:]])

    def to_pinocchio_state(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Euler-layout samples (N × 20 each) to Pinocchio ``q`` (N × 21), ``v``, ``a`` (N × 20).

        The base velocity becomes the pelvis twist in the pelvis frame,
        ``(R^T dp/dt, E(pitch, roll) d(yaw, pitch, roll)/dt)``, and the base acceleration its
        time derivative, which is what Pinocchio's free-flyer ``a`` is.
        """
        q, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
        qp, vp, ap = [], [], []
        for qk, vk, ak in zip(q, v, a, strict=True):
            yaw, pitch, roll = qk[3:6]
            R = rotation_from_euler(yaw, pitch, roll)
            E = euler_rate_matrix(pitch, roll)
            omega = E @ vk[3:6]
            lin = R.T @ vk[:3]
            # d/dt E: differentiate numerically-exact via its analytic partials.
            cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
            dp, dr = vk[4], vk[5]
            dE = np.array(
                [
                    [-cp * dp, 0.0, 0.0],
                    [-sp * sr * dp + cp * cr * dr, -sr * dr, 0.0],
                    [-sp * cr * dp - cp * sr * dr, -cr * dr, 0.0],
                ]
            )
            domega = E @ ak[3:6] + dE @ vk[3:6]
            # d/dt (R^T p_dot) = R^T p_ddot - omega x (R^T p_dot)
            dlin = R.T @ ak[:3] - np.cross(omega, lin)
            qp.append(self.to_pinocchio_q(qk))
            vp.append(np.concatenate([lin, omega, vk[N_BASE:]]))
            ap.append(np.concatenate([dlin, domega, ak[N_BASE:]]))
        return np.array(qp), np.array(vp), np.array(ap)

    # --- poses -----------------------------------------------------------------------------
    def standing_configuration_srdf(self) -> np.ndarray:
        """The SRDF standing pose in the Euler layout, as stored (not on the constraints)."""
        q_pin = pin.neutral(self.pinocchio)
        q_pin[:7] = self.description.standing_base
        for name, value in self.description.standing_joints.items():
            q_pin[self.joints[name].index + 1] = value
        return self.to_euler_q(q_pin)


@cache
def load_cassie(model_dir: str | None = None) -> CassieModel:
    """The Cassie design model (cached per folder; the default is the shipped model)."""
    return CassieModel(model_dir)


def internal_constraint_residual(
    robot: CassieModel, q: np.ndarray, model: pin.Model | None = None, data: pin.Data | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Spring/closure residual (4,) and Jacobian (4 × nv) with Pinocchio numerics.

    Rows per leg (left, right): knee spring ``shin = 0`` [rad]; achilles rod
    ``|p_a - p_b| - L`` [m]. ``model`` is either layout's Pinocchio model (default: the Euler
    layout, ``robot.pinocchio_euler``; the verifier passes the free-flyer ``robot.pinocchio``).
    This is the numerical twin of
    :attr:`gaitlib.model.symbolic.SymbolicModel.internal_constraints`.
    """
    model = model if model is not None else robot.pinocchio_euler
    data = data if data is not None else model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rows, jac = [], []
    for side in ("left", "right"):
        jid = model.getJointId(f"{side}-shin")
        rows.append(q[model.idx_qs[jid]])
        row = np.zeros(model.nv)
        row[model.idx_vs[jid]] = 1.0
        jac.append(row)
        closure = next(c for c in robot.description.closures if c.name.startswith(side))
        ia, ib = model.getFrameId(closure.frame_a), model.getFrameId(closure.frame_b)
        d = data.oMf[ia].translation - data.oMf[ib].translation
        dist = float(np.linalg.norm(d))
        Ja = pin.getFrameJacobian(model, data, ia, pin.LOCAL_WORLD_ALIGNED)[:3]
        Jb = pin.getFrameJacobian(model, data, ib, pin.LOCAL_WORLD_ALIGNED)[:3]
        rows.append(dist - closure.length_m)
        jac.append(d @ (Ja - Jb) / dist)
    return np.array(rows), np.array(jac)


def standing_configuration(
    robot: CassieModel, tol: float = 1e-12, max_iter: int = 50
) -> np.ndarray:
    """The SRDF standing pose projected onto the design model's constraints (Euler layout).

    Starting from the SRDF pose (base moved so that the feet are centred on the world origin),
    Gauss-Newton steps of minimum norm in the pelvis height and the leg joints (the pelvis
    orientation is kept) enforce: knee springs locked, achilles closures, and the toe and heel
    points of both feet on the ground plane ``z = 0``.

    Raises:
        ModelError: the projection does not converge.
    """
    model = robot.pinocchio_euler
    data = model.createData()
    q = robot.standing_configuration_srdf()
    points = [
        model.getFrameId(name)
        for side in ("left", "right")
        for name in (
            robot.description.contact(side).toe_frame,
            robot.description.contact(side).heel_frame,
        )
    ]
    pin.framesForwardKinematics(model, data, q)
    centre = np.mean([data.oMf[i].translation for i in points], axis=0)
    q[0:2] -= centre[0:2]
    free = np.r_[2, np.arange(N_BASE, robot.nv)]  # pelvis height and the leg joints
    for _ in range(max_iter):
        r_int, J_int = internal_constraint_residual(robot, q)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        r_feet = np.array([data.oMf[i].translation[2] for i in points])
        J_feet = np.array(
            [pin.getFrameJacobian(model, data, i, pin.LOCAL_WORLD_ALIGNED)[2] for i in points]
        )
        r = np.concatenate([r_int, r_feet])
        if np.abs(r).max() < tol:
            return q
        J = np.vstack([J_int, J_feet])[:, free]
        q[free] -= np.linalg.lstsq(J, r, rcond=None)[0]
    raise ModelError(f"standing pose projection did not converge (residual {np.abs(r).max():.2e})")
