"""What gait to optimize: a frozen, validated specification.

Every field has units in its name or docstring; :meth:`GaitSpec.__post_init__` refuses values
outside their allowed range with a :class:`~gaitlib.errors.ConfigError` naming the field.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from enum import Enum

from gaitlib.errors import ConfigError

MAX_INCLINE_DEG = 20.0
MAX_SPEED_MPS = 2.5


class Transcription(Enum):
    """Direct collocation scheme."""

    HERMITE_SIMPSON = "hermite-simpson"
    TRAPEZOIDAL = "trapezoidal"


class PhaseKind(Enum):
    """How the Bézier phase ``s`` of the virtual constraints is defined."""

    TIME = "time"  # s = (t - t0) / T
    STATE = "state"  # s from the pelvis progression over the stance foot


@dataclass(frozen=True)
class CostWeights:
    """Weights of the running cost ``∫ (w_ankle τ_ankle² + w_torque Σ τ² + w_accel Σ a²) dt``.

    Attributes:
        stance_ankle: Weight on the stance toe (ankle) torque squared [1/(N·m)²]: the sagittal
            ALIP input about the toe-axis pivot, less the foot's inertia (decision 0301).
        torque: Regularization on all actuator torques squared [1/(N·m)²].
        acceleration: Regularization on all generalized accelerations squared.
    """

    stance_ankle: float = 1.0
    torque: float = 1e-3
    acceleration: float = 1e-4

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"weights.{f.name}", value, "a finite number >= 0")


@dataclass(frozen=True)
class SolverOptions:
    """IPOPT settings (MUMPS linear solver, exact Hessian from CasADi)."""

    tol: float = 1e-6
    constraint_tol: float = 1e-6
    max_iter: int = 1000
    print_level: int = 5
    linear_solver: str = "mumps"

    def __post_init__(self) -> None:
        if not (0 < self.tol < 1):
            raise ConfigError("solver.tol", self.tol, "0 < tol < 1")
        if not (0 < self.constraint_tol < 1):
            raise ConfigError("solver.constraint_tol", self.constraint_tol, "0 < tol < 1")
        if not (isinstance(self.max_iter, int) and self.max_iter > 0):
            raise ConfigError("solver.max_iter", self.max_iter, "a positive integer")
        if self.print_level not in range(13):
            raise ConfigError("solver.print_level", self.print_level, "an integer 0..12")


def _check_range(name: str, value: object, lo: float, hi: float, *, open_lo: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(name, value, f"a finite number in [{lo}, {hi}]")
    if value > hi or value < lo or (open_lo and value == lo):
        bracket = "(" if open_lo else "["
        raise ConfigError(name, value, f"a number in {bracket}{lo}, {hi}]")


def _check_interval(name: str, value: tuple[float, float], lo: float, hi: float) -> None:
    if len(value) != 2:
        raise ConfigError(name, value, "a (min, max) pair")
    for v in value:
        _check_range(name, v, lo, hi)
    if value[0] > value[1]:
        raise ConfigError(name, value, "min <= max")


@dataclass(frozen=True)
class GaitSpec:
    """A periodic two-step gait to optimize.

    Attributes:
        incline_deg: Terrain incline about the lateral axis, uphill in +x [deg], 0..20.
        speed_mps: Average forward speed along the slope over the two steps [m/s]; 0 marches
            in place.
        step_duration_s: Duration of one step (one domain) [s].
        free_step_duration: Let the optimizer choose each step's duration within
            ``step_duration_bounds_s``.
        step_duration_bounds_s: Bounds used when the duration is free [s].
        nodes: Collocation intervals per domain (Hermite-Simpson doubles the nodes).
        bezier_degree: Degree of the virtual-constraint polynomials.
        phase: Time- or state-based phase variable.
        transcription: Collocation scheme.
        friction_coefficient: Coulomb friction coefficient of the ground [-].
        min_normal_force_fraction: Minimum stance normal force as a fraction of the weight.
        clearance_m: Minimum swing-foot height above the plane at mid-step [m].
        step_width_bounds_m: Lateral distance between the feet at touchdown [m].
        pelvis_height_bounds_m: Pelvis height above the terrain under it [m].
        pelvis_roll_pitch_bound_rad: |roll|, |pitch| of the pelvis [rad].
        landing_velocity_bounds_mps: Swing-foot velocity along the terrain normal at
            touchdown (negative is towards the ground) [m/s].
        landing_tangential_speed_mps: Bound on the swing foot's tangential speed at touchdown.
        weights: Cost weights.
        solver: IPOPT options.
    """

    incline_deg: float = 0.0
    speed_mps: float = 0.5
    step_duration_s: float = 0.4
    free_step_duration: bool = False
    step_duration_bounds_s: tuple[float, float] = (0.3, 0.5)
    nodes: int = 10
    bezier_degree: int = 5
    phase: PhaseKind = PhaseKind.TIME
    transcription: Transcription = Transcription.HERMITE_SIMPSON
    friction_coefficient: float = 0.6
    min_normal_force_fraction: float = 0.1
    clearance_m: float = 0.10
    step_width_bounds_m: tuple[float, float] = (0.18, 0.40)
    pelvis_height_bounds_m: tuple[float, float] = (0.80, 0.95)
    pelvis_roll_pitch_bound_rad: float = 0.2
    landing_velocity_bounds_mps: tuple[float, float] = (-0.6, -0.02)
    landing_tangential_speed_mps: float = 0.5
    weights: CostWeights = field(default_factory=CostWeights)
    solver: SolverOptions = field(default_factory=SolverOptions)

    def __post_init__(self) -> None:
        _check_range("incline_deg", self.incline_deg, 0.0, MAX_INCLINE_DEG)
        _check_range("speed_mps", self.speed_mps, 0.0, MAX_SPEED_MPS)
        _check_range("step_duration_s", self.step_duration_s, 0.15, 1.0)
        _check_interval("step_duration_bounds_s", self.step_duration_bounds_s, 0.15, 1.0)
        if self.free_step_duration:
            lo, hi = self.step_duration_bounds_s
            if not lo <= self.step_duration_s <= hi:
                raise ConfigError("step_duration_s", self.step_duration_s, f"within [{lo}, {hi}]")
        if not (isinstance(self.nodes, int) and 3 <= self.nodes <= 60):
            raise ConfigError("nodes", self.nodes, "an integer in [3, 60]")
        if not (isinstance(self.bezier_degree, int) and 2 <= self.bezier_degree <= 10):
            raise ConfigError("bezier_degree", self.bezier_degree, "an integer in [2, 10]")
        if not isinstance(self.phase, PhaseKind):
            raise ConfigError("phase", self.phase, "a PhaseKind ('time' or 'state')")
        if not isinstance(self.transcription, Transcription):
            raise ConfigError("transcription", self.transcription, "a Transcription")
        _check_range("friction_coefficient", self.friction_coefficient, 0.0, 2.0, open_lo=True)
        _check_range("min_normal_force_fraction", self.min_normal_force_fraction, 0.0, 1.0)
        _check_range("clearance_m", self.clearance_m, 0.0, 0.3)
        _check_interval("step_width_bounds_m", self.step_width_bounds_m, 0.0, 1.0)
        _check_interval("pelvis_height_bounds_m", self.pelvis_height_bounds_m, 0.3, 1.3)
        _check_range("pelvis_roll_pitch_bound_rad", self.pelvis_roll_pitch_bound_rad, 0.0, 1.0)
        _check_interval("landing_velocity_bounds_mps", self.landing_velocity_bounds_mps, -5.0, 0.0)
        _check_range("landing_tangential_speed_mps", self.landing_tangential_speed_mps, 0.0, 5.0)
        if self.phase is PhaseKind.STATE and self.speed_mps < 0.05:
            raise ConfigError(
                "phase",
                self.phase.value,
                "'time' when speed_mps < 0.05 (the pelvis does not progress)",
            )

    @property
    def incline_rad(self) -> float:
        return math.radians(self.incline_deg)

    @property
    def step_length_m(self) -> float:
        """Nominal step length along the slope [m]: speed × step duration."""
        return self.speed_mps * self.step_duration_s

    def settings(self) -> dict[str, object]:
        """Flat dictionary of every setting (enums as their values), for provenance."""
        out: dict[str, object] = {}
        for key, value in asdict(self).items():
            if isinstance(value, dict):
                out.update({f"{key}.{k}": v for k, v in value.items()})
            elif isinstance(value, Enum):
                out[key] = value.value
            elif isinstance(value, tuple):
                out[key] = list(value)
            else:
                out[key] = value
        return out
