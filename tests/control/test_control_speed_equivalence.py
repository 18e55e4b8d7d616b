"""The tick's hot paths give the numbers of their straightforward reference implementations.

The controller's per-tick functions (:meth:`OutputDynamics.evaluate`,
:meth:`OutputDynamics.solve_inputs`, :meth:`StateMap.design_state`,
:meth:`ControlDomain.nominal` and :meth:`AnkleTorqueMPC.solve`) are written for speed. Each is
compared here, to 1e-9 relative, with a plain reference kept in this file: the output dynamics
as first written (one Pinocchio call per quantity, ``M⁻¹`` and the KKT elimination spelled
out), the state map and the nominal table by their definitions, and the MPC's condensed QP
re-assembled from the public :class:`~gaitlib.alip.LinearizedStep`. States are seeded random
perturbations of the standing pose and the samples of the shipped library's gaits.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from gaitlib.alip import (
    AnkleTorqueMPC,
    LinearizedStep,
    MPCConfig,
    impact_jacobian,
    interval_transition,
    solve_box_lowrank_qp,
    synthetic_gait,
)
from gaitlib.control.interface import RobotState
from gaitlib.control.output_dynamics import OutputDynamics
from gaitlib.control.state_map import StateMap
from gaitlib.model.cassie import euler_from_rotation, load_cassie, standing_configuration

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = ROOT / "library" / "paper.h5"
RTOL = 1e-9

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def assert_same(actual, expected, name: str) -> None:
    """Equal to RTOL relative to the larger of the element and the array's magnitude."""
    expected = np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.abs(expected).max())) if expected.size else 1.0
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale, err_msg=name)


