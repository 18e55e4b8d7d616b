"""Monte Carlo perturbations of a scenario: ranges from a TOML file, one draw per (row, seed).

:func:`load_perturbation_ranges` reads ``recipes/experiments/perturbations.toml`` (format in
``docs/scenarios.md``, "Perturbations") into :class:`PerturbationRanges`;
:func:`sample_perturbation` draws a :class:`Perturbation` from a generator seeded by the row's
name and the seed, so a row and seed give the same draw on any machine and in any process (the
name is hashed with CRC-32, not Python's salted ``hash``); :meth:`Perturbation.apply` returns
the perturbed scenario, and ``actuation_delay_s`` goes to the runner
(:func:`gaitlib.sim.runner.run_scenario`, :class:`gaitlib.sim.actuation.ActuationDelay`).

Seed derivation: the draw of seed ``s`` for row ``r`` comes from
``numpy.random.default_rng([zlib.crc32(r.encode("utf-8")), s])`` (NumPy's ``SeedSequence`` over
those two words, then PCG64), taking in order one uniform per key of ``[ranges]`` (file order
of :data:`_RANGE_KEYS`), the push count, then per push its time, force and direction. The run's
sensor noise is then drawn from ``default_rng(s)`` (the scenario's seed set to ``s``).
:mod:`gaitlib.sim.montecarlo` runs these draws; its seed 0 is the unperturbed run.
"""

from __future__ import annotations

import math
import tomllib
import zlib
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from gaitlib.errors import ConfigError
from gaitlib.sim.errors import ScenarioError
from gaitlib.sim.scenario import ModelScaling, Push, Scenario, SensorNoise
from gaitlib.sim.toml_reader import TableReader, wrap_config_error

__all__ = [
    "Perturbation",
    "PerturbationRanges",
    "load_perturbation_ranges",
    "sample_perturbation",
]

SCHEMA_VERSION = 1
_RANGE_KEYS = (
    "mass_scale",
    "spring_stiffness_scale",
    "friction",
    "start_x_offset_m",
    "start_y_offset_m",
    "start_heading_offset_deg",
    "sensor_noise_scale",
    "actuation_delay_s",
)
_PUSH_KEYS = {"count", "force_N", "duration_s", "start_after_s", "end_before_s"}


@dataclass(frozen=True)
class PerturbationRanges:
    """Uniform ranges ``(low, high)`` of every perturbed quantity (units in the names).

    Attributes:
        ranges: By key of ``[ranges]`` (see the module docstring's file).
        noise: Reference sensor noise, scaled by the drawn ``sensor_noise_scale``.
        push_count: Fewest and most pushes (integers, both included).
        push_force_N: Range of each push's horizontal force [N].
        push_duration_s: Duration of every push [s].
        push_start_after_s: No push starts before this time [s].
        push_end_before_s: Nor later than this before the end of the run [s].
    """

    ranges: dict[str, tuple[float, float]]
    noise: SensorNoise
    push_count: tuple[int, int] = (0, 0)
    push_force_N: tuple[float, float] = (0.0, 0.0)
    push_duration_s: float = 0.2
    push_start_after_s: float = 6.0
    push_end_before_s: float = 4.0

    def __post_init__(self) -> None:
        for key in _RANGE_KEYS:
            if key not in self.ranges:
                raise ConfigError(f"ranges.{key}", None, "a range [low, high]")
        for key, (low, high) in self.ranges.items():
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ConfigError(f"ranges.{key}", [low, high], "finite [low, high], low <= high")
        low, high = self.push_count
        if not (0 <= low <= high):
            raise ConfigError("pushes.count", [low, high], "integers 0 <= low <= high")
        if not (0 <= self.push_force_N[0] <= self.push_force_N[1]):
            raise ConfigError("pushes.force_N", list(self.push_force_N), "0 <= low <= high [N]")
        if not self.push_duration_s > 0:
            raise ConfigError("pushes.duration_s", self.push_duration_s, "a duration > 0 [s]")


@dataclass(frozen=True)
class Perturbation:
    """One draw: what :meth:`apply` changes in a scenario.

    Attributes:
        row: Row name it was drawn for.
        seed: Seed it was drawn with.
        mass_scale, spring_stiffness_scale: Model errors [-].
        friction: Sole and surface friction [-].
        start_x_offset_m, start_y_offset_m, start_heading_offset_deg: Start pose changes.
        noise: Sensor noise of the run.
        actuation_delay_s: Motor command delay [s] (applied by the runner).
        pushes: Pelvis pushes ``(t_s, duration_s, fx_N, fy_N)``.
    """

    row: str
    seed: int
    mass_scale: float
    spring_stiffness_scale: float
    friction: float
    start_x_offset_m: float
    start_y_offset_m: float
    start_heading_offset_deg: float
    noise: SensorNoise
    actuation_delay_s: float
    pushes: tuple[tuple[float, float, float, float], ...]

    def apply(self, scenario: Scenario) -> Scenario:
        """``scenario`` with this perturbation: its own pushes kept and these added, its model
        scales multiplied by these, per noise channel the larger of its own and this one, its
        seed set to this one (so the sensor noise is drawn per seed too). The actuation delay is
        not part of a scenario: pass :attr:`actuation_delay_s` to the runner.

        Raises:
            ConfigError: the shifted start is no longer on a level surface at rest.
        """
        robot = replace(
            scenario.robot,
            start_x_m=scenario.robot.start_x_m + self.start_x_offset_m,
            start_y_m=scenario.robot.start_y_m + self.start_y_offset_m,
            start_heading_deg=scenario.robot.start_heading_deg + self.start_heading_offset_deg,
            sole_friction=self.friction,
        )
        surfaces = tuple(replace(s, friction=self.friction) for s in scenario.surfaces)
        pushes = scenario.pushes + tuple(
            Push(t, duration, (fx, fy, 0.0)) for t, duration, fx, fy in self.pushes
        )
        own = scenario.noise.__dict__
        noise = SensorNoise(**{k: max(v, own[k]) for k, v in self.noise.__dict__.items()})
        model = ModelScaling(
            scenario.model.mass_scale * self.mass_scale,
            scenario.model.spring_stiffness_scale * self.spring_stiffness_scale,
        )
        return replace(
            scenario,
            robot=robot,
            surfaces=surfaces,
            pushes=pushes,
            noise=noise,
            model=model,
            seed=self.seed,
        )

    @property
    def largest_push_N(self) -> float:
        """Magnitude of the strongest drawn push (0 without one) [N]."""
        return max((math.hypot(fx, fy) for _, _, fx, fy in self.pushes), default=0.0)

    def to_dict(self) -> dict:
        """Every drawn value, JSON-ready (the Monte Carlo run key hashes it)."""
        values = asdict(self)
        values["pushes"] = [list(p) for p in self.pushes]
        return values


