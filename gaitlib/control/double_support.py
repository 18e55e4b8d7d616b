"""Double-support dynamics for the launch: CoM and pelvis orientation with both feet down.

The simulator starts the robot standing on both feet at rest, far from any point of a
periodic gait, so the walking controller first shifts its weight (:mod:`gaitlib.control.walking`
"launch"). With both feet's line contacts (5 rows each), the two knee springs and the two
achilles closures, 20 − 14 = 6 degrees of freedom remain: the pelvis pose. The six outputs are
the CoM position (world) and the pelvis Z-Y-X Euler angles (roll, pitch, yaw); as in
:mod:`gaitlib.control.output_dynamics`, ``ÿ = A u + b`` with A (6 × 10). Ten actuators for six
outputs: the controller takes the least-norm torques (the internal force between the feet is
whatever that choice gives).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from gaitlib.model.cassie import CassieModel, euler_from_rotation
from gaitlib.side import SIDES

__all__ = ["DoubleSupportDynamics"]

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_FOOT_ROWS = [0, 1, 2, 4, 5]


class DoubleSupportDynamics:
    """``y = (CoM x, y, z [m], roll, pitch, yaw [rad])`` and ``ÿ = A u + b``, both feet down.

    Args:
        robot: The design model.
    """

    def __init__(self, robot: CassieModel) -> None:
        self.model = robot.pinocchio
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.actuator_indices = np.asarray(robot.actuator_indices, dtype=int)
        self._feet = [
            self.model.getFrameId(robot.description.contact(side.value).frame) for side in SIDES
        ]
        self._shin = [robot.index(side.joint("shin")) for side in SIDES]
        self._closures = [
            (self.model.getFrameId(c.frame_a), self.model.getFrameId(c.frame_b))
            for c in robot.description.closures
        ]
        self._zero = np.zeros(self.nv)

    def evaluate(self, q: np.ndarray, v: np.ndarray):
        """``(y (6,), dy (6,), A (6 × 10), b (6,), feet positions (2 × 3))``."""
        model, data, nv = self.model, self.data, self.nv
        pin.computeAllTerms(model, data, q, v)
        h = data.nle.copy()
        Jcom = data.Jcom.copy()
        com = data.com[0].copy()
        pin.updateFramePlacements(model, data)
        rows = [pin.getFrameJacobian(model, data, f, _LOCAL)[_FOOT_ROWS] for f in self._feet]
        feet = np.array([data.oMf[f].translation for f in self._feet])
        closures = []
        for fa, fb in self._closures:
            d = data.oMf[fa].translation - data.oMf[fb].translation
            Jab = (
                pin.getFrameJacobian(model, data, fa, _WORLD)[:3]
                - pin.getFrameJacobian(model, data, fb, _WORLD)[:3]
            )
            closures.append((d, Jab))
        pin.forwardKinematics(model, data, q, v, self._zero)
        pin.updateFramePlacements(model, data)
        drift = []
        for f in self._feet:
            acc = pin.getFrameClassicalAcceleration(model, data, f, _LOCAL)
            drift.extend([*acc.linear, *acc.angular[1:3]])
        Jc = [*rows]
        for k, ((fa, fb), (d, Jab)) in enumerate(zip(self._closures, closures, strict=True)):
            shin = np.zeros((1, nv))
            shin[0, self._shin[k]] = 1.0
            n = float(np.linalg.norm(d))
            dd = Jab @ v
            a_rel = (
                pin.getFrameClassicalAcceleration(model, data, fa, _WORLD).linear
                - pin.getFrameClassicalAcceleration(model, data, fb, _WORLD).linear
            )
            Jc.extend([shin, (d @ Jab / n)[None, :]])
            drift.extend([0.0, (d @ a_rel + dd @ dd - (d @ dd) ** 2 / n**2) / n])
        Jc = np.vstack(Jc)
        drift_c = np.array(drift)
        pin.centerOfMass(model, data, q, v, self._zero)
        acom = data.acom[0].copy()

        R = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
        yaw, pitch, roll = euler_from_rotation(R)
        cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        E_inv = np.linalg.inv(np.array([[-sp, 0.0, 1.0], [cp * sr, cr, 0.0], [cp * cr, -sr, 0.0]]))
        Jy = np.zeros((6, nv))
        Jy[0:3] = Jcom
        Jy[3, 3:6] = E_inv[2]
        Jy[4, 3:6] = E_inv[1]
        Jy[5, 3:6] = E_inv[0]
        drift_y = np.zeros(6)
        drift_y[0:3] = acom
        y = np.array([*com, roll, pitch, yaw])

        upper = np.triu(pin.computeMinverse(model, data, q))
        Minv = upper + upper.T - np.diag(np.diag(upper))
        MJ = Minv @ Jc.T
        K = Jc @ MJ
        sol = np.linalg.lstsq(K, np.hstack([Jc @ Minv, drift_c[:, None]]), rcond=1e-10)[0]
        PMinv = Minv - MJ @ sol[:, :nv]
        JyPMinv = Jy @ PMinv
        A = JyPMinv[:, self.actuator_indices]
        b = -JyPMinv @ h - Jy @ (MJ @ sol[:, nv]) + drift_y
        self.last_constraints, self.last_output_jacobian = Jc, Jy
        return y, Jy @ v, A, b, feet

    def correction_map(self, q: np.ndarray, v: np.ndarray):
        """``(y, ẏ, C)``: outputs, rates and C (20 × 6) with ``δq = C δy`` on the constraints."""
        y, dy, _, _, _ = self.evaluate(q, v)
        Jc, Jy = self.last_constraints, self.last_output_jacobian
        _, sv, vt = np.linalg.svd(Jc)
        rank = int(np.sum(sv > 1e-9 * sv[0]))
        N = vt[rank:].T
        return y, dy, N @ np.linalg.pinv(Jy @ N, rcond=1e-10)

    def joint_shift(self, q: np.ndarray, v: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """Generalized displacement (20,) moving the outputs by ``dy`` with both feet down.

        One Newton step of inverse kinematics on the null space of the 14 constraints
        (feet, springs, closures): ``δq = N (J_y N)⁻¹ δy``.
        """
        self.evaluate(q, v)
        Jc, Jy = self.last_constraints, self.last_output_jacobian
        _, sv, vt = np.linalg.svd(Jc)
        rank = int(np.sum(sv > 1e-9 * sv[0]))
        N = vt[rank:].T
        return N @ np.linalg.lstsq(Jy @ N, dy, rcond=1e-10)[0]
