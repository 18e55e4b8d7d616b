"""The ALIP pivot: on the toe axis, nearest the sole midpoint, fixed in the foot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gaitlib.errors import ConfigError
from gaitlib.model.pivot import alip_pivot, alip_pivots, stale_pivot
from gaitlib.side import SIDES


def random_configurations(model, count, seed):
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -1.0)
    high = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, 1.0)
    for _ in range(count):
        q = rng.uniform(np.maximum(low, -3.0), np.minimum(high, 3.0))
        quaternion = rng.normal(size=4)
        q[3:7] = quaternion / np.linalg.norm(quaternion)
        yield q


def test_pivot_is_the_point_of_the_toe_axis_nearest_the_sole_midpoint(robot):
    """At 100 random configurations: on the toe joint's axis (Pinocchio's joint placement and
    Jacobian), and the sole midpoint → pivot vector is perpendicular to the axis."""
    model = robot.pinocchio
    data = model.createData()
    pivots = alip_pivots(robot)
    for q in random_configurations(model, 100, seed=3):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for side in SIDES:
            pivot = pivots[side]
            jid = model.getJointId(pivot.toe_joint)
            J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)
            axis = J[3:6, model.idx_vs[jid]]
            axis /= np.linalg.norm(axis)
            origin = data.oMi[jid].translation
            point = pivot.world_of(model, data)
            off_axis = (point - origin) - axis * ((point - origin) @ axis)
            assert np.linalg.norm(off_axis) < 1e-12
            sole = data.oMf[model.getFrameId(pivot.contact_frame)].translation
            assert abs((point - sole) @ axis) < 1e-12


def test_pivot_on_gaitlibs_cassie_is_behind_and_above_the_sole_midpoint(robot):
    """The geometry the decision record states: 2.1 cm behind, 5.8 cm above, on the sole's
    centre line (contact-frame axes, to 1 mm), the same on both feet."""
    for side in SIDES:
        offset = alip_pivots(robot)[side].offset_in_contact_m
        np.testing.assert_allclose(offset, [-0.021, 0.0, 0.058], atol=1e-3)


def test_pivot_lookup_by_contact_frame_and_bad_frame(robot):
    assert alip_pivot(robot, "left-foot-contact").side.value == "left"
    with pytest.raises(ConfigError, match="contact_frame"):
        alip_pivot(robot, "left-heel")


def test_stale_pivot_tells_the_pivot_from_the_sole_midpoint(robot):
    """Points at the pivot pass; the sole midpoint (what older libraries used) and a missing
    extra are reported."""
    model = robot.pinocchio
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    pivot = alip_pivot(robot, "right-foot-contact")
    here = pivot.world_of(model, data)[None, :]
    sole = data.oMf[model.getFrameId("right-foot-contact")].translation[None, :]
    assert stale_pivot(robot, "right-foot-contact", q, here) is None
    assert "0.062 m" in stale_pivot(robot, "right-foot-contact", q, sole)
    assert "missing" in stale_pivot(robot, "right-foot-contact", q, None)
