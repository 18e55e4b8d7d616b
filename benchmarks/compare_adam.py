"""Comparison of gaitlib's symbolic dynamics with adam-robotics (decision record 0001).

adam-robotics is not a gaitlib dependency; run this in a separate environment::

    python3 -m venv /tmp/venv-adam
    /tmp/venv-adam/bin/pip install "adam-robotics[casadi]==0.5.0" casadi==3.8.2 pin==4.1.0 numpy
    PYTHONPATH=. /tmp/venv-adam/bin/python benchmarks/compare_adam.py

It checks adam's mass matrix and bias force against Pinocchio (free-flyer model, body-fixed
velocity) and an Euler-layout inverse dynamics built on adam against gaitlib's, then times
both with the functions of ``bench_symbolic.py``. adam's base is a 4×4 transform ``H`` and a
6-vector velocity (mixed representation, adam's default); the Euler-layout wrapper builds ``H``
from ``x y z yaw pitch roll`` symbolically, so both test NLPs have the same 20 coordinates and
the same constraint values.
"""

from __future__ import annotations

import argparse
import json
import time

import bench_symbolic as bench
import casadi as ca
import numpy as np
import pinocchio as pin
from adam.casadi import KinDynComputations
from adam.core.constants import Representations

from gaitlib.model.cassie import load_cassie
from gaitlib.model.symbolic import GRAVITY, SymbolicModel


def _rotation_zyx(yaw, pitch, roll):
    def rot(axis: int, angle):
        c, s = ca.cos(angle), ca.sin(angle)
        i, j = (axis + 1) % 3, (axis + 2) % 3  # cyclic, so that Ry has +sin at (0, 2)
        R = ca.SX.eye(3)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R

    return rot(2, yaw) @ rot(1, pitch) @ rot(0, roll)


def adam_kindyn(robot, representation=Representations.MIXED_REPRESENTATION) -> KinDynComputations:
    kd = KinDynComputations(
        str(robot.urdf_path), list(robot.joint_names), gravity=np.array([0, 0, -GRAVITY, 0, 0, 0])
    )
    kd.set_frame_velocity_representation(representation)
    return kd


def adam_euler_inverse_dynamics(
    M: ca.Function, h: ca.Function, armature: np.ndarray
) -> ca.Function:
    """``tau(q, v, a)`` in gaitlib's Euler layout from adam's mixed-representation ``M`` and ``h``.

    With ``nu = T(q) dq/dt`` (``T = diag(I, E_w, I)``, ``omega_world = E_w d(yaw,pitch,roll)/dt``)
    the Euler-layout generalized forces are ``T^T (M dnu/dt + h)``.
    """
    n = 20
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    eul = q[3:6]
    R = _rotation_zyx(eul[0], eul[1], eul[2])
    H = ca.vertcat(ca.horzcat(R, q[:3]), ca.DM([[0, 0, 0, 1]]))
    cols = []
    for j in range(3):
        W = ca.reshape(ca.jacobian(ca.vec(R), eul[j]), 3, 3) @ R.T
        cols.append(ca.vertcat(W[2, 1], W[0, 2], W[1, 0]))
    E_w = ca.horzcat(*cols)
    omega = E_w @ v[3:6]
    domega = E_w @ a[3:6] + ca.jtimes(omega, eul, v[3:6])
    base_v, base_a = ca.vertcat(v[:3], omega), ca.vertcat(a[:3], domega)
    tau = M(H, q[6:]) @ ca.vertcat(base_a, a[6:]) + h(H, q[6:], base_v, v[6:])
    tau = ca.vertcat(tau[:3], E_w.T @ tau[3:6], tau[6:]) + ca.DM(armature) * a
    return ca.Function("adam_inverse_dynamics", [q, v, a], [ca.cse(tau)], ["q", "v", "a"], ["tau"])


def check_against_pinocchio(robot, n_states: int = 5) -> float:
    """Max relative error of adam's M and h (body-fixed) against Pinocchio's free-flyer model."""
    kd = adam_kindyn(robot, Representations.BODY_FIXED_REPRESENTATION)
    Mf, hf = kd.mass_matrix_fun(), kd.bias_force_fun()
    model = robot.pinocchio
    data = model.createData()
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(n_states):
        quat = pin.Quaternion(pin.SE3.Random().rotation).coeffs()
        q = np.concatenate([rng.uniform(-1, 1, 3), quat, rng.uniform(-1, 1, 14)])
        v = rng.uniform(-2, 2, 20)
        H = pin.XYZQUATToSE3(q[:7]).homogeneous
        M_adam = np.array(Mf(H, q[7:])) + np.diag(robot.armature)
        h_adam = np.array(hf(H, q[7:], v[:6], v[6:])).ravel()
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        h_pin = pin.nonLinearEffects(model, data, q, v)
        worst = max(
            worst,
            np.abs(M_adam - M_pin).max() / np.abs(M_pin).max(),
            np.abs(h_adam - h_pin).max() / np.abs(h_pin).max(),
        )
    return worst


