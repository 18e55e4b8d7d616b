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

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from gaitlib.control.output_inversion import joint_corrections, solve_inputs
from gaitlib.control.output_state import OutputState, StanceJointMap
from gaitlib.errors import ModelError
from gaitlib.model.cassie import CassieModel
from gaitlib.model.outputs import N_OUTPUTS, OUTPUT_NAMES
from gaitlib.side import SIDES, Side

__all__ = ["N_OUTPUTS", "OUTPUT_NAMES", "OutputDynamics", "OutputState", "StanceJointMap"]

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_gesv = lapack.dgesv  # LU solve without numpy.linalg.solve's ~8 µs of checks

# One matrix W (20 × nv) holds every Jacobian row of a tick, with its drift J̇ v alongside:
#   0       stance contact frame roll (free in single support; fixed for the joint map)
#   1-5     stance contact: x, y, z translation, pitch, yaw rotation (local frame)   ┐
#   6-9     shin rates (left, right), closure distances (left, right)                ┘ J_c
#   10      stance toe (held still for the joint map)
#   11-19   the nine outputs: J_y
_ROLL, _CONSTRAINTS, _TOE, _OUTPUTS = 0, slice(1, 10), 10, slice(11, 20)
_STANCE_LOCAL_ROWS = np.array([3, 0, 1, 2, 4, 5])  # frame Jacobian rows into W[0:6]