def _generator(row: str, seed: int) -> np.random.Generator:
    return np.random.default_rng([zlib.crc32(row.encode("utf-8")), int(seed)])


def sample_perturbation(
    ranges: PerturbationRanges, row: str, seed: int, duration_s: float
) -> Perturbation:
    """Draw the perturbation of ``row`` for ``seed`` (reproducible, see the module docstring).

    Args:
        ranges: What to draw from.
        row: The experiment row's name.
        seed: Seed (≥ 0).
        duration_s: The scenario's duration [s], for the push times.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError("seed", seed, "an integer >= 0")
    rng = _generator(row, seed)
    draw = {key: float(rng.uniform(*ranges.ranges[key])) for key in _RANGE_KEYS}
    scale = draw["sensor_noise_scale"]
    noise = SensorNoise(**{k: v * scale for k, v in ranges.noise.__dict__.items()})
    pushes = []
    count = int(rng.integers(ranges.push_count[0], ranges.push_count[1] + 1))
    t_low = ranges.push_start_after_s
    t_high = max(t_low, duration_s - ranges.push_end_before_s - ranges.push_duration_s)
    for _ in range(count):
        t = float(rng.uniform(t_low, t_high))
        force = float(rng.uniform(*ranges.push_force_N))
        angle = float(rng.uniform(0.0, 2.0 * math.pi))
        pushes.append((t, ranges.push_duration_s, force * math.cos(angle), force * math.sin(angle)))
    return Perturbation(
        row=row,
        seed=seed,
        mass_scale=draw["mass_scale"],
        spring_stiffness_scale=draw["spring_stiffness_scale"],
        friction=draw["friction"],
        start_x_offset_m=draw["start_x_offset_m"],
        start_y_offset_m=draw["start_y_offset_m"],
        start_heading_offset_deg=draw["start_heading_offset_deg"],
        noise=noise,
        actuation_delay_s=draw["actuation_delay_s"],
        pushes=tuple(sorted(pushes)),
    )


def load_perturbation_ranges(path: Path | str) -> PerturbationRanges:
    """Read a perturbation-ranges TOML file.

    Raises:
        ScenarioError: missing file, bad TOML, or a missing, unknown or bad key (named).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise ScenarioError(path, None, "perturbation file not found") from err
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(path, None, f"not valid TOML ({err})") from err
    r = TableReader(path)
    data = r.table(data, "", {"schema_version", "ranges", "noise", "pushes"})
    if data.get("schema_version") != SCHEMA_VERSION:
        raise r.fail("schema_version", f"found {data.get('schema_version')!r}; expected 1")
    raw = r.table(data.get("ranges", {}), "ranges", set(_RANGE_KEYS))
    ranges = {}
    for key in _RANGE_KEYS:
        pair = raw.get(key)
        if not (
            isinstance(pair, list)
            and len(pair) == 2
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in pair)
        ):
            raise r.fail(f"ranges.{key}", f"must be [low, high] numbers, found {pair!r}")
        ranges[key] = (float(pair[0]), float(pair[1]))
    noise_raw = r.table(data.get("noise", {}), "noise", set(SensorNoise.__dataclass_fields__))
    noise = wrap_config_error(
        r, "noise.", lambda: SensorNoise(**{k: r.number(noise_raw, k, "noise.") for k in noise_raw})
    )
    p = r.table(data.get("pushes", {}), "pushes", _PUSH_KEYS)
    count = p.get("count", [0, 0])
    if not (isinstance(count, list) and len(count) == 2 and all(isinstance(c, int) for c in count)):
        raise r.fail("pushes.count", f"must be [low, high] integers, found {count!r}")
    force = p.get("force_N", [0.0, 0.0])
    if not (isinstance(force, list) and len(force) == 2):
        raise r.fail("pushes.force_N", f"must be [low, high], found {force!r}")
    return wrap_config_error(
        r,
        "",
        lambda: PerturbationRanges(
            ranges=ranges,
            noise=noise,
            push_count=(count[0], count[1]),
            push_force_N=(float(force[0]), float(force[1])),
            push_duration_s=r.number(p, "duration_s", "pushes.", 0.2),
            push_start_after_s=r.number(p, "start_after_s", "pushes.", 6.0),
            push_end_before_s=r.number(p, "end_before_s", "pushes.", 4.0),
        ),
    )