# --- reference output dynamics (the implementation before the speed-up) ------------------------
class ReferenceOutputDynamics:
    """The outputs and ``ÿ = A u + b`` computed step by step, as first written."""

    def __init__(self, robot) -> None:
        self.model = robot.pinocchio
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.actuator_indices = np.asarray(robot.actuator_indices, dtype=int)
        self.contact = {
            side: self.model.getFrameId(robot.description.contact(side).frame)
            for side in ("left", "right")
        }
        self.sole = {
            side: tuple(
                self.model.getFrameId(name)
                for name in (
                    robot.description.contact(side).toe_frame,
                    robot.description.contact(side).heel_frame,
                )
            )
            for side in ("left", "right")
        }
        self.hip_yaw = {side: robot.index(f"{side}-hip-yaw") for side in ("left", "right")}
        self.shin = [robot.index(f"{side}-shin") for side in ("left", "right")]
        self.closures = [
            (self.model.getFrameId(c.frame_a), self.model.getFrameId(c.frame_b))
            for c in robot.description.closures
        ]
        act = self.actuator_indices
        self.map_indices = {}
        for side in ("left", "right"):
            toe = robot.index(f"{side}-foot")
            free = [int(i) for i in act if i != toe]
            dependent = [i for i in range(self.nv) if i not in free]
            columns = [int(np.flatnonzero(act == i)[0]) for i in free]
            self.map_indices[side] = (toe, free, dependent, columns)

    def evaluate(self, q, v, stance, dynamics=True) -> dict:
        model, data, nv = self.model, self.data, self.nv
        swing = "left" if stance == "right" else "right"
        fs, fw = self.contact[stance], self.contact[swing]
        Jcom = pin.jacobianCenterOfMass(model, data, q)
        com = pin.centerOfMass(model, data, q).copy()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        Js_local = pin.getFrameJacobian(model, data, fs, _LOCAL)
        Js_world = pin.getFrameJacobian(model, data, fs, _WORLD)
        Jw_world = pin.getFrameJacobian(model, data, fw, _WORLD)
        closure_J, closure_geom = [], []
        for fa, fb in self.closures:
            closure_geom.append(data.oMf[fa].translation - data.oMf[fb].translation)
            closure_J.append(
                pin.getFrameJacobian(model, data, fa, _WORLD)[:3]
                - pin.getFrameJacobian(model, data, fb, _WORLD)[:3]
            )
        p_st = data.oMf[fs].translation.copy()
        p_sw = data.oMf[fw].translation.copy()
        R_st = data.oMf[fs].rotation.copy()
        x_sw = data.oMf[fw].rotation[:, 0].copy()
        stance_low = min(data.oMf[f].translation[2] for f in self.sole[stance])
        swing_low = min(data.oMf[f].translation[2] for f in self.sole[swing])

        # Drifts: classical accelerations at zero joint acceleration.
        if dynamics:
            pin.forwardKinematics(model, data, q, v, np.zeros(nv))
            pin.updateFramePlacements(model, data)
            acc_st_local = pin.getFrameClassicalAcceleration(model, data, fs, _LOCAL)
            acc_st = pin.getFrameClassicalAcceleration(model, data, fs, _WORLD).linear
            acc_sw_motion = pin.getFrameClassicalAcceleration(model, data, fw, _WORLD)
            acc_sw, alpha_sw = acc_sw_motion.linear, acc_sw_motion.angular
            closure_drift = []
            for (fa, fb), d, Jab in zip(self.closures, closure_geom, closure_J, strict=True):
                dd = Jab @ v
                a_rel = (
                    pin.getFrameClassicalAcceleration(model, data, fa, _WORLD).linear
                    - pin.getFrameClassicalAcceleration(model, data, fb, _WORLD).linear
                )
                n = float(np.linalg.norm(d))
                closure_drift.append((d @ a_rel + dd @ dd - (d @ dd) ** 2 / n**2) / n)
            pin.centerOfMass(model, data, q, v, np.zeros(nv))
            acom = data.acom[0].copy()
        else:
            acc_st_local = pin.Motion.Zero()
            acc_st = acc_sw = alpha_sw = acom = np.zeros(3)
            closure_drift = [0.0, 0.0]

        Jc = np.zeros((9, nv))
        drift_c = np.zeros(9)
        Jc[0:5] = Js_local[[0, 1, 2, 4, 5]]
        drift_c[0:3] = acc_st_local.linear
        drift_c[3:5] = acc_st_local.angular[1:3]
        for k, (i, d, Jab) in enumerate(zip(self.shin, closure_geom, closure_J, strict=True)):
            Jc[5 + 2 * k, i] = 1.0
            Jc[6 + 2 * k] = d @ Jab / np.linalg.norm(d)
            drift_c[6 + 2 * k] = closure_drift[k]

        R_base = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
        _, pitch, roll = euler_from_rotation(R_base)
        cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        E_inv = np.array(
            [[0.0, sr / cp, cr / cp], [0.0, cr, -sr], [1.0, sp * sr / cp, sp * cr / cp]]
        )
        Jy = np.zeros((9, nv))
        drift_y = np.zeros(9)
        Jy[0, 3:6] = E_inv[2]
        Jy[1, 3:6] = E_inv[1]
        Jy[2, self.hip_yaw[stance]] = 1.0
        Jy[3, self.hip_yaw[swing]] = 1.0
        Jy[4] = Jcom[2] - Js_world[2]
        drift_y[4] = acom[2] - acc_st[2]
        Jy[5:8] = Jw_world[:3] - Js_world[:3]
        drift_y[5:8] = acc_sw - acc_st
        c_sw = math.hypot(x_sw[0], x_sw[1])
        swing_pitch = math.atan2(x_sw[2], c_sw)
        Jy[8] = np.cross(x_sw, [0.0, 0.0, 1.0]) @ Jw_world[3:6] / c_sw
        omega_sw = Jw_world[3:6] @ v
        pitch_rate = float(Jy[8] @ v)
        wx = np.cross(omega_sw, x_sw)
        ddxz = float(np.cross(alpha_sw, x_sw)[2] + np.cross(omega_sw, wx)[2])
        drift_y[8] = (ddxz + math.sin(swing_pitch) * pitch_rate**2) / c_sw
        y = np.array(
            [
                roll,
                pitch,
                q[self.hip_yaw[stance] + 1],
                q[self.hip_yaw[swing] + 1],
                com[2] - p_st[2],
                *(p_sw - p_st),
                swing_pitch,
            ]
        )

        # ∂q/∂q_a with the stance foot fixed, springs and closures held, stance toe still.
        toe, free, dependent, columns = self.map_indices[stance]
        rows = np.vstack([Js_local[3:4], Jc, np.eye(nv)[toe : toe + 1]])
        N = np.zeros((nv, len(self.actuator_indices)))
        N[free, columns] = 1.0
        block = np.linalg.solve(rows[:, dependent], rows[:, free])
        for r, i in enumerate(dependent):
            N[i, columns] = -block[r]

        out = {
            "y": y,
            "dy": Jy @ v,
            "J": Jy,
            "drift": drift_y,
            "joint_map": N,
            "free_columns": columns,
            "stance_point_velocity_world_mps": Js_world[:3] @ v,
            "stance_sole_low_m": stance_low,
            "swing_sole_low_m": swing_low,
            "stance_point_world_m": p_st,
            "swing_point_world_m": p_sw,
            "stance_rotation": R_st,
            "com_world_m": com,
            "stance_pitch_rate_radps": float(Js_local[4] @ v),
            "A": None,
            "b": None,
        }
        if not dynamics:
            return out
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        Minv = np.linalg.inv(M)
        K = Jc @ Minv @ Jc.T
        P = np.eye(nv) - Minv @ Jc.T @ np.linalg.solve(K, Jc)
        B = np.zeros((nv, len(self.actuator_indices)))
        B[self.actuator_indices, np.arange(len(self.actuator_indices))] = 1.0
        qdd_drift = -Minv @ Jc.T @ np.linalg.solve(K, drift_c)
        out["A"] = Jy @ P @ Minv @ B
        out["b"] = Jy @ (-P @ Minv @ h + qdd_drift) + drift_y
        return out


