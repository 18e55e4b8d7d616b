"""The nine virtual-constraint outputs ``h(q)`` of a stance domain.

The choice (documented in ``docs/virtual-constraints.md``) leaves the stance toe torque free for
the ankle-torque MPC and makes the swing foot's lateral position one output that foot placement
can move. With the 9 holonomic constraints of single support (knee springs, achilles closures,
the stance foot's line contact), 20 − 9 − 9 = 2 degrees of freedom remain: the sagittal and
lateral pendulum motion about the stance foot (the ALIP states).

====  =====================  ==============================================================
 #    name                   definition (world axes; "stance"/"swing" per domain)
====  =====================  ==============================================================
 0    ``pelvis_roll``        base roll angle (Z-Y-X Euler) [rad]
 1    ``pelvis_pitch``       base pitch angle [rad]
 2    ``stance_hip_yaw``     stance hip-yaw joint [rad]
 3    ``swing_hip_yaw``      swing hip-yaw joint [rad]
 4    ``com_height``         CoM height above the stance contact point, world z [m]
 5    ``swing_foot_x``       swing − stance contact point, world x [m]
 6    ``swing_foot_y``       swing − stance contact point, world y [m] (foot placement)
 7    ``swing_foot_z``       swing − stance contact point, world z [m]
 8    ``swing_foot_pitch``   pitch of the swing sole line above the horizontal [rad]
====  =====================  ==============================================================
"""

from __future__ import annotations

import casadi as ca

from gaitlib.model.cassie import CassieModel
from gaitlib.model.symbolic import SymbolicModel
from gaitlib.optimization.hybrid import Side


def output_function(sym: SymbolicModel, stance: Side) -> ca.Function:
    """``y = h(q)`` (9,) for a domain with ``stance`` foot on the ground."""
    robot: CassieModel = sym.robot
    q = ca.SX.sym("q", sym.n)
    st = robot.description.contact(stance.value).frame
    sw = robot.description.contact(stance.other.value).frame
    p_st = sym.frame_position(st)(q)
    p_sw = sym.frame_position(sw)(q)
    x_sw = sym.frame_rotation(sw)(q)[:, 0]
    com = sym.com(q)
    y = ca.vertcat(
        q[robot.index("base_roll")],
        q[robot.index("base_pitch")],
        q[robot.index(f"{stance.value}-hip-yaw")],
        q[robot.index(f"{stance.other.value}-hip-yaw")],
        com[2] - p_st[2],
        p_sw - p_st,
        ca.atan2(x_sw[2], ca.sqrt(x_sw[0] ** 2 + x_sw[1] ** 2)),
    )
    return ca.Function(f"outputs_{stance.value}_stance", [q], [ca.cse(y)], ["q"], ["y"])


def output_jacobian(sym: SymbolicModel, stance: Side) -> ca.Function:
    """``dh/dq`` (9 × 20) of :func:`output_function`."""
    q = ca.SX.sym("q", sym.n)
    J = ca.jacobian(output_function(sym, stance)(q), q)
    return ca.Function(
        f"output_jacobian_{stance.value}_stance", [q], [ca.cse(ca.densify(J))], ["q"], ["J"]
    )
