"""Symbolic kernel of the launch's double-support dynamics (both feet down).

The numbers of :meth:`gaitlib.control.double_support.DoubleSupportDynamics.evaluate` as one
CasADi function ``double_support(q (21,), v (20,))`` → ``y`` (6,), ``dy`` (6,), ``A`` (6 × 10),
``b`` (6,), ``feet`` (3 × 2, a column per foot, left first), built with the helpers of
:class:`gaitlib.model.kernels.ControllerKernels` (same Euler-layout conversion, CRBA, tree
``LᵀDL`` elimination). Constraints (14): each foot's contact frame x, y, z and pitch, yaw in its
local axes, then per closure the knee spring rate and the achilles distance rate. Outputs: CoM
(world) then the pelvis roll, pitch, yaw, whose rows (like the NumPy module's ``E⁻¹ ω``) leave
out ``d(E⁻¹)/dt ω``.
"""

from __future__ import annotations

import casadi as ca

from gaitlib.model.kernels import ControllerKernels
from gaitlib.side import SIDES

__all__ = ["DOUBLE_SUPPORT_FIELDS", "build_double_support"]

DOUBLE_SUPPORT_FIELDS: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("y", (6,)),
    ("dy", (6,)),
    ("A", (6, 10)),
    ("b", (6,)),
    ("feet", (3, 2)),
)


def build_double_support(kernels: ControllerKernels) -> ca.Function:
    """``double_support(q, v)`` → the fields of :data:`DOUBLE_SUPPORT_FIELDS`."""
    n = kernels.nv
    q_e, v_e = ca.SX.sym("q_e", n), ca.SX.sym("v_e", n)
    forward = kernels.symbolic._forward(q_e, v_e, None, gravity=False)
    rows, drifts, feet = [], [], []
    for side in SIDES:
        p, R, v_f, w_f, a_f, al_f = kernels._frame(forward, kernels.contact_frames[side])
        local_v, local_w, local_a, local_al = R.T @ v_f, R.T @ w_f, R.T @ a_f, R.T @ al_f
        rows += [local_v[0], local_v[1], local_v[2], local_w[1], local_w[2]]
        drifts += [local_a[0], local_a[1], local_a[2], local_al[1], local_al[2]]
        feet.append(p)
    for side, (fa, fb) in zip(SIDES, kernels.closure_frames, strict=True):
        rows.append(v_e[kernels.robot.index(side.joint("shin"))])
        drifts.append(0)
        pa, _, va, _, aa, _ = kernels._frame(forward, fa)
        pb, _, vb, _, ab, _ = kernels._frame(forward, fb)
        d, dd, ddd = pa - pb, va - vb, aa - ab
        r = ca.norm_2(d)
        rows.append(ca.dot(d, dd) / r)
        drifts.append((ca.dot(d, ddd) + ca.dot(dd, dd) - ca.dot(d, dd) ** 2 / r**2) / r)
    com, v_com, a_com, _ = kernels._centroidal(forward)
    rows += [v_com[0], v_com[1], v_com[2], v_e[5], v_e[4], v_e[3]]  # CoM, roll, pitch, yaw
    drifts += [a_com[0], a_com[1], a_com[2], 0, 0, 0]
    W_e = ca.jacobian(ca.vertcat(*rows), v_e)
    drift_e = ca.vertcat(*drifts)
    n_c = len(rows) - 6
    Jc, Jy = W_e[:n_c, :], W_e[n_c:, :]
    Ry = kernels.constrained(forward, q_e, v_e, Jc, drift_e[:n_c], Jy)
    y = ca.vertcat(com, q_e[5], q_e[4], q_e[3])
    inner = ca.Function(
        "double_support_euler",
        [q_e, v_e],
        [y, Jy @ v_e, Ry[:, :-1], Ry[:, -1] + drift_e[n_c:], ca.horzcat(*feet)],
    )
    q = ca.SX.sym("q", kernels.nq)
    v = ca.SX.sym("v", kernels.nv)
    q_ff, v_ff, _, _, Tdot_v = kernels._euler_state(q, v)
    y, dy, A, b, feet = inner(q_ff, v_ff)
    # The NumPy rows E⁻¹ ω of roll, pitch, yaw leave out d(E⁻¹)/dt ω = Ṫ v (yaw, pitch, roll).
    b = b - ca.vertcat(0, 0, 0, Tdot_v[5], Tdot_v[4], Tdot_v[3])
    outputs = [ca.densify(x) for x in (y, dy, A, b, feet)]
    names = [name for name, _ in DOUBLE_SUPPORT_FIELDS]
    return ca.Function("double_support", [q, v], outputs, ["q", "v"], names, {"cse": True})