def reference_solve_inputs(out, ydd_desired, fixed_index, fixed_value, reference, damping):
    """The torques of ``ÿ = A u + b`` (damped least squares about ``reference``), plainly."""
    A = np.asarray(out.A)
    n = A.shape[1]
    free = [i for i in range(n) if i != fixed_index]
    rhs = ydd_desired - out.b - A[:, fixed_index] * fixed_value
    Af = A[:, free]
    u = np.empty(n)
    if damping > 0.0:
        u_ref = np.zeros(len(free)) if reference is None else np.asarray(reference)[free]
        H = Af.T @ Af + damping**2 * np.eye(len(free))
        u[free] = u_ref + np.linalg.solve(H, Af.T @ (rhs - Af @ u_ref))
    else:
        u[free] = np.linalg.solve(Af, rhs)
    u[fixed_index] = fixed_value
    return u


# --- states -------------------------------------------------------------------------------------
def _random_states(robot, n: int = 6):
    """Seeded states near the standing pose: joints ±0.05 rad, base tilted, random rates."""
    standing = robot.to_pinocchio_q(standing_configuration(robot))
    states = []
    for seed in range(n):
        rng = np.random.default_rng(seed)
        q = standing.copy()
        q[:3] += rng.normal(scale=0.05, size=3)
        rotation = pin.exp3(rng.normal(scale=0.1, size=3))
        q[3:7] = pin.Quaternion(rotation).coeffs()
        q[7:] += rng.normal(scale=0.05, size=robot.nq - 7)
        v = rng.normal(scale=0.5, size=robot.nv)
        states.append((q, v))
    return states


def _library_states():
    """Every third sample of every gait domain of the shipped library (real walking states)."""
    if not LIBRARY.exists():
        return []
    from gaitlib.library import GaitLibrary

    states = []
    for gait in GaitLibrary.open(LIBRARY).gaits.values():
        for domain in gait.domains:
            q, v = np.asarray(domain.q, dtype=float), np.asarray(domain.v, dtype=float)
            states += [(q[k], v[k], domain.stance.value) for k in range(0, len(q), 3)]
    return states


@pytest.fixture(scope="module")
def cases(robot):
    """(q, v, stance) for both stances at the random states, plus the library's samples."""
    out = [(q, v, stance) for q, v in _random_states(robot) for stance in ("right", "left")]
    return out + _library_states()


_FIELDS = (
    "y",
    "dy",
    "J",
    "drift",
    "joint_map",
    "stance_point_velocity_world_mps",
    "stance_sole_low_m",
    "swing_sole_low_m",
    "stance_point_world_m",
    "swing_point_world_m",
    "stance_rotation",
    "com_world_m",
    "stance_pitch_rate_radps",
)


