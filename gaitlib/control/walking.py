"""The walking controller: gait library in, motor torques out, every 0.5 ms.

One tick (:meth:`WalkingController.step`):

1. map the measured state onto the design model (:mod:`gaitlib.control.state_map`);
2. phase ``s = (t − t_touchdown) / T``; end the step on a touchdown (swing contact point at
   the ground plane through the stance foot, or the swing knee spring loaded, after
   ``touchdown_min_phase``) or at ``max_phase``; at every step start pick the gait for the
   estimated incline and reset the first two Bézier coefficients of every output to the
   measured output and rate (no jump in the targets at impacts or gait switches); a step whose
   stance foot is carried off much faster than the last surface, the robot falling back
   relative to it (onto a walkway), is taken back: a *boarding step* on the other foot;
3. targets ``b(s)`` plus the foot-placement corrections of swing_foot_y (the lateral lookup
   table) and swing_foot_x (ALIP one-step-ahead on the sagittal momentum, so the robot can
   follow a commanded speed other than the gait's), blended in with a smoothstep in s;
4. stance toe torque: the gait's toe torque plus the ALIP MPC's correction of the ankle moment
   (|u| ≤ 23 N·m);
5. the other nine torques from the constrained output dynamics ``ÿ = A u + b``
   (:mod:`gaitlib.control.output_dynamics`) with ``ÿ = b̈/T² − kp e − kd ė``.

Faults never raise out of the tick: an unusable state or a failed computation gives a joint
damping stop, a failed MPC its nominal torque, a missing gait the nearest one; each is counted
in :attr:`WalkingController.status`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaitlib.control.config import GaitBand, Tracking, WalkingConfig
from gaitlib.control.double_support import DoubleSupportDynamics
from gaitlib.control.gaits import (
    ControlDomain,
    ControlGait,
    LibraryRefusedError,
    NominalSample,
    bernstein_to_power,
)
from gaitlib.control.interface import RobotState
from gaitlib.control.launch import LaunchPlan, launch_torques, plan_launch
from gaitlib.control.output_dynamics import OUTPUT_NAMES, OutputDynamics, OutputState
from gaitlib.control.placement import DT_S, FootholdPlanner, smoothstep
from gaitlib.control.state_map import StateMap
from gaitlib.control.status import ControllerStatus
from gaitlib.model.cassie import CassieModel, load_cassie, standing_configuration

__all__ = ["ControllerStatus", "WalkingController"]

_X, _Y, _Z = 5, 6, 7  # swing foot output rows


def _wrap(angle: float) -> float:
    """``angle`` wrapped to [-π, π) [rad]."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class _Plane:
    theta_rad: float
    L: float
    r_m: float


@dataclass(frozen=True)
class _Reduced:
    sagittal: _Plane
    lateral: _Plane
    forward_speed_mps: float  # CoM velocity along the slope relative to the stance contact


