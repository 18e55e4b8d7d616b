"""Symbolic kernels of the tick's arithmetic after the output dynamics (CasADi SX).

The walking controller's tick (:mod:`gaitlib.control.walking`) does, after
``output_dynamics_<side>``, about twenty small NumPy and ``math`` computations. Two named
functions hold them, so that :mod:`gaitlib.control.compiled_tick` can compile them to C:

* ``tick_targets(flat, q, curves, p)``: the step's targets at the phase
  (:meth:`~gaitlib.control.step_targets.StepCurves.at`), the hip-yaw heading corrections
  (:meth:`~gaitlib.control.heading.HeadingKeeper.correct`) and the ALIP state about the stance
  foot's pivots (:func:`~gaitlib.alip.world_planes`, the pivot's offset in the contact frame).
* ``tick_torques_<k>(flat, targets, p, gains)``: the footholds' offsets blended into the
  targets (:meth:`~gaitlib.control.placement.FootholdPlanner.add_to`), the swing height moved
  onto the estimated slope (:func:`~gaitlib.control.step_targets.onto_slope`), the output
  tracking law and the damped least squares with the stance toe ``k`` fixed
  (``solve_inputs_<k>`` of :mod:`gaitlib.model.kernels`), the torques clipped to the limits.

``flat`` is the output dynamics kernel's flat result (its fields located by
:data:`~gaitlib.model.kernels.OUTPUT_FIELDS`). Branches are ``if_else`` with the NumPy code's
comparisons, so NaN passes through as it does there. The NumPy code stays the reference:
``tests/control/test_compiled_tick.py`` holds the two to 1e-9. Why: decision 0103.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from gaitlib.model.outputs import N_OUTPUTS, Output

__all__ = [
    "MAX_COEFFICIENTS",
    "TARGETS_PARAMETERS",
    "TORQUES_PARAMETERS",
    "field_offsets",
    "tick_targets",
    "tick_torques",
]

MAX_COEFFICIENTS = 8
"""Bézier degree + 1 the compiled targets take (curves are padded with zero columns)."""

TARGETS_PARAMETERS = (
    "phase",
    "step_duration_s",
    "late_descent_mps",
    "heading_rad",
    "heading_gain",
    "heading_bound_rad",
    "up_stance",
    "up_swing",
    "nominal_yaw_rad",
    "nominal_swing_heading_rad",
    "mass_kg",
    "incline_deg",
    "pivot_x_m",
    "pivot_y_m",
    "pivot_z_m",
)
"""The scalars of ``tick_targets``' input ``p``, in order."""

TORQUES_PARAMETERS = (
    "phase",
    "step_duration_s",
    "offset_y_m",
    "offset_x_m",
    "slope",
    "slope_rise",
    "toe_torque_Nm",
    "damping",
)
"""The scalars of ``tick_torques_<k>``' input ``p``, in order (``slope_rise``: tan of the
gait's incline less ``slope``, or 0 without the terrain height correction)."""

_X, _Y, _Z = int(Output.SWING_FOOT_X), int(Output.SWING_FOOT_Y), int(Output.SWING_FOOT_Z)
_STANCE_YAW, _SWING_YAW = int(Output.STANCE_HIP_YAW), int(Output.SWING_HIP_YAW)


def field_offsets(fields) -> tuple[dict[str, tuple[int, tuple[int, ...]]], int]:
    """``({name: (start, shape)}, total size)`` of the flat output of ``fields``."""
    offsets, start = {}, 0
    for name, shape in fields:
        offsets[name] = (start, tuple(shape))
        start += int(np.prod(shape)) if shape else 1
    return offsets, start


def _field(flat: ca.SX, offsets, name: str) -> ca.SX:
    start, shape = offsets[name]
    if not shape:
        return flat[start]
    size = int(np.prod(shape))
    part = flat[start : start + size]
    return part if len(shape) == 1 else ca.reshape(part, shape[0], shape[1])  # column-major


def _rows(stacked: ca.SX) -> tuple[list, list, list]:
    """The (9,) blocks of a (27,) column as lists of scalars (y, ẏ, ÿ)."""
    n = N_OUTPUTS
    return tuple(list(ca.vertsplit(stacked[k * n : (k + 1) * n])) for k in range(3))


def _clip(x, low, high):
    """Python's ``min(max(x, low), high)`` (NaN passes through)."""
    x = ca.if_else(x < low, low, x)
    return ca.if_else(high < x, high, x)


