"""One surface of a scenario world: stationary ground, a treadmill or a moving walkway.

Conventions (see ``docs/scenarios.md``): x forward, z up. ``length_m`` is measured along the
surface; ``height_m`` is the surface height at its pivot (its start edge, or its centre for
``pivot = "center"``); the incline is positive when the surface rises along +x. A treadmill belt
speed is positive when the belt runs backwards (towards -x, under a robot walking forwards); a
walkway speed is positive when it carries the robot forwards (+x).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from gaitlib.errors import ConfigError
from gaitlib.sim.profile import Profile

MAX_INCLINE_DEG = 25.0
MAX_INCLINE_ACCEL_DEGPS2 = 5.0  # bound on the incline's angular acceleration [deg/s²]
MAX_SURFACE_SPEED_MPS = 5.0
MAX_SURFACE_ACCEL_MPS2 = 3.0


class SurfaceKind(StrEnum):
    """What a surface is."""

    GROUND = "ground"  # stationary, constant incline
    TREADMILL = "treadmill"  # belt runs backwards at its speed profile; incline profile
    WALKWAY = "walkway"  # level belt carrying the robot forwards at its speed profile


class Pivot(StrEnum):
    """Where a treadmill turns when its incline changes."""

    START = "start"
    CENTER = "center"


@dataclass(frozen=True)
class Surface:
    """One surface along x.

    Attributes:
        name: Unique name, used for its MuJoCo bodies and in the metrics.
        kind: Ground, treadmill or walkway.
        start_x_m: x of the start (rear) edge when level [m].
        length_m: Length along the surface [m].
        width_m: Width across [m].
        height_m: Height of the surface at the pivot [m].
        incline_deg: Constant incline of a ground segment [deg] (rising along +x when > 0).
        speed_mps: Belt speed profile [m/s] (treadmill: backwards; walkway: forwards).
        incline_profile_deg: Treadmill incline profile [deg].
        pivot: Where a treadmill turns.
        friction: Sliding friction coefficient of the surface [-].
    """

    name: str
    kind: SurfaceKind
    start_x_m: float
    length_m: float
    width_m: float = 1.5
    height_m: float = 0.0
    incline_deg: float = 0.0
    speed_mps: Profile = field(default_factory=lambda: Profile.constant(0.0))
    incline_profile_deg: Profile = field(default_factory=lambda: Profile.constant(0.0))
    pivot: Pivot = Pivot.START
    friction: float = 1.0

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("-", "").replace("_", "").isalnum():
            raise ConfigError("name", self.name, "a non-empty name of letters, digits, - and _")
        for key, low in (("length_m", 0.0), ("width_m", 0.0), ("friction", 0.0)):
            value = getattr(self, key)
            if not math.isfinite(value) or value <= low:
                raise ConfigError(key, value, f"a finite number > {low:g}")
        for key in ("start_x_m", "height_m"):
            if not math.isfinite(getattr(self, key)):
                raise ConfigError(key, getattr(self, key), "a finite number")
        if abs(self.incline_deg) > MAX_INCLINE_DEG:
            raise ConfigError("incline_deg", self.incline_deg, f"within ±{MAX_INCLINE_DEG:g} deg")
        moving = self.kind is not SurfaceKind.GROUND
        if not moving and self.speed_mps.extremes() != (0.0, 0.0):
            raise ConfigError("speed_profile", "given", "no speed for kind 'ground'")
        if self.kind is not SurfaceKind.TREADMILL:
            if self.incline_profile_deg.extremes() != (0.0, 0.0):
                raise ConfigError(
                    "incline_profile", "given", "an incline profile only for a treadmill"
                )
            if self.pivot is not Pivot.START:
                raise ConfigError("pivot", self.pivot.value, "a pivot only for a treadmill")
        if self.kind is not SurfaceKind.GROUND and self.incline_deg != 0.0:
            raise ConfigError("incline_deg", self.incline_deg, "0 for a belt (use incline_profile)")
        low, high = self.speed_mps.extremes()
        if max(abs(low), abs(high)) > MAX_SURFACE_SPEED_MPS:
            raise ConfigError(
                "speed_profile", [low, high], f"speeds within ±{MAX_SURFACE_SPEED_MPS:g} m/s"
            )
        if self.speed_mps.peak_rate() > MAX_SURFACE_ACCEL_MPS2:
            raise ConfigError(
                "speed_profile",
                f"peak acceleration {self.speed_mps.peak_rate():.3g} m/s²",
                f"at most {MAX_SURFACE_ACCEL_MPS2:g} m/s² (space the knots further apart)",
            )
        low, high = self.incline_profile_deg.extremes()
        if max(abs(low), abs(high)) > MAX_INCLINE_DEG:
            raise ConfigError(
                "incline_profile", [low, high], f"inclines within ±{MAX_INCLINE_DEG:g} deg"
            )
        if self.incline_profile_deg.peak_acceleration() > MAX_INCLINE_ACCEL_DEGPS2:
            raise ConfigError(
                "incline_profile",
                "peak angular acceleration "
                f"{self.incline_profile_deg.peak_acceleration():.3g} deg/s²",
                f"at most {MAX_INCLINE_ACCEL_DEGPS2:g} deg/s² (space the knots further apart)",
            )

    @property
    def moving(self) -> bool:
        return self.kind is not SurfaceKind.GROUND

    @property
    def direction(self) -> float:
        """World-x sign of the belt motion for a positive speed."""
        return -1.0 if self.kind is SurfaceKind.TREADMILL else 1.0

    @property
    def pivot_x_m(self) -> float:
        return self.start_x_m + (0.5 * self.length_m if self.pivot is Pivot.CENTER else 0.0)

    def incline_rad(self, t: float) -> float:
        """Incline at time ``t`` [rad], positive when the surface rises along +x."""
        if self.kind is SurfaceKind.TREADMILL:
            return math.radians(self.incline_profile_deg.value(t))
        return math.radians(self.incline_deg)

    def incline_rate_radps(self, t: float) -> float:
        if self.kind is SurfaceKind.TREADMILL:
            return math.radians(self.incline_profile_deg.rate(t))
        return 0.0

    def extent_x(self, t: float) -> tuple[float, float]:
        """World x range covered at time ``t`` [m]."""
        c = math.cos(self.incline_rad(t))
        behind = self.pivot_x_m - self.start_x_m
        return self.pivot_x_m - behind * c, self.pivot_x_m + (self.length_m - behind) * c

    def height_at(self, x: float, t: float) -> float:
        """Surface height at world ``x`` and time ``t`` [m] (extrapolated beyond its ends)."""
        return self.height_m + (x - self.pivot_x_m) * math.tan(self.incline_rad(t))

    def velocity_along(self, t: float) -> float:
        """Velocity of the belt surface along itself, signed like world x [m/s] (0 for ground)."""
        if not self.moving:
            return 0.0
        return self.direction * self.speed_mps.value(t)

    def velocity_x(self, t: float) -> float:
        """World-x velocity of the belt surface [m/s] (0 for ground)."""
        return self.velocity_along(t) * math.cos(self.incline_rad(t))