@pytest.mark.parametrize("dynamics", [True, False])
def test_output_state_equals_the_step_by_step_reference(robot, cases, dynamics):
    """Every field of evaluate() (outputs, Jacobian, drifts, joint map, A, b) matches."""
    fast, reference = OutputDynamics(robot), ReferenceOutputDynamics(robot)
    assert len(cases) > 12
    for q, v, stance in cases:
        out = fast.evaluate(q, v, stance, dynamics=dynamics)
        ref = reference.evaluate(q, v, stance, dynamics=dynamics)
        for name in _FIELDS:
            assert_same(getattr(out, name), ref[name], f"{name} ({stance})")
        assert list(out.free_columns) == ref["free_columns"]
        if dynamics:
            assert_same(out.A, ref["A"], f"A ({stance})")
            assert_same(out.b, ref["b"], f"b ({stance})")
        else:
            assert out.A is None and out.b is None


def test_evaluate_does_not_keep_state_between_calls(robot, cases):
    """Results do not depend on the previous call (no stale Pinocchio data or buffers)."""
    dynamics = OutputDynamics(robot)
    q, v, stance = cases[0]
    first = dynamics.evaluate(q, v, stance)
    kept = {name: np.copy(getattr(first, name)) for name in (*_FIELDS, "A", "b")}
    for other_q, other_v, other_stance in cases[1:6]:
        dynamics.evaluate(other_q, other_v, other_stance)
        dynamics.evaluate(other_q, other_v, other_stance, dynamics=False)
    again = dynamics.evaluate(q, v, stance)
    for name, value in kept.items():
        np.testing.assert_array_equal(getattr(first, name), value, err_msg=f"{name} changed")
        np.testing.assert_array_equal(getattr(again, name), value, err_msg=f"{name} differs")


@pytest.mark.parametrize("damping", [0.0, 0.3])
def test_solve_inputs_equals_the_plain_least_squares_reference(robot, cases, damping):
    """solve_inputs gives the plain (damped) least-squares torques, the toe at its value."""
    dynamics = OutputDynamics(robot)
    rng = np.random.default_rng(7)
    names = robot.actuator_names
    for k, (q, v, stance) in enumerate(cases):
        out = dynamics.evaluate(q, v, stance)
        ydd = rng.normal(scale=20.0, size=9)
        toe = names.index(f"{stance}-foot")
        value = float(rng.normal(scale=10.0))
        reference = None if k % 3 == 0 else rng.normal(scale=30.0, size=10)
        u = OutputDynamics.solve_inputs(out, ydd, toe, value, reference, damping)
        expected = reference_solve_inputs(out, ydd, toe, value, reference, damping)
        assert_same(u, expected, f"torques ({stance}, damping {damping})")
        assert u[toe] == value


# --- state map ----------------------------------------------------------------------------------
def _robot_state(robot, q: np.ndarray, v: np.ndarray, rng) -> RobotState:
    """The RobotState of (q, v) in Agility's conventions with a slightly non-unit quaternion
    (as a simulator reports)."""
    state = StateMap(robot).robot_state(q, v, 0.0)
    wxyz = np.asarray(state.pelvis_quaternion_in_world) * (1.0 + rng.uniform(-0.01, 0.01))
    return dataclasses.replace(state, pelvis_quaternion_in_world=wxyz)


def test_design_state_equals_the_definition(robot, cases):
    """q = (p, normalised quaternion x y z w, joints), v = (Rᵀ v_world, ω_pelvis, rates)."""
    state_map = StateMap(robot)
    rng = np.random.default_rng(3)
    for q, v, _ in cases:
        state = _robot_state(robot, q, v, rng)
        mapped_q, mapped_v = state_map.design_state(state)
        w, x, y, z = state.pelvis_quaternion_in_world
        n = math.sqrt(w * w + x * x + y * y + z * z)
        expected_q = np.concatenate([q[:3], [x / n, y / n, z / n, w / n], q[7:]])
        R = pin.Quaternion(w / n, x / n, y / n, z / n).matrix()
        expected_v = np.concatenate(
            [R.T @ state.pelvis_linear_velocity_in_world_mps, v[3:6], v[6:]]
        )
        assert_same(mapped_q, expected_q, "q")
        assert_same(mapped_v, expected_v, "v")
        again_q, _ = state_map.design_state(state)
        assert again_q is not mapped_q  # fresh arrays every call


