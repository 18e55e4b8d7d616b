"""Settings of the walking controller (frozen, validated on construction)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from gaitlib.alip import MPCConfig
from gaitlib.control.output_dynamics import N_OUTPUTS
from gaitlib.errors import ConfigError

__all__ = ["GaitBand", "Tracking", "WalkingConfig"]


class Tracking(enum.Enum):
    """How the nine outputs are turned into torques."""

    OUTPUT_LINEARIZATION = "output_linearization"
    """Constrained input-output linearization ``ÿ = A u + b`` on the design model, inverted
    by damped least squares about the gait's torques. The default."""
    JOINT_PD = "joint_pd"
    """Inverse kinematics (one Newton step, stance foot fixed) to joint corrections, joint PD
    plus the gait's nominal torque as feed-forward."""


@dataclass(frozen=True)
class GaitBand:
    """Use the gait made for ``gait_incline_deg`` from ``from_incline_deg`` upwards.

    Attributes:
        from_incline_deg: Lower edge of the band of estimated inclines [deg].
        gait_incline_deg: Incline of the library gait used in the band [deg] (the nearest
            stored gait if the library has none at exactly this incline).
    """

    from_incline_deg: float
    gait_incline_deg: float


def _paper_bands() -> tuple[GaitBand, ...]:
    # The paper's continuous-incline experiment: flat gait 0–7°, 8° gait 8–14°, 15° gait
    # 15–20°. Edges sit halfway between the integer bands.
    return (GaitBand(-90.0, 0.0), GaitBand(7.5, 8.0), GaitBand(14.5, 15.0))


def _default_kp() -> tuple[float, ...]:
    # pelvis roll, pitch, stance/swing hip yaw, CoM height, swing foot x, y, z, swing pitch
    # (output linearization only)
    # (output linearization only). The swing foot pitch is stiffer: at 200 / 28 it lagged
    # 0.25–0.3 rad at touchdown above 1 m/s, the toe struck first and the steps ended at
    # s ≈ 0.91 until the robot fell behind the belt at 1.5 m/s (measured).
    return (400.0, 400.0, 200.0, 200.0, 400.0, 400.0, 400.0, 400.0, 800.0)


def _default_kd() -> tuple[float, ...]:
    return (40.0, 40.0, 28.0, 28.0, 40.0, 40.0, 40.0, 40.0, 56.0)