def _smoothstep(s):
    """``smoothstep`` of :mod:`gaitlib.control.placement`: w, dw/ds, d²w/ds²."""
    low, high = s <= 0.0, s >= 1.0
    inside = (3 * s * s - 2 * s**3, 6 * s - 6 * s * s, 6 - 12 * s)
    return tuple(
        ca.if_else(low, 0.0, ca.if_else(high, end, x))
        for x, end in zip(inside, (1.0, 0.0, 0.0), strict=True)
    )


def _wrap(angle):
    """``wrap_angle``: Python's ``(a + π) % 2π − π`` (C fmod, then the sign of 2π)."""
    two_pi = 2 * math.pi
    r = ca.fmod(angle + math.pi, two_pi)
    return ca.if_else(r < 0, r + two_pi, r) - math.pi


def tick_targets(fields) -> ca.Function:
    """``tick_targets(flat, q, curves, p)`` → ``targets`` (27,), ``heading`` (3,),
    ``planes`` (6,), ``com_velocity`` (3,), ``speed`` (1,).

    ``curves`` is :class:`~gaitlib.control.step_targets.StepCurves`' stacked power-basis
    matrix (27 × :data:`MAX_COEFFICIENTS`, zero-padded, column-major); ``p`` holds
    :data:`TARGETS_PARAMETERS`. ``heading`` is (stance yaw change, swing yaw change, error)
    (zeros when the gain is 0); ``planes`` the six numbers of
    :class:`~gaitlib.alip.WorldPlanes`; ``speed`` the CoM speed along the estimated slope.
    """
    offsets, n_flat = field_offsets(fields)
    flat, q = ca.SX.sym("flat", n_flat), ca.SX.sym("q", 21)
    curves = ca.SX.sym("curves", 3 * N_OUTPUTS, MAX_COEFFICIENTS)
    p = ca.SX.sym("p", len(TARGETS_PARAMETERS))
    P = dict(zip(TARGETS_PARAMETERS, ca.vertsplit(p), strict=True))
    f = lambda name: _field(flat, offsets, name)  # noqa: E731
    # StepCurves.at
    phase, T = P["phase"], P["step_duration_s"]
    sc = _clip(phase, 0.0, 1.0)
    basis = ca.vertcat(*[sc**k for k in range(MAX_COEFFICIENTS)])
    values = curves @ basis
    yd, dyd, ddyd = (
        list(ca.vertsplit(values[k * N_OUTPUTS : (k + 1) * N_OUTPUTS])) for k in range(3)
    )
    late = phase >= 1.0
    yd[_Z] = ca.if_else(late, yd[_Z] - P["late_descent_mps"] * (phase - 1.0) * T, yd[_Z])
    for k in range(N_OUTPUTS):
        dyd[k] = ca.if_else(late, -P["late_descent_mps"] if k == _Z else 0.0, dyd[k])
        ddyd[k] = ca.if_else(late, 0.0, ddyd[k])
    # HeadingKeeper.correct (the gain > 0 case; zeros otherwise)
    x, y, z, w = (q[k] for k in range(3, 7))
    yaw = ca.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    bound, gain = P["heading_bound_rad"], P["heading_gain"]
    error = _clip(_wrap(yaw - P["heading_rad"] - P["nominal_yaw_rad"]), -bound, bound)
    foot = _wrap(f("swing_heading_rad") - P["heading_rad"] - P["nominal_swing_heading_rad"])
    foot = foot - P["up_swing"] * (f("y")[_SWING_YAW] - yd[_SWING_YAW])
    foot = _clip(foot, -bound, bound)
    on = gain > 0.0
    stance_change = ca.if_else(on, gain * P["up_stance"] * error, 0.0)
    swing_change = ca.if_else(on, gain * P["up_swing"] * foot * _smoothstep(sc)[0], 0.0)
    yd[_STANCE_YAW] = yd[_STANCE_YAW] + stance_change
    yd[_SWING_YAW] = yd[_SWING_YAW] - swing_change
    # world_planes about the pivots: the sagittal one on the toe axis, the lateral the contact
    point, R = f("stance_point_world_m"), f("stance_rotation")
    pivot = point + R @ ca.vertcat(P["pivot_x_m"], P["pivot_y_m"], P["pivot_z_m"])
    m, k, com = P["mass_kg"], f("angular_momentum_about_com"), f("com_world_m")
    vc = f("com_velocity_world_mps") - f("stance_point_velocity_world_mps")
    rho, lat = com - pivot, com - point
    Lx = k[0] + m * (lat[1] * vc[2] - lat[2] * vc[1])
    Ly = k[1] + m * (rho[2] * vc[0] - rho[0] * vc[2])
    planes = ca.vertcat(
        ca.atan2(rho[0], rho[2]),
        Ly,
        ca.hypot(rho[0], rho[2]),
        ca.atan2(lat[1], lat[2]),
        -Lx,
        ca.hypot(lat[1], lat[2]),
    )
    slope = P["incline_deg"] * (math.pi / 180.0)
    speed = vc[0] * ca.cos(slope) + vc[2] * ca.sin(slope)
    targets = ca.vertcat(*yd, *dyd, *ddyd)
    heading = ca.vertcat(stance_change, swing_change, error)
    return ca.Function(
        "tick_targets",
        [flat, q, curves, p],
        [ca.cse(e) for e in (targets, heading, planes, vc, speed)],
        ["flat", "q", "curves", "p"],
        ["targets", "heading", "planes", "com_velocity", "speed"],
    )