# --- nominal table ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def control_gait(robot):
    if not LIBRARY.exists():
        pytest.skip("no shipped library")
    from gaitlib.control.gaits import ControlGait
    from gaitlib.library import GaitLibrary

    library = GaitLibrary.open(LIBRARY)
    gait_id, gait = next(iter(library.gaits.items()))
    return ControlGait.from_gait(gait, gait_id, robot, MPCConfig())


def test_domain_nominal_is_the_linear_interpolation_of_the_samples(control_gait):
    """nominal(s) interpolates every stored column linearly (clipped to [0, 1])."""
    phases = np.concatenate([[-0.1, 0.0, 1.0, 1.2], np.random.default_rng(2).uniform(0, 1, 40)])
    for domain in control_gait.domains.values():
        samples = domain.phase_samples
        for s in phases:
            got = domain.nominal(float(s))
            sc = min(max(float(s), 0.0), 1.0)

            def interp(values, sc=sc, samples=samples):
                return np.interp(sc, samples, values)

            assert_same(got.tau, [interp(c) for c in domain.tau_samples.T], "tau")
            for value, column in (
                (got.theta_sagittal_rad, domain.sagittal.theta_rad),
                (got.L_sagittal, domain.sagittal.L),
                (got.r_sagittal_m, domain.sagittal.r_m),
                (got.u_sagittal_nm, domain.sagittal.u_nm),
                (got.theta_lateral_rad, domain.lateral.theta_rad),
                (got.L_lateral, domain.lateral.L),
                (got.pelvis_yaw_rad, domain.yaw_samples_rad),
            ):
                assert isinstance(value, float)
                assert_same(value, interp(column), "nominal value")


# --- MPC ----------------------------------------------------------------------------------------
class ReferenceMPC:
    """The condensed QP of each tick assembled from LinearizedStep, then the same QP solver."""

    def __init__(self, nominal, config: MPCConfig) -> None:
        self.nominal, self.config = nominal, config
        T = nominal.step_duration_s
        self.N = max(1, round(T / config.dt_s))
        self.h, self.T = T / self.N, T
        bounds = (config.torque_bound_nm, config.sole_moment_bound_nm)
        self.current = LinearizedStep(nominal, self.N, *bounds)
        if config.horizon_steps == 2:
            following = LinearizedStep(nominal.next_step(), self.N, *bounds)
            J = impact_jacobian(
                nominal.theta_rad[-1],
                nominal.L[-1],
                nominal.r_m[-1],
                nominal.rdot_mps[-1],
                nominal.step_vector_m,
                nominal.mass_kg,
            )
            self.to_next_end = following.psi[0] @ J
            self.following = following
        terminal = config._terminal_weights()
        self.rows = [row for row, _ in terminal]
        self.weights = np.array([weight for _, weight in terminal])
        self.mu = None

    def qp(self, theta: float, L: float, s: float):
        cfg, N, h, T, cur = self.config, self.N, self.h, self.T, self.current
        nom = self.nominal
        theta_nom = np.interp(s, nom.s, nom.theta_rad)
        L_nom = np.interp(s, nom.s, nom.L)
        u_nom = float(np.interp(s, nom.s, nom.u_nm))
        j = min(int(s * N), N - 1)
        tau = ((j + 1) / N - s) * T
        (p00, p01, p10, p11), gamma = interval_transition(cur.alpha[j], cur.beta[j], tau)
        Phi = np.array([[p00, p01], [p10, p11]])
        offset_end = cur.psi[j + 1] @ Phi @ np.array([theta - theta_nom, L - L_nom])
        first = cur.psi[j + 1] @ np.array(gamma)
        duration, rest = tau, j + 1
        if tau < 0.5 * h and rest < N:
            first = first + cur.end_sensitivity[:, rest]
            duration += h
            rest += 1
        sens_end = np.column_stack([first, cur.end_sensitivity[:, rest:]])
        low, high = self.bounds(s)
        lo = np.concatenate([[low - u_nom], cur.lo[rest:]])
        hi = np.concatenate([[high - u_nom], cur.hi[rest:]])
        d = np.concatenate(
            [[cfg.torque_weight * duration], np.full(N - rest, cfg.torque_weight * h)]
        )
        sens, offsets = sens_end, offset_end
        if cfg.horizon_steps == 2:
            n_cur = sens_end.shape[1]
            nxt = self.following
            sens = np.zeros((4, n_cur + N))
            sens[:2, :n_cur] = sens_end
            sens[2:, :n_cur] = self.to_next_end @ sens_end
            sens[2:, n_cur:] = nxt.end_sensitivity
            offsets = np.concatenate([offset_end, self.to_next_end @ offset_end])
            lo = np.concatenate([lo, nxt.lo])
            hi = np.concatenate([hi, nxt.hi])
            d = np.concatenate([d, np.full(N, cfg.torque_weight * h)])
        return sens[self.rows], offsets[self.rows], d, lo, hi, u_nom, offset_end, sens_end

    def solve(self, theta: float, L: float, s: float) -> tuple[float, float, int]:
        G, a, d, lo, hi, u_nom, offset_end, sens_end = self.qp(theta, L, s)
        cfg = self.config
        solution = solve_box_lowrank_qp(
            G,
            self.weights,
            a,
            d,
            lo,
            hi,
            self.mu,
            max_iterations=cfg.max_iterations,
            tolerance=cfg.tolerance,
        )
        self.mu = solution.mu
        n_cur = sens_end.shape[1]
        predicted = float(self.nominal.L[-1] + offset_end[1] + sens_end[1] @ solution.u[:n_cur])
        low, high = self.bounds(s)
        return min(max(u_nom + float(solution.u[0]), low), high), predicted, solution.iterations

    def bounds(self, s: float) -> tuple[float, float]:
        """±ū on u and, with the nominal's sole lever λ*, ±s̄ on u + λ*(s)."""
        bound, lever = self.config.torque_bound_nm, self.nominal.sole_lever_nm
        if lever is None:
            return -bound, bound
        c = float(np.interp(s, self.nominal.s, lever))
        sole = self.config.sole_moment_bound_nm
        return max(-bound, -sole - c), min(bound, sole - c)


