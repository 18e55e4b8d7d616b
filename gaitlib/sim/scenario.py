"""Simulation scenarios: TOML files read into validated, frozen dataclasses.

A scenario is a row of surfaces along the world x axis (stationary ground, possibly inclined;
treadmills whose belt speed and incline follow profiles; moving walkways), the robot's start
position, heading and commanded speed relative to the surface under it, the sole friction,
pushes on the pelvis and a gantry's tug, sensor noise, errors of the simulated robot's model
(mass and spring stiffness scales), the course of surfaces the robot must keep to, a duration
and a seed. The file format is documented in ``docs/scenarios.md``;
:func:`load_scenario` reads one and every error names the file and the key.

Surfaces and their conventions are in :mod:`gaitlib.sim.surface`, profiles in
:mod:`gaitlib.sim.profile`.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaitlib.errors import ConfigError
from gaitlib.sim.errors import ScenarioError
from gaitlib.sim.gantry import Gantry
from gaitlib.sim.profile import Profile
from gaitlib.sim.surface import (
    MAX_INCLINE_ACCEL_DEGPS2,
    MAX_INCLINE_DEG,
    Pivot,
    Surface,
    SurfaceKind,
)
from gaitlib.sim.toml_reader import TableReader, wrap_config_error

__all__ = [
    "MAX_INCLINE_ACCEL_DEGPS2",
    "MAX_INCLINE_DEG",
    "MODEL_SCALE_RANGE",
    "SCHEMA_VERSIONS",
    "Gantry",
    "ModelScaling",
    "Pivot",
    "Push",
    "RobotSetup",
    "Scenario",
    "SensorNoise",
    "Surface",
    "SurfaceKind",
    "flat_ground",
    "load_scenario",
    "scenario_from_dict",
]

# Readable versions; 1.1 adds robot.start_y_m, start_heading_deg, sole_friction, course and
# [gantry]. A 1.0 file (schema_version = 1) using them is refused.
SCHEMA_VERSIONS = (1, 1.1)
SCHEMA_VERSION = SCHEMA_VERSIONS[-1]
MAX_HEADING_DEG = 90.0
SOLE_FRICTION_RANGE = (0.1, 2.0)  # sliding friction coefficients a scenario may give the soles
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
        start_y_m: Pelvis start y [m].
        start_heading_deg: Start heading, a turn of the standing robot about the vertical
            (positive towards +y) [deg]; the walking controller holds the heading it starts
            with, so the robot walks that way.
        sole_friction: Sliding friction coefficient of the two soles [-]; ``None`` keeps the
            model's own (1.0 on gaitlib's Cassie). MuJoCo uses the larger coefficient of a
            contact pair, so the surfaces' ``friction`` must not exceed it for it to count.
    """

    start_x_m: float = 0.0
    speed_profile_mps: Profile = field(default_factory=lambda: Profile.constant(0.0))
    start_y_m: float = 0.0
    start_heading_deg: float = 0.0
    sole_friction: float | None = None

    def __post_init__(self) -> None:
        for key in ("start_x_m", "start_y_m"):
            if not math.isfinite(getattr(self, key)):
                raise ConfigError(key, getattr(self, key), "a finite number [m]")
        if not (math.isfinite(self.start_heading_deg) and abs(self.start_heading_deg) <= 90):
            raise ConfigError(
                "start_heading_deg", self.start_heading_deg, f"within ±{MAX_HEADING_DEG:g} deg"
            )
        low, high = SOLE_FRICTION_RANGE
        if self.sole_friction is not None and not (
            math.isfinite(self.sole_friction) and low <= self.sole_friction <= high
        ):
            raise ConfigError(
                "sole_friction", self.sole_friction, f"a coefficient in [{low:g}, {high:g}]"
            )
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
    course: tuple[str, ...] = ()
    gantry: Gantry | None = None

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
        if abs(self.robot.start_y_m) > 0.5 * start.width_m:
            raise ConfigError(
                "robot.start_y_m", self.robot.start_y_m, f"a point on {start.name} (|y| ≤ width/2)"
            )
        if self.course:
            unknown = [n for n in self.course if n not in names]
            if unknown:
                raise ConfigError("course", unknown[0], f"names of surfaces ({', '.join(names)})")
            xs = [self.surface(n).start_x_m for n in self.course]
            if xs != sorted(xs) or len(set(self.course)) != len(self.course):
                raise ConfigError("course", list(self.course), "distinct surfaces in x order")
            if self.course[0] != start.name:
                raise ConfigError(
                    "course", list(self.course), f"a course that starts on {start.name}"
                )

    def surface(self, name: str) -> Surface:
        """The surface called ``name`` (KeyError if none)."""
        for surface in self.surfaces:
            if surface.name == name:
                return surface
        raise KeyError(name)

    @property
    def course_names(self) -> tuple[str, ...]:
        """Surfaces the robot must keep to, in the order it meets them: ``course`` if given,
        else the surface it starts on and every surface ahead of it (+x), so that a surface
        behind the start is never on it."""
        if self.course:
            return self.course
        start = self.surface_at(self.robot.start_x_m, 0.0)
        assert start is not None  # checked in __post_init__
        ahead = [s for s in self.surfaces if s.start_x_m >= start.start_x_m]
        return tuple(s.name for s in sorted(ahead, key=lambda s: s.start_x_m))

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
    "course",
    "gantry",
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
_ROBOT_KEYS = {"start_x_m", "speed_profile", "start_y_m", "start_heading_deg", "sole_friction"}
_GANTRY_KEYS = {"free_until_x_m", "full_at_x_m", "max_force_N"}
# Keys that need schema_version 1.1, by the table they are in ("" for the top level).
_KEYS_SINCE_1_1 = {
    "": {"course", "gantry"},
    "robot": {"start_y_m", "start_heading_deg", "sole_friction"},
}
_NOISE_KEYS = set(SensorNoise.__dataclass_fields__)
_MODEL_KEYS = set(ModelScaling.__dataclass_fields__)