class _Side:
    """Frame ids, coordinate indices and constant matrix entries of one stance foot."""

    def __init__(self, owner: OutputDynamics, robot: CassieModel, stance: Side) -> None:
        nv, act = owner.nv, owner.actuator_indices
        swing = stance.other
        self.stance_frame = owner._contact[stance]
        self.swing_frame = owner._contact[swing]
        # Toe and heel points in their contact frame (same body): z = p_z + R[2] @ offsets.
        self.stance_sole = owner._sole_offsets[stance]
        self.swing_sole = owner._sole_offsets[swing]
        self.stance_yaw_q = owner._hip_yaw[stance] + 1
        self.swing_yaw_q = owner._hip_yaw[swing] + 1
        toe = robot.index(stance.joint("foot"))
        self.joint_map = StanceJointMap(nv, act, toe)
        # The tick's Jacobian rows W (layout at the top of the module), constant entries set.
        rows = np.zeros((20, nv))
        for k, shin in enumerate(owner._shin):
            rows[6 + k, shin] = 1.0
        rows[10, toe] = 1.0
        rows[13, owner._hip_yaw[stance]] = 1.0
        rows[14, owner._hip_yaw[swing]] = 1.0
        self.rows = rows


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
        contacts = {side: robot.description.contact(side.value) for side in SIDES}
        self._contact = {side: self.model.getFrameId(c.frame) for side, c in contacts.items()}
        self._sole = {
            side: (self.model.getFrameId(c.toe_frame), self.model.getFrameId(c.heel_frame))
            for side, c in contacts.items()
        }
        self._sole_offsets = {side: self._sole_points(side) for side in SIDES}
        self._hip_yaw = {side: robot.index(side.joint("hip-yaw")) for side in SIDES}
        self._shin = [robot.index(side.joint("shin")) for side in SIDES]
        self._closures = [
            (self.model.getFrameId(c.frame_a), self.model.getFrameId(c.frame_b))
            for c in robot.description.closures
        ]
        self._sides = {side: _Side(self, robot, side) for side in SIDES}
        self._sides.update({side.value: self._sides[side] for side in SIDES})  # Side or str
        # [B | −h] (nv × (n_u + 1)): the actuator selection and a column for the bias forces.
        n_u = len(self.actuator_indices)
        self._inputs = np.zeros((self.nv, n_u + 1))
        self._inputs[self.actuator_indices, np.arange(n_u)] = 1.0
        self._minv_symmetric = self._check_minverse_symmetric()

    def _sole_points(self, side: Side) -> np.ndarray:
        """Toe and heel points (columns, 3 × 2) in ``side``'s contact frame [m]."""
        frames = self.model.frames
        contact = frames[self._contact[side]]
        points = []
        for f in self._sole[side]:
            if frames[f].parentJoint != contact.parentJoint:
                raise ModelError(
                    f"sole point frame {frames[f].name!r} is not on the body of the contact "
                    f"frame {contact.name!r}; the sole heights assume it is",
                    field=frames[f].name,
                )
            points.append(contact.placement.actInv(frames[f].placement).translation)
        return np.column_stack(points)

    def _check_minverse_symmetric(self) -> bool:
        """Whether ``pin.computeMinverse`` returns the full matrix (it fills only the upper
        triangle in some Pinocchio versions; then the lower one is mirrored per call)."""
        Minv = pin.computeMinverse(self.model, self.model.createData(), pin.neutral(self.model))
        return bool(np.array_equal(Minv, Minv.T))

    def frame_point(self, side: Side | str) -> int:
        """Pinocchio frame id of ``side``'s contact frame."""
        return self._contact[Side.of(side)]

    def evaluate(
        self, q: np.ndarray, v: np.ndarray, stance: Side | str, dynamics: bool = True
    ) -> OutputState:
        """Outputs, rates and ``ÿ = A u + b`` with ``stance`` (a :class:`Side` or its value) down.

        With ``dynamics=False`` the mass matrix is not formed and ``A``, ``b`` are ``None``
        (what the joint-PD tracking needs, at about half the cost).
        """
        model, data, side = self.model, self.data, self._sides[stance]
        fs, fw = side.stance_frame, side.swing_frame
        if dynamics:
            pin.nonLinearEffects(model, data, q, v)
            np.negative(data.nle, out=self._inputs[:, -1])
        pin.computeJointJacobians(model, data, q)
        pin.jacobianCenterOfMass(model, data, False)  # from the joint Jacobians just computed
        pin.updateFramePlacements(model, data)
        Js_local = pin.getFrameJacobian(model, data, fs, _LOCAL)
        Js_world = pin.getFrameJacobian(model, data, fs, _WORLD)
        Jw_world = pin.getFrameJacobian(model, data, fw, _WORLD)
        W = side.rows.copy()  # layout at the top of the module; J_y is returned as a view
        Js_local.take(_STANCE_LOCAL_ROWS, axis=0, out=W[0:6], mode="clip")
        np.subtract(data.Jcom[2], Js_world[2], out=W[15])
        np.subtract(Jw_world[:3], Js_world[:3], out=W[16:19])
        oMf = data.oMf
        com = data.com[0].copy()
        stance_pose, swing_pose = oMf[fs], oMf[fw]
        p_st = stance_pose.translation.copy()
        p_sw = swing_pose.translation.copy()
        R_st = stance_pose.rotation.copy()
        R_sw = swing_pose.rotation  # a view: read before the next Pinocchio call
        x0, x1, x2 = R_sw[:, 0].tolist()
        stance_low = p_st[2] + min((R_st[2] @ side.stance_sole).tolist())
        swing_low = p_sw[2] + min((R_sw[2] @ side.swing_sole).tolist())
        # Closures: distance rows d·(J_a − J_b)/|d|, both from one product.
        Jab = np.empty((6, self.nv))
        unit = np.zeros((2, 6))
        geometry = []
        for k, (fa, fb) in enumerate(self._closures):
            np.subtract(
                pin.getFrameJacobian(model, data, fa, _WORLD)[:3],
                pin.getFrameJacobian(model, data, fb, _WORLD)[:3],
                out=Jab[3 * k : 3 * k + 3],
            )
            ax, ay, az = oMf[fa].translation.tolist()
            bx, by, bz = oMf[fb].translation.tolist()
            d = (ax - bx, ay - by, az - bz)
            n = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            unit[k, 3 * k : 3 * k + 3] = d
            geometry.append((d, n))
        unit[0] /= geometry[0][1]
        unit[1] /= geometry[1][1]
        np.matmul(unit, Jab, out=W[8:10])

        # Pelvis roll and pitch rows: (yaw, pitch, roll) rates from the body ω, closed form.
        qx, qy, qz, qw = q[3:7].tolist()
        norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
        r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
        r10 = 2.0 * (qx * qy + qz * qw)
        r20 = 2.0 * (qx * qz - qy * qw)
        r21 = 2.0 * (qy * qz + qx * qw)
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
        pitch = math.atan2(-r20, math.hypot(r00, r10))
        roll = math.atan2(r21, r22)
        cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        W[11:13, 3:6] = ((1.0, sp * sr / cp, sp * cr / cp), (0.0, cr, -sr))
        # Swing pitch row: (x_sw × e_z)·ω / |x_xy|.
        c_sw = math.hypot(x0, x1)
        swing_pitch = math.atan2(x2, c_sw)
        np.subtract(x1 * Jw_world[3], x0 * Jw_world[4], out=W[19])
        W[19] /= c_sw
        Jy = W[_OUTPUTS]
        dy = Jy @ v
        y = np.array(
            [
                roll,
                pitch,
                q[side.stance_yaw_q],
                q[side.swing_yaw_q],
                com[2] - p_st[2],
                p_sw[0] - p_st[0],
                p_sw[1] - p_st[1],
                p_sw[2] - p_st[2],
                swing_pitch,
            ]
        )

        # Drifts J̇ v (the classical accelerations at q̈ = 0), rows as W; zero without dynamics.
        drift = np.zeros(20)
        a0 = a1 = 0.0  # swing contact frame's angular acceleration at q̈ = 0 (world x, y)
        if dynamics:
            a0, a1 = self._drifts(q, v, side, Jab, geometry, drift)
        # Swing pitch: d²(x_z)/dt² of the contact x axis = (α × x + ω × (ω × x))_z.
        w0, w1, w2 = (Jw_world[3:6] @ v).tolist()
        wx0 = w1 * x2 - w2 * x1
        wx1 = w2 * x0 - w0 * x2
        ddxz = a0 * x1 - a1 * x0 + w0 * wx1 - w1 * wx0
        drift[19] = (ddxz + math.sin(swing_pitch) * float(dy[8]) ** 2) / c_sw
        drift_y = drift[_OUTPUTS]
        momentum = pin.computeCentroidalMomentum(model, data, q, v)  # the ALIP state's

        common = {
            "y": y,
            "dy": dy,
            "J": Jy,
            "drift": drift_y,
            "free_columns": side.joint_map.free_columns,
            "stance_fixed_rows": W[_ROLL : _TOE + 1],
            "joint_map_solver": side.joint_map,
            "stance_point_velocity_world_mps": Js_world[:3] @ v,
            "stance_sole_low_m": stance_low,
            "swing_sole_low_m": swing_low,
            "stance_point_world_m": p_st,
            "swing_point_world_m": p_sw,
            "stance_rotation": R_st,
            "com_world_m": com,
            "stance_pitch_rate_radps": float(Js_local[4] @ v),
            "swing_heading_rad": math.atan2(x1, x0),
            "com_velocity_world_mps": momentum.linear / self.robot.total_mass,
            "angular_momentum_about_com": momentum.angular.copy(),
        }
        if not dynamics:
            return OutputState(A=None, b=None, **common)
        # Constrained dynamics with K = J_c M⁻¹ J_cᵀ: [A | b − drift_y] =
        # J_y M⁻¹ [B | −h] − J_y M⁻¹ J_cᵀ K⁻¹ (J_c M⁻¹ [B | −h] + [0 | drift_c]).
        # M⁻¹ from Pinocchio (armature included), 5 µs against 43 µs for a NumPy Cholesky.
        Minv = pin.computeMinverse(model, data, q)
        if not self._minv_symmetric:
            upper = np.triu(Minv)
            Minv = upper + np.triu(Minv, 1).T
        WM = W @ Minv
        WMJc = WM @ W[_CONSTRAINTS].T  # rows of J_c: K; rows of J_y: J_y M⁻¹ J_cᵀ
        R = WM @ self._inputs
        R[_CONSTRAINTS, -1] += drift[_CONSTRAINTS]
        _, _, Z, info = _gesv(WMJc[_CONSTRAINTS], R[_CONSTRAINTS])
        if info != 0:
            raise np.linalg.LinAlgError("singular constraint matrix J_c M⁻¹ J_cᵀ")
        R = R[_OUTPUTS] - WMJc[_OUTPUTS] @ Z
        return OutputState(A=R[:, :-1], b=R[:, -1] + drift_y, **common)

    def _drifts(self, q, v, side, Jab, geometry, drift) -> tuple[float, float]:
        """Classical accelerations at q̈ = 0: the J̇ v terms of the constraints and of the CoM
        and swing point outputs, written into ``drift`` (the rows of W).

        ``Jab`` stacks the closures' J_a − J_b (6 × nv), ``geometry`` their (d (3 floats), |d|).

        Returns:
            The swing contact frame's angular acceleration about world x and y.
        """
        model, data = self.model, self.data
        fs, fw = side.stance_frame, side.swing_frame
        pin.forwardKinematics(model, data, q, v, self._zero)
        acc_st_local = pin.getFrameClassicalAcceleration(model, data, fs, _LOCAL).vector
        acc_st = pin.getFrameClassicalAcceleration(model, data, fs, _WORLD).linear
        acc_sw = pin.getFrameClassicalAcceleration(model, data, fw, _WORLD).vector
        drift[1:4] = acc_st_local[0:3]
        drift[4:6] = acc_st_local[4:6]
        dd_all = (Jab @ v).tolist()
        for k, ((fa, fb), (d, n)) in enumerate(zip(self._closures, geometry, strict=True)):
            d0, d1, d2 = d
            e0, e1, e2 = dd_all[3 * k : 3 * k + 3]  # d/dt of d
            a0, a1, a2 = (
                pin.getFrameClassicalAcceleration(model, data, fa, _WORLD).linear
                - pin.getFrameClassicalAcceleration(model, data, fb, _WORLD).linear
            ).tolist()
            d_dd = d0 * e0 + d1 * e1 + d2 * e2
            d_a = d0 * a0 + d1 * a1 + d2 * a2
            drift[8 + k] = (d_a + (e0 * e0 + e1 * e1 + e2 * e2) - d_dd * d_dd / (n * n)) / n
        pin.centerOfMass(model, data, pin.ACCELERATION, False)  # from the kinematics above
        drift[15] = data.acom[0][2] - acc_st[2]
        np.subtract(acc_sw[0:3], acc_st, out=drift[16:19])
        return float(acc_sw[3]), float(acc_sw[4])

    joint_corrections = staticmethod(joint_corrections)
    solve_inputs = staticmethod(solve_inputs)