def _nominals():
    nominals = [synthetic_gait().sagittal]
    if LIBRARY.exists():
        from gaitlib.library import GaitLibrary

        robot = load_cassie()
        from gaitlib.control.gaits import ControlGait

        library = GaitLibrary.open(LIBRARY)
        for gait_id in list(library.gaits)[:2]:
            gait = ControlGait.from_gait(library.gaits[gait_id], gait_id, robot, MPCConfig())
            nominals += [d.sagittal for d in gait.domains.values()]
    return nominals


@pytest.fixture(scope="module")
def sagittal_nominals():
    return _nominals()


@pytest.mark.parametrize(
    "config",
    [
        MPCConfig(),
        MPCConfig(horizon_steps=2, end_theta_weight=0.5),
        MPCConfig(dt_s=0.01, torque_bound_nm=5.0),
    ],
    ids=["default", "two-step", "tight-bound"],
)
def test_mpc_solve_equals_the_reference_qp_over_a_warm_started_step(sagittal_nominals, config):
    """Over a step of ticks (warm-started), torques, predicted L and QP data match."""
    for nominal in sagittal_nominals:
        mpc = AnkleTorqueMPC(config)
        mpc.build(nominal)
        reference = ReferenceMPC(nominal, config)
        rng = np.random.default_rng(11)
        for s in np.arange(0.0, 0.995, 0.0123):
            theta = float(np.interp(s, nominal.s, nominal.theta_rad)) + rng.normal(scale=0.03)
            L = float(np.interp(s, nominal.s, nominal.L)) + rng.normal(scale=3.0)
            qp = mpc.condensed_qp((theta, L), float(s))
            G, a, d, lo, hi, u_nom, offset_end, sens_end = reference.qp(theta, L, float(s))
            for name, got, want in (
                ("G", qp.G, G),
                ("a", qp.a, a),
                ("d", qp.d, d),
                ("lo", qp.lo, lo),
                ("hi", qp.hi, hi),
                ("end_state_offset", qp.end_state_offset, offset_end),
                ("end_state_sensitivity", qp.end_state_sensitivity, sens_end),
            ):
                assert_same(got, want, f"{name} at s = {s:.3f}")
            assert_same(qp.u_nominal_now_nm, u_nom, "u*")
            result = mpc.solve((theta, L), float(s))
            u, predicted, iterations = reference.solve(theta, L, float(s))
            assert not result.fallback
            assert_same(result.u_nm, u, f"u at s = {s:.3f}")
            assert_same(result.predicted_end_L, predicted, f"predicted L at s = {s:.3f}")
            assert result.iterations == iterations