def scenario_from_dict(data: dict[str, Any], path: Path | None = None) -> Scenario:
    """Build a scenario from parsed TOML (``path`` only labels the errors).

    Raises:
        ScenarioError: naming the file and the key of the first problem.
    """
    r = TableReader(path)
    data = r.table(data, "", _TOP_KEYS)
    version = data.get("schema_version")
    if isinstance(version, bool) or version not in SCHEMA_VERSIONS:
        raise r.fail(
            "schema_version",
            f"found {version!r}; this gaitlib reads scenario schema_version = "
            + " or ".join(f"{v:g}" for v in SCHEMA_VERSIONS),
        )
    if version < 1.1:
        for where, keys in _KEYS_SINCE_1_1.items():
            table = data.get(where, {}) if where else data
            used = sorted(set(table) & keys) if isinstance(table, dict) else []
            if used:
                key = f"{where}.{used[0]}" if where else used[0]
                raise r.fail(key, "needs schema_version = 1.1 (this file says 1)")
    surfaces = []
    raw_surfaces = data.get("surfaces")
    if not isinstance(raw_surfaces, list) or not raw_surfaces:
        raise r.fail("surfaces", "missing: give at least one [[surfaces]] table")
    for i, raw in enumerate(raw_surfaces):
        w = f"surfaces[{i}]."
        s = r.table(raw, f"surfaces[{i}]", _SURFACE_KEYS)
        kind = r.enum(s, "kind", w, SurfaceKind)
        surfaces.append(
            wrap_config_error(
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
    robot = wrap_config_error(
        r,
        "robot.",
        lambda: RobotSetup(
            start_x_m=r.number(robot_raw, "start_x_m", "robot.", 0.0),
            speed_profile_mps=r.profile(robot_raw, "speed_profile", "robot."),
            start_y_m=r.number(robot_raw, "start_y_m", "robot.", 0.0),
            start_heading_deg=r.number(robot_raw, "start_heading_deg", "robot.", 0.0),
            sole_friction=(
                r.number(robot_raw, "sole_friction", "robot.")
                if "sole_friction" in robot_raw
                else None
            ),
        ),
    )
    gantry = None
    if "gantry" in data:
        g = r.table(data["gantry"], "gantry", _GANTRY_KEYS)
        gantry = wrap_config_error(
            r,
            "gantry.",
            lambda: Gantry(
                free_until_x_m=r.number(g, "free_until_x_m", "gantry."),
                full_at_x_m=r.number(g, "full_at_x_m", "gantry."),
                max_force_N=r.number(g, "max_force_N", "gantry."),
            ),
        )
    course = data.get("course", [])
    if not isinstance(course, list) or not all(isinstance(n, str) for n in course):
        raise r.fail("course", f"must be a list of surface names, found {course!r}")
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
            wrap_config_error(
                r,
                f"pushes[{i}].",
                lambda row=row: Push(float(row[0]), float(row[1]), tuple(map(float, row[2:]))),
            )
        )
    noise_raw = r.table(data.get("noise", {}), "noise", _NOISE_KEYS)
    noise = wrap_config_error(
        r, "noise.", lambda: SensorNoise(**{k: r.number(noise_raw, k, "noise.") for k in noise_raw})
    )
    model_raw = r.table(data.get("model", {}), "model", _MODEL_KEYS)
    model = wrap_config_error(
        r,
        "model.",
        lambda: ModelScaling(**{k: r.number(model_raw, k, "model.") for k in model_raw}),
    )
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise r.fail("seed", f"must be an integer, found {seed!r}")
    return wrap_config_error(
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
            course=tuple(course),
            gantry=gantry,
        ),
    )


def flat_ground(duration_s: float, speed_mps: float, name: str = "flat-ground") -> Scenario:
    """Level ground 40 m long, the robot at x = 0 commanded ``speed_mps`` from the start: the
    world of ``benchmarks/bench_controller.py`` and of the recorded walk of the tests.

    Raises:
        ScenarioError: a duration or speed the scenario format refuses.
    """
    return scenario_from_dict(
        {
            "schema_version": 1,
            "name": name,
            "duration_s": duration_s,
            "robot": {"start_x_m": 0.0, "speed_profile": [[0.0, speed_mps]]},
            "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -5.0, "length_m": 40.0}],
        }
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
