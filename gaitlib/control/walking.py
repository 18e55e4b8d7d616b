"""The walking controller: gait library in, motor torques out, every 0.5 ms.

:class:`WalkingController` orchestrates small collaborators, each with its own settings
(sections of :class:`~gaitlib.control.config.WalkingConfig`) and its own module:

==========================  ===================================================================
collaborator                what it decides
==========================  ===================================================================
``StateMap``, ``RigidLegs`` the measured state in design coordinates, the swing leg made rigid
``OutputDynamics``          the nine outputs ``y = h(q)`` and ``ÿ = A u + b``
``TouchdownDetector``       when a step ends (:mod:`~gaitlib.control.touchdown`)
``StepUpReflex``            a swing foot caught on an edge lifted (:mod:`~gaitlib.control.step_up`)
``InclineEstimator``        the incline under the stance foot (:mod:`~gaitlib.control.incline`)
``GaitBank``/``Selector``   each step's gait (:mod:`~gaitlib.control.gait_selection`)
``SpeedTracker``            the speed aimed for (:mod:`~gaitlib.control.speed_tracking`)
``SurfaceWatch``            moving surfaces, boarding steps (:mod:`~gaitlib.control.surface_watch`)
``StepCurves``              the step's Bézier targets (:mod:`~gaitlib.control.step_targets`)
``HeadingKeeper``           the start heading (:mod:`~gaitlib.control.heading`)
``FootholdPlanner``         lateral and sagittal footholds (:mod:`~gaitlib.control.placement`)
``AnkleController``         the stance toe torque and the MPC (:mod:`~gaitlib.control.ankle`)
``OutputTracker``           the other nine torques (:mod:`~gaitlib.control.tracking`)
``TickMath``                targets to torques, NumPy or C (:mod:`~gaitlib.control.tick_math`)
==========================  ===================================================================

One tick (:meth:`WalkingController.step`): map the state; phase ``s = (t − t_touchdown) / T``;
end the step on a touchdown or take a boarding step back (either starts a step: the gait for
the estimated incline and the speed aimed for, its curves started at the measured outputs);
targets plus heading, foothold and slope corrections; the stance toe torque; the other nine
torques. Faults never raise out of the tick: an unusable state or a failed computation gives a
joint damping stop, a failed MPC its nominal torque, a missing gait the nearest one; each is
counted in :attr:`WalkingController.status`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaitlib.control.ankle import AnkleController
from gaitlib.control.compiled import make_output_dynamics
from gaitlib.control.compiled_double_support import make_double_support_dynamics
from gaitlib.control.compiled_tick import make_tick_math
from gaitlib.control.config import WalkingConfig
from gaitlib.control.gait_selection import GaitBank, GaitSelector
from gaitlib.control.gaits import ControlGait, LibraryRefusedError
from gaitlib.control.heading import HeadingKeeper, yaw_of
from gaitlib.control.incline import InclineEstimator
from gaitlib.control.interface import RobotState
from gaitlib.control.launch import launch_torques, plan_launch
from gaitlib.control.output_dynamics import OutputState
from gaitlib.control.placement import FootholdPlanner
from gaitlib.control.speed_tracking import SpeedTracker
from gaitlib.control.state_map import StateMap
from gaitlib.control.status import ControllerStatus
from gaitlib.control.step_targets import StepCurves
from gaitlib.control.step_up import StepUpReflex
from gaitlib.control.surface_watch import SurfaceWatch
from gaitlib.control.touchdown import TouchdownDetector
from gaitlib.control.tracking import OutputTracker, RigidLegs
from gaitlib.model.cassie import CassieModel, load_cassie
from gaitlib.model.outputs import Output
from gaitlib.model.pivot import alip_pivots
from gaitlib.side import SIDES, Side

__all__ = ["ControllerStatus", "WalkingController", "joint_torques"]

_X, _Y = int(Output.SWING_FOOT_X), int(Output.SWING_FOOT_Y)  # ints index faster


class WalkingController:
    """Walks Cassie on the gaits of a library (implements the controller interface).

    It speaks the robot's conventions (Agility's, ``docs/controller.md``, "The robot
    interface"): states in, motor torques in the robot's actuator order and signs out.

    Args:
        library: A :class:`~gaitlib.library.GaitLibrary` or the path of a library file.
        robot: The design model (default: gaitlib's Cassie).
        config: Settings (default: :class:`~gaitlib.control.config.WalkingConfig`).

    Raises:
        LibraryRefusedError: the library lacks what the controller needs (no usable gait,
            missing ALIP extras, wrong outputs).
    """

    def __init__(
        self, library: object, robot: CassieModel | None = None, config: WalkingConfig | None = None
    ) -> None:
        from gaitlib.library import GaitLibrary, LibraryFileError

        cfg = self.config = config or WalkingConfig()
        robot = self.robot = robot or load_cassie()
        path = None
        if isinstance(library, str | Path):
            path = Path(library)
            try:
                library = GaitLibrary.open(path)
            except LibraryFileError as err:
                raise LibraryRefusedError(path, None, [str(err)]) from err
        self.library = library
        self.bank = GaitBank(library, path, robot, cfg.gait_selection, cfg.ankle.mpc)
        self.selector = GaitSelector(cfg.gait_selection, self.bank)
        self.start_gait = self.selector.start_gait
        self.state_map = StateMap(robot)
        self.rigid_legs = RigidLegs(robot)
        compiled = cfg.tracking.kernel.compiled
        self.dynamics = make_output_dynamics(robot, compiled=compiled)
        self.double_support = make_double_support_dynamics(robot, compiled=compiled)
        self.tracker = OutputTracker(cfg.tracking, robot.torque_limits(), self.dynamics)
        self.touchdown = TouchdownDetector(cfg.touchdown)
        self.step_up = StepUpReflex(cfg.step_up)
        self.incline = InclineEstimator(cfg.gait_selection.incline_filter_s)
        self.speed = SpeedTracker(cfg.speed)
        self.surface = SurfaceWatch(cfg.surface)
        hip_yaw = _joint_axes_world(robot, "hip-yaw")
        self.heading = HeadingKeeper(
            cfg.heading, {k: float(np.sign(a[2])) for k, a in hip_yaw.items()}
        )
        self._mass = robot.total_mass
        self._pivots = alip_pivots(robot)
        toe_axis_y = {k: float(a[1]) for k, a in _joint_axes_world(robot, "foot").items()}
        self.ankle = AnkleController(cfg.ankle, toe_axis_y, self._mass)
        self.footholds = FootholdPlanner(cfg.placement)
        self.tick_math = make_tick_math(
            self.heading, self.footholds, self.tracker, self._pivots, self._mass, self.dynamics,
            compiled=compiled,
        )  # fmt: skip
        names = robot.actuator_names
        self._toe_index = {side: names.index(side.joint("foot")) for side in SIDES}
        gears = {a.joint: a.gear_ratio for a in robot.description.actuators}
        self.gear_ratios = np.array([gears[n] for n in names])
        self._launch_gains = tuple(
            np.tile(g, 2) for g in (cfg.launch.joint_kp_Nm_per_rad, cfg.launch.joint_kd_Nms_per_rad)
        )
        self._launch = None
        self._swing_spring_rad = 0.0
        self.status = ControllerStatus()
        self._start_step(self.start_gait, Side.RIGHT, 0.0, None)

    @property
    def gaits(self) -> dict[str, ControlGait]:
        """The library's gaits as the controller uses them, by gait id."""
        return self.bank.gaits

    # --- interface --------------------------------------------------------------------------
    def set_command(self, forward_speed_mps: float) -> None:
        """Walk at ``forward_speed_mps`` [m/s] relative to the ground under the robot."""
        self.speed.set_command(forward_speed_mps)

    def reset(self, state: RobotState) -> None:
        """Start a right-stance step at ``state.time_s`` from the measured outputs."""
        t = float(state.time_s)
        self.status = ControllerStatus(time_s=t)
        mapped = self.state_map.design_state(state)
        out = None
        if mapped is not None:
            try:
                out = self._outputs(*mapped, Side.RIGHT)
            except Exception:  # reset keeps going with the nominal start
                out = None
        self.incline.reset()
        self.speed.forget()
        self.surface.forget()
        self._swing_spring_rad = 0.0
        self._start_step(self.start_gait, Side.RIGHT, t, out)
        self._launch = None
        if mapped is not None:
            self.heading.reset(yaw_of(mapped[0]))
        if mapped is not None and self.config.launch.duration_s > 0:
            try:
                pitch = float(self.start_gait.domains[Side.RIGHT].alpha[1, 0])
                self._launch = plan_launch(
                    self.robot, self.double_support, self.config.launch, pitch, *mapped, t
                )
            except Exception:  # no launch without a usable first state
                self._launch = None

    def step(self, state: RobotState, t: float) -> Mapping[str, float]:
        """Motor-side torques [N·m] by actuator name (``NamedValues``); never raises."""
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
        return self.state_map.robot_torques(joint / self.gear_ratios)

    # --- the tick ---------------------------------------------------------------------------
    def _tick(self, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
        st, cfg = self.status, self.config
        swing = self._stance.other
        self._swing_spring_rad = self.rigid_legs.spring_rad(q, swing)  # before it is made rigid
        self.rigid_legs.apply(q, v, SIDES if cfg.tracking.rigid_stance_springs else (swing,))
        if self._launch is not None:
            if t < self._launch.t_end_s:
                return self._launch_tick(q, v, t)
            self._launch = None
            first = self._outputs(q, v, Side.RIGHT)
            shift = cfg.launch.shift_first_step
            self._start_step(self._select_gait(), Side.RIGHT, t, first, first=shift)
        out = self._outputs(q, v, self._stance)
        T = self._gait.step_duration_s
        s = (t - self._t0) / T
        if self.touchdown.landed(out, s, self._swing_spring_rad, self.incline.estimate_deg, T):
            self._end_step(q, v, t, forced=self.touchdown.forced(s))
            out, s = self._outputs(q, v, self._stance), 0.0
        elif self._boarding(q, v, out, t):
            out, s = self._outputs(q, v, self._stance), 0.0
        st.phase, st.stance, st.gait_id = s, self._stance, self._gait.gait_id
        domain = self._domain
        st.incline_estimate_deg = self.incline.update(out, s)

        sc = min(max(s, 0.0), 1.0)
        nominal = domain.nominal(sc)
        target = self.speed.target_mps()
        dv = 0.0 if target is None else target - self._gait.speed_mps
        front = self.tick_math.front(
            out, q, self._curves, s, nominal, self._stance, self.incline.estimate_deg,
            cfg.touchdown.late_descent_mps,
        )  # fmt: skip
        targets, alip = front.targets, front.planes
        if front.heading_error_rad is not None:
            st.heading_error_rad = front.heading_error_rad
        self.speed.sample(front.speed_mps)
        st.alip_state = (
            alip.theta_sagittal_rad, alip.L_sagittal, alip.theta_lateral_rad, alip.L_lateral,
        )  # fmt: skip
        st.alip_nominal = (
            nominal.theta_sagittal_rad, nominal.L_sagittal,
            nominal.theta_lateral_rad, nominal.L_lateral,
        )  # fmt: skip
        change = self.surface.observe(float(out.stance_point_velocity_world_mps[0]), s)
        if change is not None:
            self.footholds.widen_sagittal(shorter=change.faster, longer=not change.faster)
            st.surface_changes += 1
        slope = math.tan(math.radians(st.incline_estimate_deg))
        floor = self.surface.floor_x_m
        if floor is not None:  # where the swing foot lands in the world, as the belt moves on
            v_stance = self.surface.surface_speed_mps or 0.0
            land = float(out.stance_point_world_m[0]) + v_stance * T * max(0.0, 1.0 - sc)
            self.footholds.sagittal_floor_m = floor - land - self._curves.end(_X)
        footholds = self.footholds
        if footholds.update(domain, alip, sc, T, self._curves.end(_Y), dv, nominal, slope):
            st.count("placement", "lateral table query failed")
        st.lateral_foothold_m = footholds.lateral_foothold_m
        st.sagittal_offset_m = footholds.offset_x_m
        # The footholds are added in tick_math.torques; a caught foot is judged against them.
        shift = footholds.x_shift(sc, T) if self.step_up.watching(s) else (0.0, 0.0)
        st.step_ups += int(self.step_up.apply(out, targets, s, t - self._t0, T, shift))

        toe = self._toe_index[self._stance]
        if self.ankle.due(sc):
            beyond = 0.0 if target is None else self.bank.speed_beyond(self._gait, target)
            result = self.ankle.solve(
                domain, alip.theta_sagittal_rad, alip.L_sagittal, sc, T, beyond,
                nominal.u_sagittal_nm,
            )  # fmt: skip
            st.mpc_status = result.status.value
            if result.fallback:
                st.count("mpc", result.status.value)
            st.ankle_moment_nm = result.u_nm
        toe_torque = self.ankle.toe_torque(float(nominal.tau[toe]), self._stance, t - self._t0)
        st.stance_ankle_torque_Nm, st.stance_ankle_demand_Nm = toe_torque
        tau, st.output_error = self.tick_math.torques(
            out, targets, sc, T, slope, self._gait.incline_deg, toe, toe_torque[0], nominal.tau
        )
        return tau

    def _launch_tick(self, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
        plan = self._launch
        s = plan.phase(t)
        self.status.phase, self.status.mpc_status = s, "launch"
        tau = launch_torques(
            plan, self.double_support, self.config.launch, self.robot.actuator_indices,
            self._launch_gains, q, v, s,
        )  # fmt: skip
        return self.tracker.clip(tau)

    def _outputs(self, q: np.ndarray, v: np.ndarray, stance: Side) -> OutputState:
        return self.dynamics.evaluate(q, v, stance, dynamics=self.tracker.needs_dynamics)

    def _alip(self, out: OutputState):
        """The ALIP state and the CoM speed along the slope (:meth:`TickMath.alip`)."""
        return self.tick_math.alip(out, self._stance, self.incline.estimate_deg)

    def _boarding(self, q: np.ndarray, v: np.ndarray, out: OutputState, t: float) -> bool:
        """Take a boarding step if the surface watch has a candidate and the sagittal momentum
        about the new stance foot is m H Δv or more below the gait's; whether it did."""
        elapsed = t - self._t0
        speed = float(out.stance_point_velocity_world_mps[0])
        gain = self.surface.boarding_candidate(elapsed, speed)
        if gain is None:
            return False
        domain = self._domain
        s = min(max(elapsed / self._gait.step_duration_s, 0.0), 1.0)
        deficit = float(domain.nominal(s).L_sagittal) - self._alip(out)[0].L_sagittal
        if not deficit >= self.surface.deficit_threshold(self._mass, domain.mean_height_m):
            return False
        self.surface.board(gain, float(out.stance_point_world_m[0]))
        self.status.boarding_steps += 1
        back = self._stance.other
        self._start_step(self._gait, back, t, self._outputs(q, v, back))
        return True

    def _select_gait(self) -> ControlGait:
        speed = self.speed
        choice = self.selector.select(
            self.incline.estimate_deg, speed.target_mps(), speed.last_step_speed_mps, self._gait
        )
        if choice.missing is not None:
            self.status.count("gait_missing", choice.missing)
        return choice.gait

    def _end_step(self, q: np.ndarray, v: np.ndarray, t: float, forced: bool) -> None:
        st = self.status
        if forced:
            st.count("forced_step", "no touchdown detected by the end of the step")
        st.steps += 1
        self.speed.end_step(integrate=not forced)
        st.speed_bias_mps = self.speed.bias_mps
        stance = self._stance.other
        out = self._outputs(q, v, stance)
        self._start_step(self._select_gait(), stance, t, out)

    def _start_step(
        self, gait: ControlGait, stance: Side, t0: float, out: OutputState | None, first=False
    ) -> None:
        """Start a step of ``gait`` on ``stance`` at ``t0``, its curves at the outputs ``out``."""
        self._gait, self._stance, self._t0 = gait, stance, t0
        self._domain = gait.domains[stance]
        self.footholds.reset()
        self.step_up.reset()
        boarding_mps = self.surface.start_step()
        self._curves = StepCurves(
            self._domain.alpha,
            out,
            gait.step_duration_s,
            first=first,
            hold_swing_x=boarding_mps > 0,
        )
        if boarding_mps > 0:
            self.footholds.landing_speed_mps = boarding_mps
            self.footholds.widen_sagittal(shorter=True, longer=True)
        if self.speed.overspeed_mps(gait.speed_mps) > self.config.surface.overspeed_mps > 0:
            self.footholds.widen_sagittal(shorter=False, longer=True)  # brake harder
            self.status.overspeed_steps += 1
        self.speed.start_step()
        self.ankle.start_step(self._domain)

    def _damping(self, state: RobotState) -> dict[str, float]:
        """Damping stop: motor torque −d q̇ / gear per motor (0 for an unreadable rate)."""
        out = {}
        rates = getattr(state, "joint_velocity_radps", {}) or {}
        damping = self.config.tracking.fault_damping_Nms_per_rad
        for name, gear in zip(self.robot.actuator_names, self.gear_ratios, strict=True):
            try:
                rate = float(rates.get(name, 0.0))
            except (TypeError, ValueError):
                rate = 0.0
            out[name] = -damping * (rate if math.isfinite(rate) else 0.0) / gear
        return out


def _joint_axes_world(robot: CassieModel, joint: str) -> dict[Side, np.ndarray]:
    """World axis of each leg's ``joint`` at the neutral pose (from the Jacobian)."""
    model = robot.pinocchio
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    out = {}
    for side in SIDES:
        jid = model.getJointId(side.joint(joint))
        J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)
        out[side] = np.array(J[3:6, model.idx_vs[jid]])
    return out


def joint_torques(controller: WalkingController, motor: Mapping[str, float]) -> np.ndarray:
    """Design joint-side torques (10,) [N·m], design actuator order, from the robot's
    motor-side torques by name (what :meth:`WalkingController.step` returns)."""
    return controller.state_map.design_torques(motor) * controller.gear_ratios