class WalkingController:
    """Walks Cassie on the gaits of a library (implements the controller interface).

    Args:
        library: A :class:`~gaitlib.library.GaitLibrary` or the path of a library file.
        robot: The design model (default: gaitlib's Cassie).
        config: Settings.

    Raises:
        LibraryRefusedError: the library lacks what the controller needs (no usable gait,
            missing ALIP extras, wrong outputs).
    """

    def __init__(
        self,
        library: object,
        robot: CassieModel | None = None,
        config: WalkingConfig | None = None,
    ) -> None:
        from gaitlib.library import GaitLibrary, LibraryFileError

        self.config = config or WalkingConfig()
        self.robot = robot or load_cassie()
        path = None
        if isinstance(library, str | Path):
            path = Path(library)
            try:
                library = GaitLibrary.open(path)
            except LibraryFileError as err:
                raise LibraryRefusedError(path, None, [str(err)]) from err
        self.library = library
        self._check_model(library, path)
        self.gaits: dict[str, ControlGait] = {}
        for gait_id, gait in library.gaits.items():
            self.gaits[gait_id] = ControlGait.from_gait(
                gait, gait_id, self.robot, self.config.mpc, path
            )
        if not self.gaits:
            raise LibraryRefusedError(path, None, ["it holds no gaits"])
        self._interpolated = self._prebuild_interpolated(library, path)
        self._speed_ladders = self._prebuild_speed_ladders(library, path)
        self.dynamics = OutputDynamics(self.robot)
        self.double_support = DoubleSupportDynamics(self.robot)
        self._launch: LaunchPlan | None = None
        self.state_map = StateMap(self.robot)
        self._momentum_data = self.robot.pinocchio.createData()
        self._mass = self.robot.total_mass
        names = self.robot.actuator_names
        self._toe_index = {side: names.index(f"{side}-foot") for side in ("left", "right")}
        self.gear_ratios = np.array(
            [
                next(a.gear_ratio for a in self.robot.description.actuators if a.joint == n)
                for n in names
            ]
        )
        self._limit = self.robot.torque_limits() * self.config.torque_scale_limit
        self._neg_limit = -self._limit  # np.clip costs ~8 µs a call; minimum(maximum()) ~1.5
        self._shin_q = {side: self.robot.index(f"{side}-shin") + 1 for side in ("left", "right")}
        self._leg_q = {
            side: tuple(self.robot.index(f"{side}-{j}") + 1 for j in ("knee", "shin", "tarsus"))
            for side in ("left", "right")
        }
        standing = standing_configuration(self.robot)
        self._closure_sum = {
            side: float(sum(standing[i - 1] for i in self._leg_q[side]))
            for side in ("left", "right")
        }
        self._toe_axis_y = self._toe_axis_components()
        self._hip_yaw_up = {
            side: float(np.sign(a[2])) for side, a in self._joint_axes_world("hip-yaw").items()
        }
        self._heading_rad = 0.0
        self._launch_kp = np.tile(self.config.launch_kp_Nm_per_rad, 2)
        self._launch_kd = np.tile(self.config.launch_kd_Nms_per_rad, 2)
        self._joint_kp = np.tile(self.config.joint_kp_Nm_per_rad, 2)
        self._joint_kd = np.tile(self.config.joint_kd_Nms_per_rad, 2)
        self._kp = np.array(self.config.kp_per_s2)
        self._kd = np.array(self.config.kd_per_s)
        self._bands = self.config.gait_bands
        if self.config.nearest_incline:
            stored = sorted({g.incline_deg for g in self.gaits.values()})
            edges = [-90.0] + [(a + b) / 2 for a, b in itertools.pairwise(stored)]
            self._bands = tuple(GaitBand(e, i) for e, i in zip(edges, stored, strict=True))
        self._command_mps: float | None = None
        self._forget_the_walk()
        self._footholds = FootholdPlanner(self.config)
        self.status = ControllerStatus()
        self.start_gait = self._nearest_gait(0.0)
        self._reset_step(self.start_gait, "right", 0.0, None)

    # --- setup ------------------------------------------------------------------------------
    def _check_model(self, library, path) -> None:
        model = library.model
        problems = []
        if tuple(model.output_names) != OUTPUT_NAMES:
            problems.append(f"outputs {tuple(model.output_names)} are not {OUTPUT_NAMES}")
        if tuple(model.joint_names) != self.robot.joint_names:
            problems.append("its joint names differ from the design model's")
        if tuple(model.actuator_names) != self.robot.actuator_names:
            problems.append("its actuator names differ from the design model's")
        if problems:
            raise LibraryRefusedError(path, None, problems)

    def _prebuild_interpolated(self, library, path) -> dict[float, ControlGait]:
        if not self.config.interpolate:
            return {}
        inclines = [g.incline_deg for g in self.gaits.values()]
        step = self.config.interpolation_step_deg
        grid = np.arange(math.floor(min(inclines)), max(inclines) + 1e-9, step)
        speed = self._nearest_gait(0.0).speed_mps
        built = {}
        for incline in grid:
            gait = library.gait_at(float(incline), speed, clamp=True)
            gait_id = f"interpolated_{incline:+.1f}deg"
            built[float(incline)] = ControlGait.from_gait(
                gait, gait_id, self.robot, self.config.mpc, path
            )
        return built

    def _joint_axes_world(self, joint: str) -> dict[str, np.ndarray]:
        """World axis of ``{side}-{joint}`` at the neutral pose, per side (from the Jacobian)."""
        model = self.robot.pinocchio
        data = model.createData()
        q = pin.neutral(model)
        pin.computeJointJacobians(model, data, q)
        out = {}
        for side in ("left", "right"):
            jid = model.getJointId(f"{side}-{joint}")
            J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)
            out[side] = np.array(J[3:6, model.idx_vs[jid]])
        return out

    def _prebuild_speed_ladders(self, library, path) -> dict[float, list[ControlGait]]:
        """Per stored incline with gaits at several speeds: interpolated gaits every
        ``speed_ladder_step_mps`` between the slowest and the fastest (``gait_at``)."""
        if self.config.speed_ladder_step_mps <= 0:
            return {}
        ladders = {}
        for incline in sorted({g.incline_deg for g in self.gaits.values()}):
            speeds = sorted({g.speed_mps for g in self.gaits.values() if g.incline_deg == incline})
            if len(speeds) < 2:
                continue
            grid = np.arange(speeds[0], speeds[-1] + 1e-9, self.config.speed_ladder_step_mps)
            rungs = []
            for speed in grid:
                gait = library.gait_at(incline, float(speed), clamp=True)
                gait_id = f"interpolated_{incline:+.1f}deg_{speed:.2f}mps"
                rungs.append(
                    ControlGait.from_gait(gait, gait_id, self.robot, self.config.mpc, path)
                )
            ladders[incline] = rungs
        return ladders

    def _toe_axis_components(self) -> dict[str, float]:
        """World-y component of each toe joint axis at the neutral pose (sign of u → τ)."""
        return {side: float(a[1]) for side, a in self._joint_axes_world("foot").items()}

    def _nearest_gait(self, incline_deg: float, speed_mps: float | None = None) -> ControlGait:
        """The gait nearest in incline; among those (within 0.5°), nearest in speed."""
        speed = self.config.start_speed_mps if speed_mps is None else speed_mps
        best = min(abs(g.incline_deg - incline_deg) for g in self.gaits.values())
        near = [g for g in self.gaits.values() if abs(g.incline_deg - incline_deg) <= best + 0.5]
        return min(near, key=lambda g: abs(g.speed_mps - speed))

    # --- interface --------------------------------------------------------------------------
    def set_command(self, forward_speed_mps: float) -> None:
        """Walk at ``forward_speed_mps`` [m/s] relative to the ground under the robot."""
        value = float(forward_speed_mps)
        self._command_mps = value if math.isfinite(value) else None

    def reset(self, state: RobotState) -> None:
        """Start a right-stance step at ``state.time_s`` from the measured outputs."""
        self.status = ControllerStatus(time_s=float(state.time_s))
        mapped = self.state_map.design_state(state)
        out = None
        if mapped is not None:
            try:
                out = self._outputs(*mapped, "right")
            except Exception:  # reset keeps going with the nominal start
                out = None
        self._forget_the_walk()
        self._reset_step(self.start_gait, "right", float(state.time_s), out)
        self._launch = None
        if mapped is not None:
            x, y, z, w = mapped[0][3:7]
            self._heading_rad = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        if mapped is not None and self.config.launch_duration_s > 0:
            try:
                pitch = float(self.start_gait.domains["right"].alpha[1, 0])
                self._launch = plan_launch(
                    self.robot,
                    self.double_support,
                    self.config,
                    pitch,
                    *mapped,
                    float(state.time_s),
                )
            except Exception:  # no launch without a usable first state
                self._launch = None

    def step(self, state: RobotState, t: float) -> dict[str, float]:
        """Motor-side torques [N·m] by actuator name; never raises."""
        st = self.status
        st.time_s = float(t)
        try:
            mapped = self.state_map.design_state(state)
            if mapped is None or not math.isfinite(t):
                st.count("invalid_state", "state missing or not finite")
                return self._damping(state)
            joint = self._tick(*mapped, float(t))
            if not np.isfinite(joint).all():
                st.count("tick_error", "non-finite torque")
                return self._damping(state)
        except Exception as err:  # the tick must never raise
            st.count("tick_error", f"{type(err).__name__}: {err}")
            return self._damping(state)
        motor = joint / self.gear_ratios
        return dict(zip(self.robot.actuator_names, motor.tolist(), strict=True))

    def _forget_the_walk(self) -> None:
        """Clear what the controller learns while walking (construction and ``reset``)."""
        self._incline = 0.0
        self._speed_bias_mps = 0.0
        self._steps_beyond_window = 0  # signed: consecutive steps with an error beyond it
        self._last_step_speed_mps: float | None = None
        self._surface_speed_mps: float | None = None
        self._swing_spring_rad = 0.0
        self._step_speed = [0.0, 0, 0.0]  # sums of CoM speed and command over the step, ticks
        self._boarding_gain_mps = 0.0  # > 0: the next step start is a boarding step
        self._after_boarding = False
        self._belt_floor_x_m: float | None = None  # world x the footholds may not land behind

    # --- the tick ---------------------------------------------------------------------------
    def _rigid(self, q: np.ndarray, v: np.ndarray, sides) -> None:
        """Replace the spring deflections of ``sides`` by the rigid closure (in place).

        Feeding the measured knee-spring and tarsus angles of a swinging leg back through the
        outputs is non-collocated feedback across the springs and excites a ~25 Hz tarsus
        oscillation (measured); the design model's rigid leg is used instead: shin = 0 and
        knee + tarsus = its standing value (the closure holds that within 1e-4 rad on the gait).
        """
        for side in sides:
            knee, shin, tarsus = self._leg_q[side]
            q[shin] = 0.0
            q[tarsus] = self._closure_sum[side] - q[knee]
            v[shin - 1] = 0.0
            v[tarsus - 1] = -v[knee - 1]

    def _tick(self, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
        st, cfg = self.status, self.config
        swing = "left" if self._stance == "right" else "right"
        # The swing knee spring as measured (the touchdown test reads its load), before the
        # swing leg is made rigid.
        self._swing_spring_rad = float(q[self._shin_q[swing]])
        self._rigid(q, v, ("left", "right") if cfg.rigid_stance_springs else (swing,))
        if self._launch is not None:
            plan = self._launch
            if t < plan.t_end_s:
                s = plan.phase(t)
                st.phase, st.mpc_status = s, "launch"
                tau = launch_torques(
                    plan,
                    self.double_support,
                    cfg,
                    self.robot.actuator_indices,
                    (self._launch_kp, self._launch_kd),
                    q,
                    v,
                    s,
                )
                return np.minimum(np.maximum(tau, self._neg_limit), self._limit)
            self._launch = None
            first = self._outputs(q, v, "right")
            gait = self._select_gait()
            self._reset_step(gait, "right", t, first, first=self.config.shift_first_step)
        out = self._outputs(q, v, self._stance)
        T = self._gait.step_duration_s
        s = (t - self._t0) / T
        if s >= cfg.touchdown_min_phase and self._touched_down(out, s):
            self._begin_next_step(q, v, t, forced=s >= cfg.max_phase)
            out = self._outputs(q, v, self._stance)
            s = 0.0
        elif self._boarding(q, v, out, t):
            out = self._outputs(q, v, self._stance)
            s = 0.0
        st.phase, st.stance, st.gait_id = s, self._stance, self._gait.gait_id
        domain = self._domain
        self._update_incline(out, v, s)

        sc = min(max(s, 0.0), 1.0)
        basis = sc**self._exponents  # 1, s, s², …
        yd = self._powers @ basis
        dyd = self._powers_d @ basis[:-1] / T
        ddyd = self._powers_dd @ basis[:-2] / T**2
        if s >= 1.0:  # late: hold the targets, but keep the swing foot going down
            dyd, ddyd = dyd * 0.0, ddyd * 0.0
            yd[_Z] -= cfg.late_descent_mps * (s - 1.0) * T
            dyd[_Z] = -cfg.late_descent_mps
        nominal = domain.nominal(sc)
        target = self._target_mps()
        dv = 0.0 if target is None else target - self._gait.speed_mps
        self._heading_correction(q, sc, yd, nominal, out)
        reduced = self._reduced_state(
            q, v, out.stance_point_world_m, out.stance_point_velocity_world_mps
        )
        if self._command_mps is not None:  # the step's means, for the speed integral
            self._step_speed[0] += reduced.forward_speed_mps
            self._step_speed[1] += 1
            self._step_speed[2] += self._command_mps
        st.alip_state = (
            reduced.sagittal.theta_rad,
            reduced.sagittal.L,
            reduced.lateral.theta_rad,
            reduced.lateral.L,
        )
        st.alip_nominal = (
            nominal.theta_sagittal_rad,
            nominal.L_sagittal,
            nominal.theta_lateral_rad,
            nominal.L_lateral,
        )
        y_end = float(self._alpha[_Y, -1])
        self._watch_surface(out, s)
        slope = math.tan(math.radians(st.incline_estimate_deg))
        if self._belt_floor_x_m is not None:
            # where the swing foot lands in the world, as the stance foot moves on
            v_stance = self._surface_speed_mps or 0.0
            land = float(out.stance_point_world_m[0]) + v_stance * T * max(0.0, 1.0 - sc)
            self._footholds.sagittal_floor_m = (
                self._belt_floor_x_m - land - float(self._alpha[_X, -1])
            )
        self._footholds.apply(
            domain, reduced, sc, T, y_end, dv, (yd, dyd, ddyd), st, nominal, slope
        )
        if cfg.terrain_height_correction:
            # The gait lands its swing foot on its own slope; on a steeper or shallower one
            # (a band's gait, e.g. the 15° gait at 19.5°) move the height target onto the
            # estimated slope, blended in over the step (measured without: touchdowns at
            # s ≈ 0.85, the robot slowed and its footholds widened to the bound).
            rise = math.tan(math.radians(self._gait.incline_deg)) - slope
            w, dw, ddw = smoothstep(sc)
            x, dx, ddx = yd[_X], dyd[_X], ddyd[_X]
            yd[_Z] -= rise * x * w
            dyd[_Z] -= rise * (dx * w + x * dw / T)
            ddyd[_Z] -= rise * (ddx * w + 2 * dx * dw / T + x * ddw / T**2)

        e = out.y - yd
        de = out.dy - dyd
        st.output_error = e
        ydd = ddyd - self._kp * e - self._kd * de

        tau_nominal = nominal.tau
        toe = self._toe_index[self._stance]
        tau_toe = float(tau_nominal[toe])
        if cfg.use_mpc:
            self._mpc_countdown -= 1
            # Past s = 1 (waiting for a late touchdown) the step has no time left to plan
            # over: the last correction is held.
            if self._mpc_countdown <= 0 and sc < 1.0:  # the paper's MPC ran slower too
                self._mpc_countdown = cfg.mpc_period_ticks
                theta, L = reduced.sagittal.theta_rad, reduced.sagittal.L
                # The MPC drives L to the gait's end value; for a commanded speed other than the
                # gait's, aim m H δv higher (passed as a state offset, ≈ cosh(ℓ t_left) of it).
                # Only for the part of the command beyond the library's speeds at this incline
                # (inside them the speed ladder follows the command).
                H = domain.mean_height_m
                ell_t = math.sqrt(9.80665 / H) * T * max(0.0, 1.0 - sc)
                L -= self._mass * H * self._speed_beyond_library() / math.cosh(ell_t)
                result = domain.mpc.solve((theta, L), sc)
                st.mpc_status = result.status.value
                if result.fallback:
                    st.count("mpc", result.status.value)
                self._mpc_correction = result.u_nm - nominal.u_sagittal_nm
                st.ankle_moment_nm = result.u_nm
            # Ground moment about +y = −τ (axis · y) + (terms the forces set): δτ = −δu / a_y.
            correction = -self._mpc_correction / self._toe_axis_y[self._stance]
            # Fade the correction in after touchdown: the foot is barely loaded at impact and a
            # full ankle torque then rolls it onto its toe or heel (measured: the sole bounces).
            ramp = cfg.stance_toe_ramp_s
            tau_toe += correction * (min(1.0, (t - self._t0) / ramp) if ramp > 0 else 1.0)
            bound = cfg.mpc.torque_bound_nm
            tau_toe = min(max(tau_toe, -bound), bound)
        if cfg.tracking is Tracking.JOINT_PD:
            dq, dv = OutputDynamics.joint_corrections(out, e, de)
            tau = cfg.feedforward_scale * tau_nominal + self._joint_kp * dq + self._joint_kd * dv
            tau[toe] = tau_toe
        else:
            tau = OutputDynamics.solve_inputs(
                out, ydd, toe, tau_toe, tau_nominal, cfg.output_damping
            )
        return np.minimum(np.maximum(tau, self._neg_limit), self._limit)

    def _boarding(self, q: np.ndarray, v: np.ndarray, out: OutputState, t: float) -> bool:
        """A boarding step: the new stance foot is carried forward much faster than the last.

        Between ``boarding_window_s`` and ``boarding_latest_s`` into a step, two tests, both
        against ``boarding_speed_mps`` (Δv): the stance contact has moved Δv or more faster
        than the last step's surface for half of ``boarding_window_s`` on end (the foot came
        down on a moving walkway), and the sagittal momentum about it is at least m H Δv below
        the gait's (the robot falls backwards relative to it). Measured misfires of weaker
        tests: a foot landing on a fast treadmill lags the belt for 10-20 ms (-0.9 against
        -1.85 m/s at 2 m/s on 8°), and the contact point's velocity spikes for a few ms at
        impacts on stationary ground; taking those steps back made the robot fall.

        Onto a walkway much faster than the robot walks the robot cannot stay on the foot:
        its CoM is still behind the walkway's edge and slower than the belt, and the capture
        point relative to the belt lies behind the edge, on the ground (measured at 1.2 m/s:
        0.23 m behind it). The step is taken back: the last stance foot, still on the slower
        ground, carries the robot again and this foot swings once more, held where it is and
        placed by the sagittal law for a landing on a surface that much faster. Over the
        ground foot the CoM gains the speed it lacked. Returns whether the step restarted.
        """
        cfg = self.config
        window = self._board_window
        if window is None:
            return False
        elapsed = t - self._t0
        if elapsed > cfg.boarding_latest_s:
            self._board_window = None
            return False
        previous = self._surface_speed_mps
        if previous is None:
            return False
        # the run of consecutive ticks with the foot that much faster (sum of speeds, ticks):
        # the contact point's velocity spikes for a few ms at impacts and as the sole rolls
        speed = float(out.stance_point_velocity_world_mps[0])
        if speed - previous >= cfg.boarding_speed_mps:
            window[0] += speed
            window[1] += 1
        else:
            window[0] = window[1] = 0
        if elapsed < cfg.boarding_window_s or window[1] * DT_S < 0.5 * cfg.boarding_window_s:
            return False
        gain = window[0] / window[1] - previous
        domain = self._domain
        s = min(max(elapsed / self._gait.step_duration_s, 0.0), 1.0)
        reduced = self._reduced_state(
            q, v, out.stance_point_world_m, out.stance_point_velocity_world_mps
        )
        deficit = float(domain.nominal(s).L_sagittal) - reduced.sagittal.L
        if not deficit >= self._mass * domain.mean_height_m * cfg.boarding_speed_mps:
            return False
        self._board_window = None
        self.status.boarding_steps += 1
        back = "left" if self._stance == "right" else "right"
        self._boarding_gain_mps = gain
        # The belt foot, carried at the belt's speed, is all on the belt now: the footholds of
        # the boarding step and the next may not land behind it (the edge is behind).
        self._belt_floor_x_m = float(out.stance_point_world_m[0])
        self._reset_step(self._gait, back, t, self._outputs(q, v, back))
        return True

    def _watch_surface(self, out: OutputState, s: float) -> None:
        """Median stance-foot speed over s ∈ [0.05, 0.25]; at s = 0.25 a change of more than
        ``surface_change_mps`` from the last step's widens this step's sagittal range on the
        side that recovers from it.

        Measured on the 20° treadmill at 1.5 m/s (belt −1.4 m/s in x), where stance feet slip
        early in stance: a foot that bounced for 20 ms (+0.2 m/s) pulled that step's mean to
        −1.0 m/s. The median read −1.2 m/s there, and the next step's −1.4 m/s then passed for
        a change back. With both sides widened, a −0.62 m offset was used at once and the
        robot fell at 49.6 s; widening one side only, it walks the 50 s.
        """
        window = self._surface_window
        if 0.05 <= s <= 0.25:
            window.append(float(out.stance_point_velocity_world_mps[0]))
        elif s > 0.25 and window:
            speed = float(np.median(window))
            window.clear()
            previous, self._surface_speed_mps = self._surface_speed_mps, speed
            if previous is not None and abs(speed - previous) > self.config.surface_change_mps:
                # A surface moving further forward than the last (onto a walkway) leaves the
                # robot slow relative to it: shorter steps; one moving further back (off a
                # walkway, onto a treadmill): longer steps. The other side keeps its bound,
                # so a misread (a slipping foot) cannot open both.
                faster = speed > previous
                self._footholds.widen_sagittal(shorter=faster, longer=not faster)
                self.status.surface_changes += 1

    def _overspeed_mps(self) -> float:
        """Last step's mean speed minus the speed aimed for (the gait's without a command)."""
        measured = self._last_step_speed_mps
        if measured is None:
            return 0.0
        target = self._target_mps()
        return measured - (self._gait.speed_mps if target is None else target)

    def _speed_beyond_library(self) -> float:
        """Commanded speed minus the nearest speed the library has at the current incline."""
        target = self._target_mps()
        if target is None:
            return 0.0
        speeds = [
            g.speed_mps for g in self.gaits.values() if g.incline_deg == self._gait.incline_deg
        ]
        if not speeds:
            speeds = [self._gait.speed_mps]
        return target - min(max(target, min(speeds)), max(speeds))

    def _target_mps(self) -> float | None:
        """The speed aimed for: the command plus the integral correction [m/s]."""
        if self._command_mps is None:
            return None
        return self._command_mps + self._speed_bias_mps

    def _update_speed_bias(self) -> None:
        """Integrate the ended step's mean command − mean speed (``speed_integral_gain``),
        except during a command ramp; an error beyond ``speed_integral_window_mps`` counts,
        at the window's size, only if it unwinds the bias or has persisted
        ``speed_integral_persist_steps`` steps."""
        speed_sum, ticks, command_sum = self._step_speed
        cfg = self.config
        if ticks == 0 or self._command_mps is None:
            return
        if abs(self._command_mps - self._step_start_command_mps) > 0.05:
            # a ramp: lagging it is not a model bias (wound up, it overshot 2 m/s)
            self._steps_beyond_window = 0
            return
        error = (command_sum - speed_sum) / ticks
        window = cfg.speed_integral_window_mps
        if abs(error) > window:
            # A transient (a surface change, a push), not a model bias, unless it persists or
            # unwinds the bias; those are integrated at the window's size. Measured: ground →
            # 20° treadmill, a +0.42 m/s bias, built while the robot walked 0.1-0.2 m/s slow,
            # stayed put while it sped up to 2.4 m/s, and it fell; after the ramp to 2 m/s
            # on 8°, the robot walked 0.31 m/s slow step after step, the integral ignored it
            # and the robot drifted off the back of the belt.
            same = self._steps_beyond_window * error > 0
            count = abs(self._steps_beyond_window) + 1 if same else 1
            self._steps_beyond_window = int(math.copysign(count, error))
            persistent = count >= cfg.speed_integral_persist_steps
            if not persistent and error * self._speed_bias_mps >= 0.0:
                return
            error = math.copysign(window, error)
        else:
            self._steps_beyond_window = 0
        bound = cfg.max_speed_bias_mps
        bias = self._speed_bias_mps + cfg.speed_integral_gain * error
        self._speed_bias_mps = min(max(bias, -bound), bound)
        self.status.speed_bias_mps = self._speed_bias_mps

    def _heading_correction(
        self, q: np.ndarray, s: float, yd: np.ndarray, nominal: NominalSample, out: OutputState
    ) -> None:
        """Turn the pelvis back to the start heading (plus the gait's own yaw sway) with the
        stance hip yaw, and land the swing foot along it (the nine outputs leave the heading
        free: without this the walking direction drifted until the robot walked 0.5 m/s
        sideways after 25 steps, measured).

        The swing hip-yaw target is corrected by the swing sole's own heading error, less the
        part the hip-yaw joint's tracking error explains: what remains is the pelvis yaw error
        plus the yaw the hip roll and pitch give the foot (large on a slope, where the foot
        is pitched: aiming by the pelvis alone, the feet landed 0.1-0.2 rad toed out at
        1.3-1.5 m/s on 15-20°, and the lateral footholds widened to their bound, measured)."""
        gain = self.config.heading_gain
        if gain <= 0.0:
            return
        x, y, z, w = q[3:7]
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        error = _wrap(yaw - self._heading_rad - nominal.pelvis_yaw_rad)
        error = min(max(error, -0.3), 0.3)
        swing = "left" if self._stance == "right" else "right"
        # stance foot fixed: pelvis yaw = foot yaw − axis_z · q_stance_yaw
        yd[2] += gain * self._hip_yaw_up[self._stance] * error
        # swing foot heading ≈ (pelvis yaw, hip roll and pitch) + axis_z · q_swing_yaw
        axis = self._hip_yaw_up[swing]
        foot = _wrap(out.swing_heading_rad - self._heading_rad - nominal.swing_heading_rad)
        foot -= axis * (float(out.y[3]) - float(yd[3]))
        foot = min(max(foot, -0.3), 0.3)
        yd[3] -= gain * axis * foot * smoothstep(s)[0]
        self.status.heading_error_rad = error

    def _outputs(self, q: np.ndarray, v: np.ndarray, stance: str) -> OutputState:
        needs_dynamics = self.config.tracking is Tracking.OUTPUT_LINEARIZATION
        return self.dynamics.evaluate(q, v, stance, dynamics=needs_dynamics)

    def _reduced_state(
        self, q: np.ndarray, v: np.ndarray, contact: np.ndarray, contact_velocity: np.ndarray
    ) -> _Reduced:
        """ALIP coordinates about the stance contact (the conventions of gaitlib.alip).

        The same quantities as :func:`gaitlib.alip.reduced_state` with gravity along −z and
        forward along world x (the axis the library's ``alip/*`` extras were computed with;
        the pelvis heading would differ by the gait's yaw sway and shift θ_lat by ~0.03 rad),
        computed without its input checks to save ~100 µs a tick. The CoM velocity is taken
        relative to the stance contact point's (the belt's on a treadmill or walkway: measured
        in the world frame, L was off by m·z·v_belt ≈ 15 kg·m²/s at 0.5 m/s, the whole nominal).
        """
        data = self._momentum_data
        momentum = pin.computeCentroidalMomentum(self.robot.pinocchio, data, q, v)
        m = self._mass
        c = data.com[0]
        vc = momentum.linear / m - contact_velocity
        rho = c - contact
        k = momentum.angular
        # L about the contact = k_G + rho × m v_c
        Lx = k[0] + m * (rho[1] * vc[2] - rho[2] * vc[1])
        Ly = k[1] + m * (rho[2] * vc[0] - rho[0] * vc[2])
        fx, fy = 1.0, 0.0
        rho_f, rho_l = rho[0] * fx + rho[1] * fy, -rho[0] * fy + rho[1] * fx
        L_f, L_l = Lx * fx + Ly * fy, -Lx * fy + Ly * fx
        # Forward speed along the estimated slope, as the command and the gaits' speeds are
        # meant: the horizontal component alone read cos(incline) slow, the speed integral
        # made up the 3-6 % and the robot walked off the front of a 15-20° belt (measured).
        slope = math.radians(self._incline)
        return _Reduced(
            _Plane(math.atan2(rho_f, rho[2]), L_l, math.hypot(rho_f, rho[2])),
            _Plane(math.atan2(rho_l, rho[2]), -L_f, math.hypot(rho_l, rho[2])),
            float(vc[0] * math.cos(slope) + vc[2] * math.sin(slope)),
        )

    def _touched_down(self, out: OutputState, s: float) -> bool:
        """The swing knee spring loaded beyond ``touchdown_load_spring_rad``, or the swing
        sole at the ground (its lower point within ``touchdown_height_m`` of the stance sole's
        lower point, plus the incline's rise over the step) and descending or its spring
        loaded beyond ``touchdown_spring_rad``. The lower sole points, not the contact frames,
        because the stance foot often rolls onto its toe late in the step, lifting its contact
        frame. The load test alone catches a touchdown the geometry misses: 1° of lag in the
        incline estimate moves the expected ground 1 cm at a 0.6 m step (measured: missed
        touchdowns, forced step ends and a fall on a tilting treadmill)."""
        cfg = self.config
        if s >= cfg.max_phase:
            return True
        spring = abs(self._swing_spring_rad)
        if spring > cfg.touchdown_load_spring_rad:
            return True
        rise = out.y[_X] * math.tan(math.radians(self.status.incline_estimate_deg))
        height = out.swing_sole_low_m - out.stance_sole_low_m - rise
        if height < cfg.touchdown_height_m and (
            out.dy[_Z] < 0.0 or spring > cfg.touchdown_spring_rad
        ):
            return True
        # Late and stalled: past s = 1 the target descends at late_descent_mps; a foot that
        # no longer descends within reach of the ground is standing on it (measured: on a
        # tilting treadmill the foot stood still 1.2 cm "above" the lagging incline's ground).
        late = s >= 1.0 + 0.01 / max(self._gait.step_duration_s, 1e-3)
        return late and out.dy[_Z] > -0.1 and height < cfg.touchdown_stalled_height_m

    def _update_incline(self, out: OutputState, v: np.ndarray, s: float) -> None:
        """Low-pass the stance sole's pitch while the foot is flat (mid-stance, not rotating)."""
        if not 0.2 <= s <= 0.8:
            return
        x_axis = out.stance_rotation[:, 0]
        if abs(out.stance_pitch_rate_radps) > 0.3:
            return
        measured = math.degrees(math.atan2(x_axis[2], math.hypot(x_axis[0], x_axis[1])))
        dt = 0.0005
        a = dt / (dt + self.config.incline_filter_s)
        self._incline += a * (measured - self._incline)
        self.status.incline_estimate_deg = self._incline

    def _select_gait(self) -> ControlGait:
        incline = self._incline
        if self._interpolated:
            key = min(self._interpolated, key=lambda k: abs(k - incline))
            return self._interpolated[key]
        bands = self._bands
        band = bands[0]
        for candidate in bands:
            if incline >= candidate.from_incline_deg:
                band = candidate
        target = self._target_mps() if self.config.select_by_speed else None
        speed = target
        measured = self._last_step_speed_mps
        window = self.config.speed_ladder_window_mps
        if speed is not None and measured is not None:
            # The orbit nearest the robot's state, not the command: a robot 0.5 m/s slower
            # than commanded (just onto a walkway) that takes the commanded gait's longer step
            # brakes itself further and fell backwards (measured). Placement and MPC steer the
            # rest of the way.
            speed = min(max(speed, measured - window), measured + window)
            # But not up and away from the command: a robot far faster than it (just off a
            # walkway) that took ever faster gaits, longer steps on top of the braking ones,
            # braked to a standstill and fell backwards (measured).
            speed = min(speed, max(target, self._gait.speed_mps))
        gait = self._nearest_gait(band.gait_incline_deg, speed)
        ladder = self._speed_ladders.get(gait.incline_deg)
        if ladder is not None and speed is not None:
            # A few rungs per step at most: speed changes become gradual gait changes.
            rung = min(range(len(ladder)), key=lambda i: abs(ladder[i].speed_mps - speed))
            current = next((i for i, g in enumerate(ladder) if g is self._gait), None)
            if current is not None:
                most = self.config.speed_ladder_max_rungs
                rung = current + max(-most, min(most, rung - current))
                # Hysteresis: a target between two rungs flipped the gait every step.
                if (
                    abs(ladder[current].speed_mps - speed)
                    < 0.75 * self.config.speed_ladder_step_mps
                ):
                    rung = current
            gait = ladder[rung]
        if abs(gait.incline_deg - band.gait_incline_deg) > 0.5:
            self.status.count(
                "gait_missing",
                f"no gait at {band.gait_incline_deg}°; using {gait.gait_id}",
            )
        return gait

    def _begin_next_step(self, q, v, t, forced: bool) -> None:
        st = self.status
        if forced:
            st.count("forced_step", "no touchdown detected by the end of the step")
        st.steps += 1
        speed_sum, ticks, _ = self._step_speed
        self._last_step_speed_mps = speed_sum / ticks if ticks else None
        if not forced:
            self._update_speed_bias()
        stance = "left" if self._stance == "right" else "right"
        out = self._outputs(q, v, stance)
        self._reset_step(self._select_gait(), stance, t, out)

    def _reset_step(
        self, gait: ControlGait, stance: str, t0: float, out, first: bool = False
    ) -> None:
        """Start a step: the gait's curves with α₀, α₁ moved to the measured output and rate.

        The first step after the launch starts far from the gait (feet side by side); it keeps
        the nominal shape shifted onto the measured outputs (all coefficients move by
        ``y − α₀``), except swing_foot_z and swing_foot_pitch, which must end on the ground.
        """
        self._gait, self._stance, self._t0 = gait, stance, t0
        self._domain: ControlDomain = gait.domains[stance]
        alpha = self._domain.alpha.copy()
        if out is not None and first:
            shift = out.y - alpha[:, 0]
            shift[[_Z, 8]] = 0.0
            alpha += shift[:, None]
        if out is not None:
            M = alpha.shape[1] - 1
            alpha[:, 0] = out.y
            alpha[:, 1] = out.y + out.dy * gait.step_duration_s / M
        self._alpha = alpha
        self._footholds.reset()
        boarding, self._boarding_gain_mps = self._boarding_gain_mps, 0.0
        # A boarding step and the step after it: no check (the first's stance foot is the one
        # that was checked, the second's lands on the faster surface on purpose), and both keep
        # the floor behind the belt foot.
        boarding_pair = boarding > 0 or self._after_boarding
        check = self.config.boarding_speed_mps > 0 and not boarding_pair
        self._board_window = [0.0, 0] if check else None
        if not boarding_pair:
            self._belt_floor_x_m = None
        self._after_boarding = boarding > 0
        if boarding > 0:
            if out is not None:  # the swing foot stays where it is, plus the sagittal offset
                alpha[_X, 2:] = out.y[_X]
            self._footholds.landing_speed_mps = boarding
            self._footholds.widen_sagittal(shorter=True, longer=True)
        if self._overspeed_mps() > self.config.overspeed_mps > 0:
            # Much faster than aimed for (just off a walkway onto still ground): the braking
            # direction gets the raised bound, the other keeps the usual one.
            self._footholds.widen_sagittal(shorter=False, longer=True)
            self.status.overspeed_steps += 1
        self._surface_window: list[float] = []
        self._step_speed = [0.0, 0, 0.0]
        self._step_start_command_mps = self._command_mps or 0.0
        self._mpc_countdown = 0
        self._mpc_correction = 0.0
        self._powers = alpha @ bernstein_to_power(alpha.shape[1] - 1)
        k = np.arange(alpha.shape[1], dtype=float)
        self._exponents = k
        self._powers_d = self._powers[:, 1:] * k[1:]  # d/ds and d²/ds² of the power basis
        self._powers_dd = self._powers[:, 2:] * (k[2:] * (k[2:] - 1.0))
        self._domain.mpc.reset_warm_start()

    def _damping(self, state: RobotState) -> dict[str, float]:
        """Damping stop: motor torque −d q̇ / gear per motor (0 for an unreadable rate)."""
        out = {}
        rates = getattr(state, "joint_velocity_radps", {}) or {}
        for name, gear in zip(self.robot.actuator_names, self.gear_ratios, strict=True):
            try:
                rate = float(rates.get(name, 0.0))
            except (TypeError, ValueError):
                rate = 0.0
            if not math.isfinite(rate):
                rate = 0.0
            out[name] = -self.config.damping_Nms_per_rad * rate / gear
        return out


def joint_torques(controller: WalkingController, motor: Mapping[str, float]) -> np.ndarray:
    """Joint-side torques (10,) [N·m] in design actuator order from motor-side torques."""
    names = controller.robot.actuator_names
    return np.array([motor[n] for n in names]) * controller._gear