@dataclass(frozen=True)
class WalkingConfig:
    """Settings of :class:`~gaitlib.control.walking.WalkingController`.

    Attributes:
        tracking: How outputs become torques (:class:`Tracking`).
        joint_kp_Nm_per_rad: Joint stiffness of ``JOINT_PD`` per motor kind (hip roll, hip
            yaw, hip pitch, knee, toe), both legs [N·m/rad].
        joint_kd_Nms_per_rad: Joint damping of ``JOINT_PD`` per motor kind [N·m·s/rad].
        feedforward_scale: Factor on the gait's nominal torques used as feed-forward [-].
        output_damping: λ of the damped least-squares inversion of ``OUTPUT_LINEARIZATION``
            about the gait's torques (0: exact inverse).
        kp_per_s2: Output stiffness per output (9,) [1/s²]: ÿ_cmd = ÿ_d − kp e − kd ė.
        kd_per_s: Output damping per output (9,) [1/s].
        touchdown_min_phase: Earliest phase at which a touchdown is accepted [-].
        touchdown_height_m: A touchdown needs the swing sole's lower point this close above
            the stance sole's lower point (plus the incline's rise) [m] ...
        touchdown_spring_rad: ... and the foot descending or the swing knee spring deflected
            beyond this [rad].
        touchdown_load_spring_rad: ... or, whatever the geometry says, the swing knee spring
            deflected beyond this (it stays within 0.005 rad in late swing and passes 0.08 rad
            within a few ms of a touchdown, measured at 1.5 m/s) [rad].
        touchdown_stalled_height_m: ... or, 10 ms past s = 1, the swing foot no longer
            descending (> −0.1 m/s) with its lower point within this of the expected ground
            (stepping from flat ground onto a 20° belt the foot stands 0.1–0.15 m above the
            flat estimate's ground; at 0.05 m two steps were forced and the robot fell) [m].
        max_phase: Phase at which the step is ended without a detected touchdown [-].
        late_descent_mps: Past s = 1 without a touchdown, the swing-foot height target keeps
            descending at this speed (held at its end value, the foot hovered until the
            forced step end and the robot fell at 2 m/s, measured) [m/s].
        gait_bands: Gait used per band of estimated incline (the paper's three by default).
        nearest_incline: Use the stored incline nearest the estimate (band edges halfway
            between the library's inclines) instead of ``gait_bands``: the 4° gait on a 4°
            treadmill, where the paper's bands would walk it on the flat gait.
        heading_gain: Gain of the heading correction on the hip-yaw targets (0: off) [-].
        start_speed_mps: Speed used to choose among gaits of one incline before the first
            command arrives; afterwards the gait nearest the commanded speed is used (e.g. the
            marching gait at 0 m/s) [m/s].
        select_by_speed: Choose among same-incline gaits by the commanded speed (else always
            by ``start_speed_mps``; the speed command then acts through the sagittal
            foothold only).
        speed_ladder_step_mps: Where an incline has gaits at several speeds (e.g. marching
            and 0.5 m/s), gaits interpolated by ``gait_at`` every this much speed are prebuilt
            and the controller moves at most ``speed_ladder_max_rungs`` rungs per step towards
            the command (0: off, switch between the stored gaits) [m/s].
        speed_ladder_max_rungs: Most rungs of the speed ladder moved in one step (a belt
            ramping 0 → 2 m/s in 4 s gains ~0.19 m/s per 0.37 s step; one 0.1 m/s rung per
            step lagged it until the robot fell, measured) [-].
        interpolate: Use ``GaitLibrary.gait_at`` at the estimated incline (gaits prebuilt every
            ``interpolation_step_deg`` at load) instead of the bands.
        interpolation_step_deg: Spacing of the prebuilt interpolated gaits [deg].
        incline_filter_s: Time constant of the incline estimate's low-pass filter [s]; it only
            runs while the stance sole is flat (~35 % of the time at 1.5 m/s), so its lag is
            ~3× this (at 0.4 s it lagged a 1.7°/s tilt by 2–3°, measured).
        speed_integral_gain: Per step, the commanded speed the controller aims for grows by
            this fraction of the step's mean (command − CoM speed relative to the stance
            foot): the gaits walk 3–5 % slower in MuJoCo than designed and the robot drifted
            1.7 m back on a 1.5 m/s belt in 30 s (measured). Steps during which the command
            changed by more than 0.05 m/s do not count (integrating the lag behind a belt
            ramp wound it up to +0.23 m/s and the robot overran 2 m/s, measured) (0: off) [-].
        max_speed_bias_mps: Bound on that correction [m/s]: 0.3 stopped short on 8° at
            2.0 m/s, where the fastest gait walks ~0.2 m/s slow in MuJoCo and the robot drifted
            off the back of the belt (measured).
        speed_integral_window_mps: Steps whose mean speed error exceeds this are transients
            (a surface change, a push) and are not integrated [m/s] (0.15 also froze the
            integral at that 0.2 m/s deficit, measured), unless the error opposes the bias
            or persists (``speed_integral_persist_steps``): then it is integrated at this
            size.
        speed_integral_persist_steps: An error beyond the window this many steps in a row,
            the same way, is a bias after all [-].
        speed_ladder_window_mps: The ladder's gait is the one nearest the command but at most
            this far from the last step's measured mean speed, and never above both the
            command and the current gait's speed [m/s].
        terrain_height_correction: Move the swing_foot_z target from the gait's slope onto the
            estimated one (x · (tan θ_est − tan θ_gait), blended in over the step).
        lateral_placement: Move swing_foot_y to the foot-placement table's foothold.
        sagittal_placement_gain: Gain on the feedback part of the ALIP one-step foothold
            correction of swing_foot_x, the part that removes the measured deviation from the
            gait (the commanded-speed and landing-speed terms are feedforward, not scaled);
            0 disables the sagittal placement [-].
        impact_aware_placement: The sagittal law linearizes the impact about the gait's
            landing (the CoM height and vertical speed held, L moved to the new foothold);
            off, it carries L over the impact unchanged, which is exact on flat ground only
            (``gaitlib.control.placement``).
        max_sagittal_offset_m: Bound on the sagittal foothold correction [m] (stepping onto a
            0.5 m/s walkway needs one step 0.41–0.45 m short: at 0.25 the robot fell
            backwards; at 0.7 the first steps after the weight shift overcorrected a 10 %
            mass error into a fall, measured).
        surface_change_offset_m: ... raised to this for a step whose stance foot moves
            (median over s ∈ [0.05, 0.25]) more than ``surface_change_mps`` faster or slower
            than the last step's did: towards shorter steps on a surface moving further
            forward (onto a 0.8 m/s walkway the robot needs one step 0.7 m short), towards
            longer ones on a surface moving further back (off it); the other side keeps
            ``max_sagittal_offset_m``. A boarding step widens both sides [m].
        surface_change_mps: Stance-foot speed change that marks a new surface [m/s].
        overspeed_mps: A step that starts after one walked this much faster than aimed for
            gets ``surface_change_offset_m`` as its bound for longer steps (braking) and keeps
            ``max_sagittal_offset_m`` for shorter ones; 0 disables it [m/s].
        boarding_speed_mps: Δv of the boarding step [m/s]; 0 disables it. A stance foot that
            has moved Δv or more faster than the last step's surface for half of
            ``boarding_window_s`` on end, with the sagittal momentum about it m H Δv or more
            below the gait's, came down on a moving walkway: the step is taken back (the last
            stance foot carries the robot again and this one swings once more, placed for the
            faster surface and not behind where it was). Onto a 1.2 m/s walkway at 0.5 m/s the
            capture point relative to the belt lay 0.23 m behind the walkway's edge, and the
            robot fell at 7.0 s without it (measured).
        boarding_window_s: Earliest decision, from the step start [s].
        boarding_latest_s: Latest decision, from the step start [s]: a foot landing across
            the edge was carried at the belt's speed only 70 ms after touchdown (measured).
        lateral_foothold_range_m: Allowed |swing_foot_y| at touchdown (min, max) [m]. The first
            step after the weight shift ends with 3–5× the nominal lateral momentum and the
            table asks for a 0.45–0.6 m foothold; capped at 0.45 it fell within 2 s under
            sensor noise and with the robot 10 % lighter than the model (measured). After a
            boarding step onto a 1.2 m/s walkway the lateral momentum is 3× nominal; with
            0.08 m as the lower bound every other foothold sat on it, the robot drifted
            0.7 m sideways in 3 s and stepped off the 1.2 m wide walkway (measured).
        placement_freeze_phase: Footholds are held from this phase on [-].
        placement_filter_s: Time constant of the footholds' low-pass filter [s].
        use_mpc: Stance toe torque from the ALIP MPC (else the nominal toe torque).
        mpc_period_ticks: Solve the MPC every this many ticks and hold its correction between
            (4 = 2 ms; the paper ran its MPC on a second computer, slower than the 2 kHz loop).
        stance_toe_ramp_s: The MPC's toe-torque correction fades in over this time after
            touchdown [s] (0: at once).
        mpc: MPC settings (bound ±23 N·m as in the paper).
        torque_scale_limit: Fraction of each joint's torque limit the output is clipped to.
        damping_Nms_per_rad: Joint damping of the fault stop [N·m·s/rad].
        launch_duration_s: Length of the double-support weight shift before the first step
            (0: start stepping at once) [s].
        launch_com_offset_m: Lateral CoM offset from the first stance (right) foot, toward the
            left foot, at the end of the weight shift [m].
        launch_com_forward_m: CoM position ahead of the right foot's contact point at the end
            of the weight shift [m].
        launch_pitch_to_gait: Also pitch the pelvis to the first step's start during the shift
            (measured: it overshot to 0.36 rad for 0.2 and moved the CoM 13 cm forward).
        launch_tracking: Weight-shift tracking: the double-support output linearization
            (default) or joint PD to the IK pose plus the static hold torques (it survived the
            10 % mass error too, but its first step lurched the robot 1.3 m forward,
            measured).
        launch_kp_per_s2: Output stiffness of the output-linearized weight shift [1/s²].
        launch_kd_per_s: Its damping [1/s].
        launch_output_damping: λ of the weight shift's damped least squares.
        launch_ki_per_s3: Integral gain of the output-linearized weight shift [1/s³]: the
            damped inversion leans on the model's hold torques, and with the robot 10 %
            lighter than the model the pelvis rose until both feet left the ground at 0.9 s
            (measured); the integral removes that steady error.
        launch_kp_Nm_per_rad: Joint stiffness of the weight shift per motor kind [N·m/rad].
        launch_kd_Nms_per_rad: Joint damping of the weight shift per motor kind [N·m·s/rad].
        shift_first_step: Shift the whole first step onto the measured outputs (see
            ``WalkingController._reset_step``) instead of only its first two coefficients.
        rigid_stance_springs: Also feed the stance leg back through its rigid kinematics
            (the swing leg always is; see ``WalkingController._rigid``).
    """

    tracking: Tracking = Tracking.OUTPUT_LINEARIZATION
    joint_kp_Nm_per_rad: tuple[float, ...] = (400.0, 400.0, 600.0, 800.0, 200.0)
    joint_kd_Nms_per_rad: tuple[float, ...] = (10.0, 10.0, 20.0, 20.0, 5.0)
    feedforward_scale: float = 1.0
    output_damping: float = 0.3
    kp_per_s2: tuple[float, ...] = field(default_factory=_default_kp)
    kd_per_s: tuple[float, ...] = field(default_factory=_default_kd)
    touchdown_min_phase: float = 0.6
    touchdown_height_m: float = 0.01
    touchdown_spring_rad: float = 0.03
    touchdown_load_spring_rad: float = 0.03
    touchdown_stalled_height_m: float = 0.2
    max_phase: float = 1.15
    late_descent_mps: float = 0.3
    gait_bands: tuple[GaitBand, ...] = field(default_factory=_paper_bands)
    nearest_incline: bool = False
    start_speed_mps: float = 0.5
    heading_gain: float = 1.0
    select_by_speed: bool = True
    speed_ladder_step_mps: float = 0.1
    speed_ladder_max_rungs: int = 3
    interpolate: bool = False
    interpolation_step_deg: float = 1.0
    incline_filter_s: float = 0.15
    speed_integral_gain: float = 0.3
    max_speed_bias_mps: float = 0.5
    speed_integral_window_mps: float = 0.3
    speed_integral_persist_steps: int = 3
    speed_ladder_window_mps: float = 0.25
    terrain_height_correction: bool = True
    lateral_placement: bool = True
    sagittal_placement_gain: float = 1.0
    impact_aware_placement: bool = True
    max_sagittal_offset_m: float = 0.45
    surface_change_offset_m: float = 0.7
    surface_change_mps: float = 0.2
    overspeed_mps: float = 0.6
    boarding_speed_mps: float = 0.4
    boarding_window_s: float = 0.04
    boarding_latest_s: float = 0.12
    lateral_foothold_range_m: tuple[float, float] = (0.05, 0.6)
    placement_freeze_phase: float = 0.8
    placement_filter_s: float = 0.02
    use_mpc: bool = True
    stance_toe_ramp_s: float = 0.08
    mpc_period_ticks: int = 4
    mpc: MPCConfig = field(default_factory=MPCConfig)
    torque_scale_limit: float = 1.0
    damping_Nms_per_rad: float = 5.0
    launch_duration_s: float = 0.8
    launch_com_offset_m: float = 0.07
    launch_com_forward_m: float = 0.0
    launch_pitch_to_gait: bool = False
    launch_tracking: Tracking = Tracking.OUTPUT_LINEARIZATION
    launch_output_damping: float = 0.3
    launch_ki_per_s3: float = 300.0
    launch_kp_per_s2: float = 100.0
    launch_kd_per_s: float = 20.0
    launch_kp_Nm_per_rad: tuple[float, ...] = (400.0, 400.0, 600.0, 800.0, 400.0)
    launch_kd_Nms_per_rad: tuple[float, ...] = (10.0, 10.0, 20.0, 20.0, 5.0)
    shift_first_step: bool = False
    rigid_stance_springs: bool = False

    def __post_init__(self) -> None:
        for name in ("kp_per_s2", "kd_per_s"):
            gains = tuple(float(g) for g in getattr(self, name))
            if len(gains) != N_OUTPUTS or not all(math.isfinite(g) and g >= 0 for g in gains):
                raise ConfigError(name, getattr(self, name), f"{N_OUTPUTS} finite gains >= 0")
            object.__setattr__(self, name, gains)
        if not isinstance(self.tracking, Tracking):
            raise ConfigError("tracking", self.tracking, "a Tracking member")
        for name in (
            "joint_kp_Nm_per_rad",
            "joint_kd_Nms_per_rad",
            "launch_kp_Nm_per_rad",
            "launch_kd_Nms_per_rad",
        ):
            gains = tuple(float(g) for g in getattr(self, name))
            if len(gains) != 5 or not all(math.isfinite(g) and g >= 0 for g in gains):
                raise ConfigError(name, getattr(self, name), "5 finite gains >= 0")
            object.__setattr__(self, name, gains)
        if not (math.isfinite(self.feedforward_scale) and 0 <= self.feedforward_scale <= 2):
            raise ConfigError("feedforward_scale", self.feedforward_scale, "[0, 2]")
        if not (math.isfinite(self.output_damping) and self.output_damping >= 0):
            raise ConfigError("output_damping", self.output_damping, ">= 0")
        if not 0.0 <= self.touchdown_min_phase < 1.0:
            raise ConfigError("touchdown_min_phase", self.touchdown_min_phase, "[0, 1)")
        if not 1.0 <= self.max_phase <= 2.0:
            raise ConfigError("max_phase", self.max_phase, "[1, 2]")
        if not (math.isfinite(self.late_descent_mps) and 0 <= self.late_descent_mps <= 2):
            raise ConfigError("late_descent_mps", self.late_descent_mps, "[0, 2] m/s")
        for name in (
            "touchdown_height_m",
            "touchdown_spring_rad",
            "touchdown_load_spring_rad",
            "touchdown_stalled_height_m",
            "incline_filter_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(name, value, "a finite number > 0")
        if not self.gait_bands or any(not isinstance(b, GaitBand) for b in self.gait_bands):
            raise ConfigError("gait_bands", self.gait_bands, "a non-empty tuple of GaitBand")
        edges = [b.from_incline_deg for b in self.gait_bands]
        if edges != sorted(edges) or len(set(edges)) != len(edges):
            raise ConfigError("gait_bands", edges, "strictly increasing band edges")
        if not (math.isfinite(self.interpolation_step_deg) and self.interpolation_step_deg > 0):
            raise ConfigError("interpolation_step_deg", self.interpolation_step_deg, "> 0 deg")
        if not (math.isfinite(self.sagittal_placement_gain) and self.sagittal_placement_gain >= 0):
            raise ConfigError("sagittal_placement_gain", self.sagittal_placement_gain, ">= 0")
        if not (math.isfinite(self.speed_integral_gain) and 0 <= self.speed_integral_gain <= 1):
            raise ConfigError("speed_integral_gain", self.speed_integral_gain, "[0, 1]")
        if not (math.isfinite(self.max_speed_bias_mps) and self.max_speed_bias_mps >= 0):
            raise ConfigError("max_speed_bias_mps", self.max_speed_bias_mps, ">= 0 m/s")
        for name in ("speed_integral_window_mps", "speed_ladder_window_mps"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(name, value, "a finite number > 0 m/s")
        for name in (
            "surface_change_offset_m",
            "surface_change_mps",
            "overspeed_mps",
            "boarding_speed_mps",
            "boarding_window_s",
            "boarding_latest_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(name, value, "a finite number >= 0")
        if not (math.isfinite(self.max_sagittal_offset_m) and self.max_sagittal_offset_m >= 0):
            raise ConfigError("max_sagittal_offset_m", self.max_sagittal_offset_m, ">= 0 m")
        if self.boarding_latest_s < self.boarding_window_s:
            raise ConfigError(
                "boarding_latest_s", self.boarding_latest_s, ">= boarding_window_s [s]"
            )
        low, high = self.lateral_foothold_range_m
        if not 0.0 <= low < high:
            raise ConfigError("lateral_foothold_range_m", (low, high), "0 <= min < max [m]")
        if not (isinstance(self.speed_ladder_max_rungs, int) and self.speed_ladder_max_rungs >= 1):
            raise ConfigError(
                "speed_ladder_max_rungs", self.speed_ladder_max_rungs, "an integer >= 1"
            )
        persist = self.speed_integral_persist_steps
        if not (isinstance(persist, int) and not isinstance(persist, bool) and persist >= 1):
            raise ConfigError("speed_integral_persist_steps", persist, "an integer >= 1")
        if not (isinstance(self.mpc_period_ticks, int) and 1 <= self.mpc_period_ticks <= 100):
            raise ConfigError("mpc_period_ticks", self.mpc_period_ticks, "an integer in [1, 100]")
        if not (math.isfinite(self.stance_toe_ramp_s) and 0 <= self.stance_toe_ramp_s < 1):
            raise ConfigError("stance_toe_ramp_s", self.stance_toe_ramp_s, "[0, 1) s")
        if not 0.0 < self.placement_freeze_phase <= 1.0:
            raise ConfigError("placement_freeze_phase", self.placement_freeze_phase, "(0, 1]")
        if not (math.isfinite(self.placement_filter_s) and self.placement_filter_s > 0):
            raise ConfigError("placement_filter_s", self.placement_filter_s, "> 0 s")
        if not 0.0 < self.torque_scale_limit <= 1.0:
            raise ConfigError("torque_scale_limit", self.torque_scale_limit, "(0, 1]")
        if not (math.isfinite(self.damping_Nms_per_rad) and self.damping_Nms_per_rad >= 0):
            raise ConfigError("damping_Nms_per_rad", self.damping_Nms_per_rad, ">= 0")
        if not (math.isfinite(self.launch_duration_s) and self.launch_duration_s >= 0):
            raise ConfigError("launch_duration_s", self.launch_duration_s, "a number >= 0 s")
        for name in ("launch_output_damping", "launch_ki_per_s3"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(name, value, "a finite number >= 0")
        if not (math.isfinite(self.launch_com_offset_m) and abs(self.launch_com_offset_m) < 0.3):
            raise ConfigError("launch_com_offset_m", self.launch_com_offset_m, "|offset| < 0.3 m")
        if not isinstance(self.mpc, MPCConfig):
            raise ConfigError("mpc", self.mpc, "an MPCConfig")
