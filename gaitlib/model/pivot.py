"""The ALIP's pivots on a stance foot: on the toe axis (sagittal) and the sole midpoint (lateral).

Every ALIP quantity gaitlib computes or stores (θ_c, r_c, L, the ground moment u, the impact
map's step vector P, the controller's measured ALIP state) is about the points defined here and
nowhere else. Both are fixed in the foot, so they move with the contact frame; their offsets
from the contact-frame origin are constants of the model, in contact-frame axes.

* **Sagittal: the point of the toe joint axis nearest the sole midpoint** (the pivot). With
  the foot flat, the moment of the ground reaction about the toe axis is the toe-motor torque
  less the foot's own inertia (and its rotor's), so the sagittal ALIP's input u about a point
  of that axis is what the toe motor commands. The sagittal quantities (L along the left axis,
  the CoM angle in the forward/up plane) do not depend on where along the axis the point is.
  On gaitlib's Cassie it is the toe joint's origin, 2.1 cm behind and 5.8 cm above the sole
  midpoint.
* **Lateral: the sole midpoint** (the contact-frame origin). The lateral ALIP has no input
  (u = 0): the foot is a line contact, free to roll, so the ground's roll moment about the sole
  is nil, while about the toe axis, 5.8 cm higher, the outward ground force (~30 N) adds
  3–8 N·m. The lateral quantities do not depend on the point's forward position.

Measured in ``docs/decisions/0301-alip-pivot.md``.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gaitlib.errors import ConfigError
from gaitlib.side import SIDES, Side

__all__ = ["PIVOT_EXTRA", "PIVOT_NAME", "AlipPivot", "alip_pivot", "alip_pivots", "stale_pivot"]

PIVOT_NAME = "sagittal-toe-axis-lateral-sole-midpoint"
"""Names the pivot in library provenance and cache keys (change it if the point changes)."""

PIVOT_EXTRA = "alip_pivot_world"
"""Domain extra holding the sagittal pivot at each sample, (N, 3) [m]: which point the
sagittal ``alip/*`` extras are about (``docs/library-format.md``)."""


@dataclass(frozen=True, eq=False)
class AlipPivot:
    """The ALIP pivots of one foot (module docstring).

    Attributes:
        side: The foot.
        contact_frame: The foot's contact frame (its origin is the sole midpoint, the lateral
            plane's point).
        toe_joint: The toe joint whose axis holds the sagittal pivot.
        offset_in_contact_m: Sagittal pivot minus contact-frame origin, in contact-frame axes
            (3,) [m].
    """

    side: Side
    contact_frame: str
    toe_joint: str
    offset_in_contact_m: NDArray[np.float64]

    def world(self, contact_world_m, contact_rotation) -> NDArray[np.float64]:
        """The sagittal pivot in the world from the contact frame's position (3,) [m] and
        rotation (the lateral point is the contact frame's position itself)."""
        return np.asarray(contact_world_m, dtype=float) + np.asarray(contact_rotation) @ (
            self.offset_in_contact_m
        )

    def world_of(self, model: pin.Model, data: pin.Data) -> NDArray[np.float64]:
        """The sagittal pivot in the world from ``data`` after ``pin.framesForwardKinematics``."""
        placement = data.oMf[model.getFrameId(self.contact_frame)]
        return self.world(placement.translation, placement.rotation)

    def points_of(self, model: pin.Model, data: pin.Data):
        """``(sagittal pivot, lateral point)`` in the world, (3,) each [m], from ``data``."""
        placement = data.oMf[model.getFrameId(self.contact_frame)]
        contact = placement.translation.copy()
        return self.world(contact, placement.rotation), contact


def stale_pivot(robot, contact_frame: str, q0, stored_points) -> str | None:
    """Why a domain's ``alip/*`` extras are not about the pivot (``None`` if they are): their
    ``alip_pivot_world`` is missing or its first point is over 1 cm from the pivot at ``q0``
    (the sole midpoint, which older libraries used, is 6.2 cm away)."""
    what = "alip/* extras not about the ALIP pivot"
    if stored_points is None:
        return f"{what} ({PIVOT_EXTRA} missing)"
    model = robot.pinocchio
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q0, dtype=float))
    pivot = alip_pivot(robot, contact_frame).world_of(model, data)
    distance = float(np.linalg.norm(np.asarray(stored_points, dtype=float)[0] - pivot))
    return None if distance <= 0.01 else f"{what} ({PIVOT_EXTRA} {distance:.3f} m away)"


def alip_pivots(robot) -> dict[Side, AlipPivot]:
    """The pivot of each foot of a :class:`~gaitlib.model.cassie.CassieModel` (computed from
    its kinematics, ~0.1 ms: build once, outside a tick)."""
    try:
        cached = _PIVOTS.get(robot)
    except TypeError:  # not weak-referenceable: computed every time
        return {side: _pivot(robot, side) for side in SIDES}
    if cached is None or cached[0] is not robot.pinocchio:
        cached = _PIVOTS[robot] = (robot.pinocchio, {side: _pivot(robot, side) for side in SIDES})
    return dict(cached[1])


_PIVOTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""The pivots by robot (a library's build asks ~800 times, 0.25 ms each: decision 0103)."""


def alip_pivot(robot, contact_frame: str) -> AlipPivot:
    """The pivot of the foot whose contact frame is ``contact_frame``."""
    for pivot in alip_pivots(robot).values():
        if pivot.contact_frame == contact_frame:
            return pivot
    frames = [p.contact_frame for p in alip_pivots(robot).values()]
    raise ConfigError("contact_frame", contact_frame, f"one of {frames}")


def _pivot(robot, side: Side) -> AlipPivot:
    model = robot.pinocchio
    frame = robot.description.contact(side.value).frame
    joint = side.joint("foot")
    fid, jid = model.getFrameId(frame), model.getJointId(joint)
    if fid >= model.nframes or jid >= model.njoints:
        raise ConfigError("model", robot.description.name, f"a model with {frame} and {joint}")
    if model.frames[fid].parentJoint != jid:
        raise ConfigError(frame, model.names[model.frames[fid].parentJoint], f"a frame on {joint}")
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    axis = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL)[3:6, model.idx_vs[jid]]
    axis = axis / np.linalg.norm(axis)  # in the joint frame, through its origin
    contact = model.frames[fid].placement  # contact frame in the joint frame
    origin = contact.translation
    pivot = axis * float(origin @ axis)  # nearest point of the axis to the sole midpoint
    offset = contact.rotation.T @ (pivot - origin)
    offset.setflags(write=False)
    return AlipPivot(side, frame, joint, offset)