def check_euler_layout(
    robot, ours: ca.Function, theirs: ca.Function, n_states: int = 5
) -> dict[str, float]:
    """Max relative errors of both Euler-layout inverse dynamics against Pinocchio's RNEA."""
    model = robot.pinocchio_euler
    data = model.createData()
    err = {"ours": 0.0, "adam": 0.0}
    for seed in range(n_states):
        q, v, a = bench.random_state(20, seed)
        ref = pin.rnea(model, data, q, v, a)
        for key, f in (("ours", ours), ("adam", theirs)):
            tau = np.array(f(q, v, a)).ravel()
            err[key] = max(err[key], np.abs(tau - ref).max() / np.abs(ref).max())
    return err


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args()
    repeats = args.repeats
    robot = load_cassie()
    print(f"machine: {bench.machine()}")
    overhead = bench.python_call_overhead_us(repeats)

    t0 = time.perf_counter()
    sym = SymbolicModel(robot)
    ours_fns = (sym.mass_matrix, sym.bias, sym.inverse_dynamics)
    ours = {"functions_build_s": time.perf_counter() - t0}
    t0 = time.perf_counter()
    kd = adam_kindyn(robot)
    M_adam, h_adam = kd.mass_matrix_fun(), kd.bias_force_fun()
    ID_adam = adam_euler_inverse_dynamics(M_adam, h_adam, robot.armature)
    adam = {"functions_build_s": time.perf_counter() - t0}

    # gaitlib in adam's form, to separate the formulation (M a + h) from the implementation.
    qs, vs, as_ = (ca.SX.sym(x, 20) for x in "qva")
    ID_mah = ca.Function(
        "ours_m_a_plus_h", [qs, vs, as_], [ca.cse(sym.mass_matrix(qs) @ as_ + sym.bias(qs, vs))]
    )

    err_pin = check_against_pinocchio(robot)
    err_euler = check_euler_layout(robot, sym.inverse_dynamics, ID_adam)
    print(f"adam (body-fixed) M, h vs Pinocchio free-flyer: max rel. error {err_pin:.2e}")
    ours_err, adam_err = err_euler["ours"], err_euler["adam"]
    print(f"Euler-layout ID vs Pinocchio RNEA: ours {ours_err:.2e}, adam {adam_err:.2e}")
    mah = {"inverse_dynamics_n_instructions": float(ID_mah.n_instructions())}

    q, v, a = (ca.DM(x) for x in bench.random_state(20))
    R = pin.rpy.rpyToMatrix(float(q[5]), float(q[4]), float(q[3]))
    H = ca.DM(np.block([[R, np.array(q[:3])], [np.zeros((1, 3)), np.ones((1, 1))]]))
    s, sd = q[6:], v[6:]
    ours |= bench.measure_functions(
        {
            "mass_matrix": (ours_fns[0], [q]),
            "bias": (ours_fns[1], [q, v]),
            "inverse_dynamics": (ours_fns[2], [q, v, a]),
        },
        repeats,
    )
    adam |= bench.measure_functions(
        {
            "mass_matrix": (M_adam, [H, s]),
            "bias": (h_adam, [H, s, v[:6], sd]),
            "inverse_dynamics": (ID_adam, [q, v, a]),
        },
        repeats,
    )
    mah["inverse_dynamics_eval_median_us"] = bench.median_call_us(ID_mah, [q, v, a], repeats)
    mah["inverse_dynamics_eval_in_map_us"] = bench.mapped_eval_us(ID_mah, [q, v, a], repeats)
    B, q0 = robot.input_matrix(), robot.standing_configuration_srdf()
    for expand in (False, True):
        suffix = "_expanded" if expand else ""
        for res, ID in ((ours, sym.inverse_dynamics), (adam, ID_adam), (mah, ID_mah)):
            nlp = bench.measure_nlp(ID, B, q0, max(repeats // 4, 200), expand=expand)
            res |= {k.replace("nlp_", f"nlp{suffix}_"): x for k, x in nlp.items()}
    print(f"python_call_overhead_us: {overhead:.3g}")
    bench.print_table({"gaitlib": ours, "adam-robotics": adam, "gaitlib M a+h": mah})
    print(
        json.dumps(
            {
                "check": {
                    "adam_vs_pinocchio_rel": err_pin,
                    **{f"euler_{k}_rel": x for k, x in err_euler.items()},
                },
                "gaitlib": ours,
                "adam": adam,
                "gaitlib_m_a_plus_h": mah,
                "python_call_overhead_us": overhead,
            }
        )
    )


if __name__ == "__main__":
    main()