def tick_torques(fields, solve_inputs: ca.Function, toe: int) -> ca.Function:
    """``tick_torques_<toe>(flat, targets, p, gains)`` → ``tau`` (10,), ``e`` (9,).

    ``solve_inputs`` is ``solve_inputs_<toe>`` of :class:`~gaitlib.model.kernels.
    ControllerKernels`; ``p`` holds :data:`TORQUES_PARAMETERS`; ``gains`` is kp (9), kd (9),
    the nominal torques (10) and the torque limits (10).
    """
    offsets, n_flat = field_offsets(fields)
    flat = ca.SX.sym("flat", n_flat)
    targets = ca.SX.sym("targets", 3 * N_OUTPUTS)
    p = ca.SX.sym("p", len(TORQUES_PARAMETERS))
    n_u = solve_inputs.size1_in(4)
    gains = ca.SX.sym("gains", 2 * N_OUTPUTS + 2 * n_u)
    P = dict(zip(TORQUES_PARAMETERS, ca.vertsplit(p), strict=True))
    yd, dyd, ddyd = _rows(targets)
    s, T = P["phase"], P["step_duration_s"]
    w, dw, ddw = _smoothstep(s)
    # FootholdPlanner.add_to, in its order of operations
    for row, offset in (
        (_Y, P["offset_y_m"]),
        (_X, P["offset_x_m"]),
        (_Z, P["slope"] * P["offset_x_m"]),
    ):
        yd[row] = yd[row] + offset * w
        dyd[row] = dyd[row] + offset * dw / T
        ddyd[row] = ddyd[row] + offset * ddw / T**2
    # onto_slope
    rise = P["slope_rise"]
    x, dx, ddx = yd[_X], dyd[_X], ddyd[_X]
    yd[_Z] = yd[_Z] - rise * x * w
    dyd[_Z] = dyd[_Z] - rise * (dx * w + x * dw / T)
    ddyd[_Z] = ddyd[_Z] - rise * (ddx * w + 2 * dx * dw / T + x * ddw / T**2)
    # OutputTracker.torques (output linearization) and the clip
    kp, kd = gains[:N_OUTPUTS], gains[N_OUTPUTS : 2 * N_OUTPUTS]
    nominal, limit = gains[2 * N_OUTPUTS : 2 * N_OUTPUTS + n_u], gains[2 * N_OUTPUTS + n_u :]
    e = _field(flat, offsets, "y") - ca.vertcat(*yd)
    de = _field(flat, offsets, "dy") - ca.vertcat(*dyd)
    ydd = ca.vertcat(*ddyd) - kp * e - kd * de
    A, b = _field(flat, offsets, "A"), _field(flat, offsets, "b")
    u = solve_inputs(A, b, ydd, P["toe_torque_Nm"], nominal, P["damping"])
    tau = ca.vertcat(*[_clip(u[i], -limit[i], limit[i]) for i in range(n_u)])
    return ca.Function(
        f"tick_torques_{toe}",
        [flat, targets, p, gains],
        [ca.cse(tau), ca.cse(e)],
        ["flat", "targets", "p", "gains"],
        ["tau", "e"],
    )
