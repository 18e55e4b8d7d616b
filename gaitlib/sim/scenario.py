"""Simulation scenarios: TOML files read into validated, frozen dataclasses.

A scenario is a row of surfaces along the world x axis (stationary ground, possibly inclined;
treadmills whose belt speed and incline follow profiles; moving walkways), the robot's start
position and commanded speed relative to the surface under it, pushes on the pelvis, sensor
noise, errors of the simulated robot's model (mass and spring stiffness scales), a duration and
a seed. The file format is documented in ``docs/scenarios.md``;
:func:`load_scenario` reads one and every error names the file and the key.

Surfaces and their conventions are in :mod:`gaitlib.sim.surface`, profiles in
:mod:`gaitlib.sim.profile`.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from gaitlib.errors import ConfigError
from gaitlib.sim.errors import ScenarioError
from gaitlib.sim.profile import Profile
from gaitlib.sim.surface import (
    MAX_INCLINE_ACCEL_DEGPS2,
    MAX_INCLINE_DEG,
    Pivot,
    Surface,
    SurfaceKind,
)

__all__ = [
    "MAX_INCLINE_ACCEL_DEGPS2",
    "MAX_INCLINE_DEG",
    "MODEL_SCALE_RANGE",
    "ModelScaling",
    "Pivot",
    "Push",
    "RobotSetup",
    "Scenario",
    "SensorNoise",
    "Surface",
    "SurfaceKind",
    "load_scenario",
    "scenario_from_dict",
]

SCHEMA_VERSION = 1
MAX_DURATION_S = 600.0
MAX_ROBOT_SPEED_MPS = 3.0
LEVEL_TOL_DEG = 1e-6
MODEL_SCALE_RANGE = (0.5, 1.5)  # allowed mass and spring stiffness scales [-]


@dataclass(frozen=True)
class Push:
    """A constant force on the pelvis (at its centre of mass, world axes) for a while."""

    t_s: float
    duration_s: float
    force_N: tuple[float, float, float]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0):
            raise ConfigError("t", self.t_s, "a start time >= 0 [s]")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigError("duration_s", self.duration_s, "a duration > 0 [s]")
        if not all(math.isfinite(f) for f in self.force_N):
            raise ConfigError("force", list(self.force_N), "finite forces [N]")

    def active(self, t: float) -> bool:
        return self.t_s <= t < self.t_s + self.duration_s


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of white Gaussian noise added to what the controller measures."""

    joint_position_rad: float = 0.0
    joint_velocity_radps: float = 0.0
    pelvis_position_m: float = 0.0
    pelvis_orientation_rad: float = 0.0
    pelvis_linear_velocity_mps: float = 0.0
    pelvis_angular_velocity_radps: float = 0.0

    def __post_init__(self) -> None:
        for key, value in self.__dict__.items():
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(key, value, "a standard deviation >= 0")

    @property
    def any(self) -> bool:
        return any(v > 0 for v in self.__dict__.values())


@dataclass(frozen=True)
class ModelScaling:
    """Errors of the simulated robot against its nominal model (the controller is not told).

    Applied by :class:`gaitlib.sim.world.World` to the robot only, never to the surfaces.

    Attributes:
        mass_scale: Factor on the mass and the rotational inertia of every robot body (a uniform
            density error; motor armature is not a body inertia and stays) [-].
        spring_stiffness_scale: Factor on the stiffness of the knee (``{side}-shin``) and heel
            (``{side}-heel-spring``) spring joints,
            :data:`gaitlib.sim.names.SPRING_JOINTS` [-].
    """

    mass_scale: float = 1.0
    spring_stiffness_scale: float = 1.0

    def __post_init__(self) -> None:
        low, high = MODEL_SCALE_RANGE
        for key, value in self.__dict__.items():
            if not (math.isfinite(value) and low <= value <= high):
                raise ConfigError(key, value, f"a scale in [{low:g}, {high:g}]")


