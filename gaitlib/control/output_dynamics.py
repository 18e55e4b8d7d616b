"""The nine outputs ``y = h(q)`` and their constrained dynamics ``ÿ = A u + b`` on the design model.

Outputs (the order of the library's ``output_names``; world axes; "stance"/"swing" per
domain), re-implemented numerically with Pinocchio so that the controller needs no optimizer:

====  =====================  ==============================================================
 #    name                   definition
====  =====================  ==============================================================
 0    ``pelvis_roll``        base roll angle (Z-Y-X Euler) [rad]
 1    ``pelvis_pitch``       base pitch angle [rad]
 2    ``stance_hip_yaw``     stance hip-yaw joint [rad]
 3    ``swing_hip_yaw``      swing hip-yaw joint [rad]
 4    ``com_height``         CoM z − stance contact point z [m]
 5-7  ``swing_foot_x/y/z``   swing − stance contact point [m]
 8    ``swing_foot_pitch``   atan2(x_z, |x_xy|) of the swing contact frame's x axis [rad]
====  =====================  ==============================================================

Dynamics. In single support the design model obeys ``M q̈ + h = B u + J_cᵀ λ`` with nine
holonomic constraints ``J_c q̈ + J̇_c q̇ = 0``: the stance foot's line contact (3 translations,
pitch and yaw of the contact frame; roll about the sole line is free), the two knee springs
held at their deflection (``shin`` rate 0) and the two achilles closures (rigid heel spring).
Eliminating λ gives the constrained acceleration

    q̈ = P M⁻¹ (B u − h) − M⁻¹ J_cᵀ K⁻¹ J̇_c q̇,    K = J_c M⁻¹ J_cᵀ,  P = I − M⁻¹ J_cᵀ K⁻¹ J_c

and the outputs' ``ÿ = J_y q̈ + J̇_y q̇ = A u + b``. :meth:`OutputDynamics.solve_inputs` inverts
that map for the nine actuators other than the stance toe, whose torque is given (the MPC's).
The drift terms ``J̇ q̇`` are exact for the contact point, the swing point, the CoM and the
closures (Pinocchio's classical accelerations at zero joint acceleration) and for the swing
pitch; the pelvis Euler-angle rows leave out the small ``d(E⁻¹)/dt ω`` term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from gaitlib.model.cassie import CassieModel, euler_from_rotation
from gaitlib.model.outputs import N_OUTPUTS, OUTPUT_NAMES

__all__ = ["N_OUTPUTS", "OUTPUT_NAMES", "OutputDynamics", "OutputState"]

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_STANCE_ROWS = [0, 1, 2, 4, 5]  # contact frame: x, y, z translation; pitch, yaw rotation


@dataclass(frozen=True, eq=False)
class OutputState:
    """Outputs and their constrained dynamics at one state.

    Attributes:
        y: Outputs h(q) (9,) [rad, m].
        dy: Output rates J_y v (9,).
        J: Output Jacobian ∂h/∂q in Pinocchio velocity coordinates (9 × 20).
        drift: J̇_y v (9,).
        joint_map: ∂q/∂q_a (20 × 10) of the stance-fixed robot: how the generalized velocity
            follows the actuator joints when the stance foot is fully fixed (roll included),
            the springs and closures hold and the stance toe is still (its column is zero).
        free_columns: The nine actuator columns of ``joint_map`` other than the stance toe.
        stance_point_velocity_world_mps: Velocity of the stance contact point (3,) [m/s]: the
            surface's velocity on a treadmill or walkway while the foot does not slip.
        stance_sole_low_m: World z of the lower of the stance sole's toe and heel points [m].
        swing_sole_low_m: The same for the swing sole [m].
        A: ∂ÿ/∂u (9 × 10), actuator order of the design model (``None`` without dynamics).
        b: ÿ at u = 0 (9,) (``None`` without dynamics).
        stance_point_world_m: Stance contact point (3,) [m].
        swing_point_world_m: Swing contact point (3,) [m].
        stance_rotation: Stance contact frame orientation in the world (3 × 3).
        com_world_m: Centre of mass (3,) [m].
        stance_pitch_rate_radps: Stance contact frame's angular rate about its y axis [rad/s].
    """

    y: np.ndarray
    dy: np.ndarray
    J: np.ndarray
    drift: np.ndarray
    joint_map: np.ndarray
    free_columns: list[int]
    stance_point_velocity_world_mps: np.ndarray
    stance_sole_low_m: float
    swing_sole_low_m: float
    A: np.ndarray | None
    b: np.ndarray | None
    stance_point_world_m: np.ndarray
    swing_point_world_m: np.ndarray
    stance_rotation: np.ndarray
    com_world_m: np.ndarray
    stance_pitch_rate_radps: float = 0.0


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for 3-vectors (np.cross costs ~10 µs per call)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


class OutputDynamics:
    """Evaluates :class:`OutputState` for either stance foot (build once, call every tick).

    Args:
        robot: The design model (its Pinocchio free-flyer model, with armature).
    """

    def __init__(self, robot: CassieModel) -> None:
        self.robot = robot
        self.model = robot.pinocchio
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.actuator_indices = np.asarray(robot.actuator_indices, dtype=int)
        self._zero = np.zeros(self.nv)
        self._diagonal = np.diag_indices(self.nv)
        self._contact = {
            side: self.model.getFrameId(robot.description.contact(side).frame)
            for side in ("left", "right")
        }
        self._sole = {
            side: tuple(
                self.model.getFrameId(name)
                for name in (
                    robot.description.contact(side).toe_frame,
                    robot.description.contact(side).heel_frame,
                )
            )
            for side in ("left", "right")
        }
        self._hip_yaw = {side: robot.index(f"{side}-hip-yaw") for side in ("left", "right")}
        self._shin = [robot.index(f"{side}-shin") for side in ("left", "right")]
        self._closures = [
            (self.model.getFrameId(c.frame_a), self.model.getFrameId(c.frame_b))
            for c in robot.description.closures
        ]
        act = self.actuator_indices
        self._map_indices = {}
        for side in ("left", "right"):
            toe = robot.index(f"{side}-foot")
            free = [int(i) for i in act if i != toe]
            dependent = [i for i in range(self.nv) if i not in free]  # base, springs, tarsi, toe
            columns = [int(np.flatnonzero(act == i)[0]) for i in free]
            self._map_indices[side] = (toe, free, dependent, columns)

    def frame_point(self, side: str) -> int:
        """Pinocchio frame id of ``side``'s contact frame."""
        return self._contact[side]

    def evaluate(
        self, q: np.ndarray, v: np.ndarray, stance: str, dynamics: bool = True
    ) -> OutputState:
        """Outputs, rates and ``ÿ = A u + b`` with ``stance`` (``"left"``/``"right"``) down.

        With ``dynamics=False`` the mass matrix is not formed and ``A``, ``b`` are ``None``
        (what the joint-PD tracking needs, at about half the cost).
        """
        model, data = self.model, self.data
        swing = "left" if stance == "right" else "right"
        fs, fw = self._contact[stance], self._contact[swing]
        if dynamics:
            pin.computeAllTerms(model, data, q, v)  # nle, joint Jacobians, Jcom (and M)
            h = data.nle.copy()
        else:
            pin.computeJointJacobians(model, data, q)
            pin.jacobianCenterOfMass(model, data, False)  # from the joint Jacobians just computed
        Jcom = data.Jcom.copy()
        com = data.com[0].copy()
        pin.updateFramePlacements(model, data)
        Js_local = pin.getFrameJacobian(model, data, fs, _LOCAL)
        Js_world = pin.getFrameJacobian(model, data, fs, _WORLD)
        Jw_world = pin.getFrameJacobian(model, data, fw, _WORLD)
        closure_J, closure_geom = [], []
        for fa, fb in self._closures:
            d = data.oMf[fa].translation - data.oMf[fb].translation
            Ja = pin.getFrameJacobian(model, data, fa, _WORLD)[:3]
            Jb = pin.getFrameJacobian(model, data, fb, _WORLD)[:3]
            closure_J.append(Ja - Jb)
            closure_geom.append(d)
        p_st = data.oMf[fs].translation.copy()
        p_sw = data.oMf[fw].translation.copy()
        R_st = data.oMf[fs].rotation.copy()
        x_sw = data.oMf[fw].rotation[:, 0].copy()

        if dynamics:
            acc_st_local, acc_st, acc_sw, acc_sw_angular, closure_drift, acom = self._drifts(
                q, v, fs, fw, closure_geom, closure_J
            )
        else:  # the drift terms only enter ÿ = A u + b
            acc_st_local = pin.Motion.Zero()
            acc_st = acc_sw = acc_sw_angular = acom = np.zeros(3)
            closure_drift = [0.0, 0.0]

        # Constraints J_c (9 × nv) and their drift.
        nv = self.nv
        Jc = np.zeros((9, nv))
        drift_c = np.zeros(9)
        Jc[0:5] = Js_local[_STANCE_ROWS]
        drift_c[0:3] = acc_st_local.linear
        drift_c[3:5] = acc_st_local.angular[1:3]
        for k, (i, d, Jab) in enumerate(zip(self._shin, closure_geom, closure_J, strict=True)):
            Jc[5 + 2 * k, i] = 1.0
            Jc[6 + 2 * k] = d @ Jab / math.sqrt(d @ d)
            drift_c[6 + 2 * k] = closure_drift[k]

        # Outputs, Jacobian J_y (9 × nv) and drift.
        R_base = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
        _, pitch, roll = euler_from_rotation(R_base)
        cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        # (yaw, pitch, roll) rates from the body ω: the inverse of E(pitch, roll), closed form.
        E_inv = np.array(
            [
                [0.0, sr / cp, cr / cp],
                [0.0, cr, -sr],
                [1.0, sp * sr / cp, sp * cr / cp],
            ]
        )
        Jy = np.zeros((9, nv))
        drift_y = np.zeros(9)
        Jy[0, 3:6] = E_inv[2]
        Jy[1, 3:6] = E_inv[1]
        Jy[2, self._hip_yaw[stance]] = 1.0
        Jy[3, self._hip_yaw[swing]] = 1.0
        Jy[4] = Jcom[2] - Js_world[2]
        drift_y[4] = acom[2] - acc_st[2]
        Jy[5:8] = Jw_world[:3] - Js_world[:3]
        drift_y[5:8] = acc_sw - acc_st
        c_sw = math.hypot(x_sw[0], x_sw[1])
        swing_pitch = math.atan2(x_sw[2], c_sw)
        lever = np.array([x_sw[1], -x_sw[0], 0.0])  # x_sw × e_z
        Jy[8] = lever @ Jw_world[3:6] / c_sw
        omega_sw = Jw_world[3:6] @ v
        pitch_rate = float(Jy[8] @ v)
        alpha_sw = acc_sw_angular
        wx = _cross(omega_sw, x_sw)
        ddxz = float(
            alpha_sw[0] * x_sw[1]
            - alpha_sw[1] * x_sw[0]
            + omega_sw[0] * wx[1]
            - omega_sw[1] * wx[0]
        )
        drift_y[8] = (ddxz + math.sin(swing_pitch) * pitch_rate**2) / c_sw
        y = np.array(
            [
                roll,
                pitch,
                q[self._hip_yaw[stance] + 1],
                q[self._hip_yaw[swing] + 1],
                com[2] - p_st[2],
                *(p_sw - p_st),
                swing_pitch,
            ]
        )

        joint_map = self._joint_map(Js_local, Jc, stance)
        common = {
            "y": y,
            "dy": Jy @ v,
            "J": Jy,
            "drift": drift_y,
            "joint_map": joint_map,
            "free_columns": self._map_indices[stance][3],
            "stance_point_velocity_world_mps": Js_world[:3] @ v,
            "stance_sole_low_m": min(data.oMf[f].translation[2] for f in self._sole[stance]),
            "swing_sole_low_m": min(data.oMf[f].translation[2] for f in self._sole[swing]),
            "stance_point_world_m": p_st,
            "swing_point_world_m": p_sw,
            "stance_rotation": R_st,
            "com_world_m": com,
            "stance_pitch_rate_radps": float(Js_local[4] @ v),
        }
        if not dynamics:
            return OutputState(A=None, b=None, **common)
        # Constrained dynamics. M⁻¹ from Pinocchio (upper triangle; armature included), 20 µs
        # against 43 µs for a NumPy Cholesky factorization and inverse.
        upper = np.triu(pin.computeMinverse(model, data, q))
        Minv = upper + upper.T
        Minv[self._diagonal] -= upper[self._diagonal]
        MJ = Minv @ Jc.T
        K = Jc @ MJ
        K_inv_Jc = np.linalg.solve(K, np.hstack([Jc @ Minv, drift_c[:, None]]))
        PMinv = Minv - MJ @ K_inv_Jc[:, :nv]
        JyPMinv = Jy @ PMinv
        A = JyPMinv[:, self.actuator_indices]
        b = -JyPMinv @ h - Jy @ (MJ @ K_inv_Jc[:, nv]) + drift_y
        return OutputState(A=A, b=b, **common)

    def _drifts(self, q, v, fs, fw, closure_geom, closure_J):
        """Classical accelerations at q̈ = 0: the J̇ v terms of the constraints and outputs."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v, self._zero)
        pin.updateFramePlacements(model, data)
        acc_st_local = pin.getFrameClassicalAcceleration(model, data, fs, _LOCAL)
        acc_st = pin.getFrameClassicalAcceleration(model, data, fs, _WORLD).linear
        acc_sw = pin.getFrameClassicalAcceleration(model, data, fw, _WORLD)
        closure_drift = []
        for (fa, fb), d, Jab in zip(self._closures, closure_geom, closure_J, strict=True):
            dd = Jab @ v
            a_rel = (
                pin.getFrameClassicalAcceleration(model, data, fa, _WORLD).linear
                - pin.getFrameClassicalAcceleration(model, data, fb, _WORLD).linear
            )
            n = float(np.linalg.norm(d))
            closure_drift.append((d @ a_rel + dd @ dd - (d @ dd) ** 2 / n**2) / n)
        pin.centerOfMass(model, data, q, v, self._zero)
        acom = data.acom[0].copy()
        return acc_st_local, acc_st, acc_sw.linear, acc_sw.angular, closure_drift, acom

    def _joint_map(self, Js_local: np.ndarray, Jc: np.ndarray, stance: str) -> np.ndarray:
        """∂q/∂q_a with the stance foot fixed (6 rows), springs, closures, stance toe still."""
        toe, free, dependent, columns = self._map_indices[stance]
        rows = np.empty((11, self.nv))
        rows[0] = Js_local[3]
        rows[1:10] = Jc
        rows[10] = 0.0
        rows[10, toe] = 1.0
        N = np.zeros((self.nv, len(self.actuator_indices)))
        N[free, columns] = 1.0
        block = np.linalg.solve(rows[:, dependent], rows[:, free])
        N[dependent] = 0.0
        N[np.asarray(dependent)[:, None], np.asarray(columns)[None, :]] = -block
        return N

    @staticmethod
    def joint_corrections(
        out: OutputState, error: np.ndarray, rate_error: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Actuator-joint position and rate changes (10,) that cancel the output errors.

        One Newton step of inverse kinematics with the stance foot fixed: ``δy = J_y N δq_a``
        (9 × 9 on the nine joints other than the stance toe) solved for ``δy = −error``.
        """
        free = out.free_columns
        JN = out.J @ out.joint_map[:, free]
        rhs = np.empty((len(error), 2))
        rhs[:, 0], rhs[:, 1] = error, rate_error
        sol = np.linalg.solve(JN, -rhs)
        dq = np.zeros(out.joint_map.shape[1])
        dv = np.zeros_like(dq)
        dq[free], dv[free] = sol[:, 0], sol[:, 1]
        return dq, dv

    @staticmethod
    def solve_inputs(
        out: OutputState,
        ydd_desired: np.ndarray,
        fixed_index: int,
        fixed_value: float,
        reference: np.ndarray | None = None,
        damping: float = 0.0,
    ) -> np.ndarray:
        """Actuator torques (10,) [N·m] giving ``ÿ = ydd_desired`` with one input fixed.

        With ``damping`` λ > 0 the nine free torques minimise
        ``|A u − r|² + λ² |u − u_ref|²`` instead (damped least squares about ``reference``,
        default zero): near a singular ``A`` the torques then stay near the reference instead
        of switching between the limits.

        Args:
            out: The state's output dynamics.
            ydd_desired: Desired output accelerations (9,).
            fixed_index: Actuator index (design order) whose torque is given: the stance toe.
            fixed_value: Its joint torque [N·m].
            reference: Torques to stay near when damped (10,) [N·m].
            damping: λ [(output acceleration unit)/(N·m)].
        """
        n = out.A.shape[1]
        free = [i for i in range(n) if i != fixed_index]
        rhs = ydd_desired - out.b - out.A[:, fixed_index] * fixed_value
        A = out.A[:, free]
        u = np.empty(n)
        if damping > 0.0:
            u_ref = np.zeros(len(free)) if reference is None else np.asarray(reference)[free]
            H = A.T @ A + damping**2 * np.eye(len(free))
            u[free] = u_ref + np.linalg.solve(H, A.T @ (rhs - A @ u_ref))
        else:
            u[free] = np.linalg.solve(A, rhs)
        u[fixed_index] = fixed_value
        return u