@dataclass(frozen=True)
class RobotSetup:
    """Where the robot starts (standing) and how fast it is told to walk.

    Attributes:
        start_x_m: Pelvis start x [m]; the robot stands on the surface there.
        speed_profile_mps: Commanded forward speed relative to the surface under it [m/s].
    """

    start_x_m: float = 0.0
    speed_profile_mps: Profile = field(default_factory=lambda: Profile.constant(0.0))

    def __post_init__(self) -> None:
        if not math.isfinite(self.start_x_m):
            raise ConfigError("start_x_m", self.start_x_m, "a finite number [m]")
        low, high = self.speed_profile_mps.extremes()
        if max(abs(low), abs(high)) > MAX_ROBOT_SPEED_MPS:
            raise ConfigError(
                "speed_profile", [low, high], f"speeds within ±{MAX_ROBOT_SPEED_MPS:g} m/s"
            )


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Build it with :func:`load_scenario` or directly in code."""

    name: str
    duration_s: float
    surfaces: tuple[Surface, ...]
    robot: RobotSetup = field(default_factory=RobotSetup)
    pushes: tuple[Push, ...] = ()
    noise: SensorNoise = field(default_factory=SensorNoise)
    model: ModelScaling = field(default_factory=ModelScaling)
    seed: int = 0
    description: str = ""
    path: Path | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and 0 < self.duration_s <= MAX_DURATION_S):
            raise ConfigError(
                "duration_s", self.duration_s, f"a duration in (0, {MAX_DURATION_S:g}] s"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("seed", self.seed, "an integer >= 0")
        if not self.surfaces:
            raise ConfigError("surfaces", [], "at least one surface")
        names = [s.name for s in self.surfaces]
        for name in names:
            if names.count(name) > 1:
                raise ConfigError("surfaces", name, "unique surface names")
        ordered = sorted(self.surfaces, key=lambda s: s.start_x_m)
        for a, b in itertools.pairwise(ordered):
            if b.start_x_m < a.start_x_m + a.length_m - 1e-9:
                raise ConfigError(
                    "surfaces",
                    f"{a.name} ends at x = {a.start_x_m + a.length_m:g} m, {b.name} starts at "
                    f"x = {b.start_x_m:g} m",
                    "surfaces that do not overlap along x (gaps are allowed)",
                )
        start = self.surface_at(self.robot.start_x_m, 0.0)
        if start is None:
            raise ConfigError("robot.start_x_m", self.robot.start_x_m, "a point on a surface")
        if abs(math.degrees(start.incline_rad(0.0))) > LEVEL_TOL_DEG:
            raise ConfigError(
                "robot.start_x_m",
                self.robot.start_x_m,
                f"a level surface at t = 0 ({start.name} is inclined)",
            )
        if start.speed_mps.value(0.0) != 0.0:
            raise ConfigError(
                "robot.start_x_m",
                self.robot.start_x_m,
                f"a surface at rest at t = 0 ({start.name} moves)",
            )

    def surface_at(self, x: float, t: float) -> Surface | None:
        """The surface under world ``x`` at time ``t``, or ``None`` over a gap."""
        for surface in self.surfaces:
            low, high = surface.extent_x(t)
            if low - 1e-9 <= x <= high + 1e-9:
                return surface
        return None

    def nearest_surface(self, x: float, t: float) -> Surface:
        """The surface under ``x``, or over a gap the one with the closest edge."""
        found = self.surface_at(x, t)
        if found is not None:
            return found
        return min(self.surfaces, key=lambda s: min(abs(x - e) for e in s.extent_x(t)))


# --- reading TOML ------------------------------------------------------------------------------
_TOP_KEYS = {
    "schema_version",
    "name",
    "description",
    "duration_s",
    "seed",
    "robot",
    "surfaces",
    "pushes",
    "noise",
    "model",
}
_SURFACE_KEYS = {
    "name",
    "kind",
    "start_x_m",
    "length_m",
    "width_m",
    "height_m",
    "incline_deg",
    "speed_profile",
    "incline_profile",
    "pivot",
    "friction",
}
_ROBOT_KEYS = {"start_x_m", "speed_profile"}
_NOISE_KEYS = set(SensorNoise.__dataclass_fields__)
_MODEL_KEYS = set(ModelScaling.__dataclass_fields__)


class _Reader:
    """Typed access to a TOML table that reports errors with the file and the dotted key."""

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.path, key, reason)

    def table(self, data: dict, where: str, allowed: set[str]) -> dict:
        if not isinstance(data, dict):
            raise self.fail(where, f"must be a table, found {type(data).__name__}")
        unknown = sorted(set(data) - allowed)
        if unknown:
            prefix = f"{where}." if where else ""
            raise self.fail(
                prefix + unknown[0],
                f"unknown key {unknown[0]!r}; allowed: {', '.join(sorted(allowed))}",
            )
        return data

    def number(self, data: dict, key: str, where: str, default: float | None = None) -> float:
        if key not in data:
            if default is None:
                raise self.fail(where + key, "missing (a number is required)")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where + key, f"must be a number, found {value!r}")
        return float(value)

    def string(self, data: dict, key: str, where: str, default: str | None = None) -> str:
        if key not in data:
            if default is None:
                raise self.fail(where + key, "missing (a string is required)")
            return default
        value = data[key]
        if not isinstance(value, str):
            raise self.fail(where + key, f"must be a string, found {value!r}")
        return value

    def profile(self, data: dict, key: str, where: str, default: float = 0.0) -> Profile:
        if key not in data:
            return Profile.constant(default)
        raw = data[key]
        if not isinstance(raw, list) or not raw:
            raise self.fail(where + key, f"must be a list of [t, value] pairs, found {raw!r}")
        knots = []
        for i, pair in enumerate(raw):
            if (
                not isinstance(pair, list)
                or len(pair) != 2
                or any(isinstance(v, bool) or not isinstance(v, int | float) for v in pair)
            ):
                raise self.fail(
                    f"{where}{key}[{i}]", f"must be a pair of numbers [t, value], found {pair!r}"
                )
            knots.append((float(pair[0]), float(pair[1])))
        try:
            return Profile(tuple(knots))
        except ConfigError as err:
            raise self.fail(
                f"{where}{key}{err.field}", f"{err.value!r}: expected {err.allowed}"
            ) from err

    def enum(self, data: dict, key: str, where: str, kind: type[Enum], default: Enum | None = None):
        if key not in data and default is not None:
            return default
        text = self.string(data, key, where)
        try:
            return kind(text)
        except ValueError:
            allowed = ", ".join(repr(k.value) for k in kind)
            raise self.fail(where + key, f"{text!r} is not one of {allowed}") from None


def _wrap(reader: _Reader, where: str, build):
    """Call ``build()``, turning a dataclass ConfigError into a ScenarioError naming the key."""
    try:
        return build()
    except ConfigError as err:
        key = err.field if err.field.startswith("robot.") or not where else f"{where}{err.field}"
        raise reader.fail(key, f"{err.value!r} is not allowed: expected {err.allowed}") from err


def scenario_from_dict(data: dict[str, Any], path: Path | None = None) -> Scenario:
    """Build a scenario from parsed TOML (``path`` only labels the errors).

    Raises:
        ScenarioError: naming the file and the key of the first problem.
    """
    r = _Reader(path)
    data = r.table(data, "", _TOP_KEYS)
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise r.fail(
            "schema_version",
            f"found {version!r}; this gaitlib reads scenario schema_version = {SCHEMA_VERSION}",
        )
    surfaces = []
    raw_surfaces = data.get("surfaces")
    if not isinstance(raw_surfaces, list) or not raw_surfaces:
        raise r.fail("surfaces", "missing: give at least one [[surfaces]] table")
    for i, raw in enumerate(raw_surfaces):
        w = f"surfaces[{i}]."
        s = r.table(raw, f"surfaces[{i}]", _SURFACE_KEYS)
        kind = r.enum(s, "kind", w, SurfaceKind)
        surfaces.append(
            _wrap(
                r,
                w,
                lambda s=s, w=w, kind=kind: Surface(
                    name=r.string(s, "name", w),
                    kind=kind,
                    start_x_m=r.number(s, "start_x_m", w),
                    length_m=r.number(s, "length_m", w),
                    width_m=r.number(s, "width_m", w, 1.5),
                    height_m=r.number(s, "height_m", w, 0.0),
                    incline_deg=r.number(s, "incline_deg", w, 0.0),
                    speed_mps=r.profile(s, "speed_profile", w),
                    incline_profile_deg=r.profile(s, "incline_profile", w),
                    pivot=r.enum(s, "pivot", w, Pivot, Pivot.START),
                    friction=r.number(s, "friction", w, 1.0),
                ),
            )
        )
    robot_raw = r.table(data.get("robot", {}), "robot", _ROBOT_KEYS)
    robot = _wrap(
        r,
        "robot.",
        lambda: RobotSetup(
            start_x_m=r.number(robot_raw, "start_x_m", "robot.", 0.0),
            speed_profile_mps=r.profile(robot_raw, "speed_profile", "robot."),
        ),
    )
    pushes = []
    raw_pushes = data.get("pushes", [])
    if not isinstance(raw_pushes, list):
        raise r.fail("pushes", "must be a list of [t, duration_s, fx, fy, fz]")
    for i, row in enumerate(raw_pushes):
        if (
            not isinstance(row, list)
            or len(row) != 5
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in row)
        ):
            raise r.fail(
                f"pushes[{i}]", f"must be [t, duration_s, fx, fy, fz] numbers, found {row!r}"
            )
        pushes.append(
            _wrap(
                r,
                f"pushes[{i}].",
                lambda row=row: Push(float(row[0]), float(row[1]), tuple(map(float, row[2:]))),
            )
        )
    noise_raw = r.table(data.get("noise", {}), "noise", _NOISE_KEYS)
    noise = _wrap(
        r, "noise.", lambda: SensorNoise(**{k: r.number(noise_raw, k, "noise.") for k in noise_raw})
    )
    model_raw = r.table(data.get("model", {}), "model", _MODEL_KEYS)
    model = _wrap(
        r,
        "model.",
        lambda: ModelScaling(**{k: r.number(model_raw, k, "model.") for k in model_raw}),
    )
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise r.fail("seed", f"must be an integer, found {seed!r}")
    return _wrap(
        r,
        "",
        lambda: Scenario(
            name=r.string(data, "name", ""),
            description=r.string(data, "description", "", ""),
            duration_s=r.number(data, "duration_s", ""),
            seed=seed,
            surfaces=tuple(surfaces),
            robot=robot,
            pushes=tuple(pushes),
            noise=noise,
            model=model,
            path=path,
        ),
    )


def load_scenario(path: Path | str) -> Scenario:
    """Read and validate a scenario TOML file.

    Raises:
        ScenarioError: the file is missing, is not TOML, or a key is missing, unknown or out of
            range (the message names the file and the key).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise ScenarioError(path, None, "scenario file not found") from err
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(path, None, f"cannot read the file ({err})") from err
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(path, None, f"not valid TOML ({err})") from err
    return scenario_from_dict(data, path)
