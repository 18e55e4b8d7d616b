"""Push recovery: the largest pelvis push a controller survives in each direction.

:func:`largest_survived_push` takes a walking scenario (``recipes/scenarios/robust_pushes.toml``:
flat treadmill at 0.5 m/s) and, for each :class:`PushDirection`, bisects the force magnitude of
one constant push on the pelvis (world axes, at its centre of mass) between 0 and
``max_force_N`` until the largest survived and the smallest fallen force are at most
``resolution_N`` apart. Every trial is a :func:`~gaitlib.sim.runner.run_scenario` run of the
scenario with its pushes replaced by that one push and its duration cut to ``recover_s`` after
the push ends; a trial is survived when the run reports no fall.

First an unpushed baseline run checks that the robot walks at all (otherwise nothing can be
measured) and, with ``align_to_mid_stance``, places the push: it is centred on the middle of the
first single-support phase (one foot on the ground) that starts at or after ``push_after_s``,
read from the baseline's foot contacts. The runs are deterministic (sensor noise is seeded), so
every trial is the baseline up to the push and the push meets the same phase of the same step.

Bisection assumes that a robot surviving a force survives every smaller one in that direction.
Nothing guarantees it (a push can, by luck, time a step better than a weaker one), so the result
keeps every trial and reports both ends of the bracket, never a single number.
"""

from __future__ import annotations

import csv
import math
import re
import shutil
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from enum import Enum
from pathlib import Path
from typing import Any

from gaitlib.control.interface import Controller
from gaitlib.errors import ConfigError
from gaitlib.sim.errors import SimulationError
from gaitlib.sim.scenario import MAX_DURATION_S, Push, Scenario

__all__ = [
    "DirectionResult",
    "PushDirection",
    "PushSweep",
    "PushSweepConfig",
    "PushTrial",
    "bisect_largest_survived",
    "largest_survived_push",
    "mid_stance_time",
]

ALIGN_WINDOW_S = 1.5  # the mid-stance is searched this long after push_after_s [s]
MIN_SINGLE_SUPPORT_S = 0.05  # shorter one-foot intervals are contact flicker, not a stance [s]

RunFunction = Callable[[Scenario, Path], Mapping[str, Any]]
"""``run(scenario, out_dir) -> metrics``: one simulation; ``metrics["fell"]`` is read."""


class PushDirection(Enum):
    """A horizontal push direction in world axes (x forward, y left)."""

    FORWARD = "forward"
    BACKWARD = "backward"
    LEFT = "left"
    RIGHT = "right"

    @property
    def unit(self) -> tuple[float, float, float]:
        """Unit vector of the direction in world axes."""
        return {
            PushDirection.FORWARD: (1.0, 0.0, 0.0),
            PushDirection.BACKWARD: (-1.0, 0.0, 0.0),
            PushDirection.LEFT: (0.0, 1.0, 0.0),
            PushDirection.RIGHT: (0.0, -1.0, 0.0),
        }[self]

    @property
    def axis_label(self) -> str:
        """``+x``, ``−x``, ``+y`` or ``−y`` (with a minus sign, for tables)."""
        return {"forward": "+x", "backward": "−x", "left": "+y", "right": "−y"}[self.value]


@dataclass(frozen=True)
class PushSweepConfig:
    """How the push sweep is run.

    Attributes:
        push_after_s: The push comes at (``align_to_mid_stance``: the first mid-stance at or
            after) this time, once the robot walks steadily [s].
        push_duration_s: How long the constant force lasts [s].
        recover_s: How long each run goes on after the push ends; still upright then counts as
            survived [s].
        max_force_N: Upper end of the bisected force range [N].
        resolution_N: Bisection stops when the survived and fallen forces are this close; the
            default 400 / 2⁵ takes five runs per direction [N].
        directions: Directions swept, in this order.
        align_to_mid_stance: Centre the push on a mid-stance found in the baseline run's foot
            contacts; ``False`` starts it at ``push_after_s`` exactly.
    """

    push_after_s: float = 8.0
    push_duration_s: float = 0.2
    recover_s: float = 4.0
    max_force_N: float = 400.0
    resolution_N: float = 12.5
    directions: tuple[PushDirection, ...] = tuple(PushDirection)
    align_to_mid_stance: bool = True

    def __post_init__(self) -> None:
        for key in ("push_after_s", "push_duration_s", "recover_s", "max_force_N"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(key, value, "a number > 0")
        if not (math.isfinite(self.resolution_N) and 0 < self.resolution_N <= self.max_force_N):
            raise ConfigError(
                "resolution_N", self.resolution_N, f"a force in (0, {self.max_force_N:g}] N"
            )
        if (
            not self.directions
            or not all(isinstance(d, PushDirection) for d in self.directions)
            or len(set(self.directions)) != len(self.directions)
        ):
            raise ConfigError(
                "directions", self.directions, "distinct PushDirection values, at least one"
            )
        if self.baseline_duration_s > MAX_DURATION_S:
            raise ConfigError(
                "push_after_s",
                self.push_after_s,
                f"runs within the scenario limit of {MAX_DURATION_S:g} s",
            )

    @property
    def baseline_duration_s(self) -> float:
        """Duration of the unpushed run: long enough to find the mid-stance and to last as long
        as any pushed run [s]."""
        return self.push_after_s + ALIGN_WINDOW_S + self.push_duration_s + self.recover_s


@dataclass(frozen=True)
class PushTrial:
    """One pushed run: force magnitude [N] and whether (and when [s]) the robot fell."""

    force_N: float
    fell: bool
    fall_time_s: float | None = None


@dataclass(frozen=True)
class DirectionResult:
    """The bisection bracket in one direction.

    Attributes:
        direction: The push direction.
        largest_survived_N: Largest force survived (0 when every pushed trial fell: only the
            unpushed baseline survived) [N].
        smallest_fallen_N: Smallest force that made the robot fall; ``None`` when it survived
            ``max_force_N`` itself (the limit lies above the range) [N].
        largest_survived_impulse_Ns: ``largest_survived_N × push_duration_s`` [N·s].
        trials: Every run in the order made.
    """

    direction: PushDirection
    largest_survived_N: float
    smallest_fallen_N: float | None
    largest_survived_impulse_Ns: float
    trials: tuple[PushTrial, ...]


@dataclass(frozen=True)
class PushSweep:
    """Result of :func:`largest_survived_push`.

    Attributes:
        scenario: Name of the scenario swept.
        push_time_s: Start of every push [s].
        config: The sweep's configuration.
        results: One bracket per direction, in ``config.directions`` order.
        baseline_steps: Steps the unpushed baseline took (it did not fall).
    """

    scenario: str
    push_time_s: float
    config: PushSweepConfig
    results: tuple[DirectionResult, ...]
    baseline_steps: int | None = None

    @property
    def runs(self) -> int:
        """Simulations made: the baseline and every trial."""
        return 1 + sum(len(r.trials) for r in self.results)

    @property
    def run_duration_s(self) -> float:
        """Duration of each pushed run [s]."""
        return self.push_time_s + self.config.push_duration_s + self.config.recover_s

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (forces [N], impulses [N·s], times [s])."""
        c = self.config
        return {
            "scenario": self.scenario,
            "push_time_s": self.push_time_s,
            "push_duration_s": c.push_duration_s,
            "run_duration_s": self.run_duration_s,
            "max_force_N": c.max_force_N,
            "resolution_N": c.resolution_N,
            "aligned_to_mid_stance": c.align_to_mid_stance,
            "baseline_steps": self.baseline_steps,
            "runs": self.runs,
            "directions": [
                {
                    "direction": r.direction.value,
                    "largest_survived_N": r.largest_survived_N,
                    "smallest_fallen_N": r.smallest_fallen_N,
                    "largest_survived_impulse_Ns": r.largest_survived_impulse_Ns,
                    "trials": [
                        {"force_N": t.force_N, "fell": t.fell, "fall_time_s": t.fall_time_s}
                        for t in r.trials
                    ],
                }
                for r in self.results
            ],
        }


def bisect_largest_survived(
    trial: Callable[[float], PushTrial], max_force_N: float, resolution_N: float
) -> tuple[float, float | None, tuple[PushTrial, ...]]:
    """Bisect ``[0, max_force_N]`` for the largest force that ``trial`` survives.

    0 N is taken as survived (the caller checks it). While the bracket is wider than
    ``resolution_N`` its midpoint is tried; if no trial fell by then, ``max_force_N`` itself is
    tried, so a survived upper end is a measurement, not an assumption.

    Returns:
        ``(largest survived [N], smallest fallen [N] or None, trials in order)``.
    """
    survived, upper = 0.0, max_force_N
    fallen: float | None = None
    trials = []
    while upper - survived > resolution_N:
        force = 0.5 * (survived + upper)
        result = trial(force)
        trials.append(result)
        if result.fell:
            upper = fallen = force
        else:
            survived = force
    if fallen is None:
        result = trial(max_force_N)
        trials.append(result)
        if result.fell:
            fallen = max_force_N
        else:
            survived = max_force_N
    return survived, fallen, tuple(trials)


def mid_stance_time(
    t_s: list[float], left_contact: list[bool], right_contact: list[bool], after_s: float
) -> float:
    """Middle of the first single-support phase that starts at or after ``after_s`` [s].

    A single-support phase is a run of samples with exactly one foot on the ground, lasting at
    least :data:`MIN_SINGLE_SUPPORT_S`.

    Raises:
        SimulationError: there is none after ``after_s`` in the samples.
    """
    start: float | None = None
    last = None
    for t, left, right in zip(t_s, left_contact, right_contact, strict=True):
        single = bool(left) != bool(right)
        if single and start is None:
            start = t
        elif not single and start is not None:
            if start >= after_s and last - start >= MIN_SINGLE_SUPPORT_S:
                return 0.5 * (start + last)
            start = None
        last = t
    raise SimulationError(
        f"no single-support phase starts at or after t = {after_s:g} s in the baseline run "
        "(is the robot walking?); set align_to_mid_stance=False to push at a fixed time"
    )


def _read_contacts(path: Path) -> tuple[list[float], list[bool], list[bool]]:
    """Time and foot contacts from a run's ``timeseries.csv``."""
    if not path.is_file():
        raise SimulationError(
            f"the baseline run wrote no time series at {path}; the mid-stance cannot be found "
            "(set align_to_mid_stance=False to push at a fixed time)"
        )
    t, left, right = [], [], []
    with path.open(newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            t.append(float(row["t_s"]))
            left.append(float(row["left_contact"]) > 0.5)
            right.append(float(row["right_contact"]) > 0.5)
    return t, left, right


def largest_survived_push(
    scenario: Scenario,
    controller: Controller | str,
    out_dir: Path | str,
    *,
    library: Path | str | None = None,
    seed: int | None = None,
    config: PushSweepConfig | None = None,
    run: RunFunction | None = None,
    log: Callable[[str], None] = print,
) -> PushSweep:
    """Bisect, per direction, the largest pelvis push ``controller`` survives in ``scenario``.

    Args:
        scenario: A walking scenario; its own pushes are replaced, its duration is cut.
        controller: A controller name (built afresh for each run) or object (``reset`` before
            each run, so it must forget everything there).
        out_dir: One sub-folder per run: ``baseline``, ``{direction}_{force}N``.
        library: Gait library for a named controller that needs one.
        seed: Sensor-noise seed; ``None`` uses the scenario's. The same for every run.
        config: Sweep settings (default :class:`PushSweepConfig`).
        run: ``run(scenario, out_dir) -> metrics`` replacing
            :func:`~gaitlib.sim.runner.run_scenario` (tests inject a cheap one).
        log: Progress printer.

    Returns:
        The bracket per direction, every trial included.

    Raises:
        SimulationError: the unpushed baseline falls, or (aligned) no mid-stance is found.
    """
    config = config or PushSweepConfig()
    out_dir = Path(out_dir)
    if run is None:
        from gaitlib.sim.model import load_mujoco_model
        from gaitlib.sim.runner import run_scenario

        cassie = load_mujoco_model()

        def run(sc: Scenario, out: Path) -> Mapping[str, Any]:
            return run_scenario(
                sc, controller, out, seed, cassie=cassie, library=library, plots=False
            )

    baseline_out = out_dir / "baseline"
    baseline = run(
        replace(scenario, pushes=(), duration_s=config.baseline_duration_s), baseline_out
    )
    if baseline["fell"]:
        raise SimulationError(
            f"{scenario.name}: the robot falls without any push (at t = "
            f"{baseline.get('fall_time_s')} s: {baseline.get('fall_reason')}); no push limit can "
            "be measured"
        )
    if config.align_to_mid_stance:
        t, left, right = _read_contacts(baseline_out / "timeseries.csv")
        mid = mid_stance_time(t, left, right, config.push_after_s)
        if mid > config.push_after_s + ALIGN_WINDOW_S:
            raise SimulationError(
                f"the first mid-stance after t = {config.push_after_s:g} s is at {mid:.2f} s, "
                f"more than {ALIGN_WINDOW_S:g} s later (is the robot walking?)"
            )
        push_time_s = round(mid - 0.5 * config.push_duration_s, 6)
    else:
        push_time_s = config.push_after_s
    duration_s = push_time_s + config.push_duration_s + config.recover_s
    log(
        f"push sweep on {scenario.name}: {config.push_duration_s:g} s pushes from "
        f"t = {push_time_s:g} s"
    )

    results = []
    visited: set[str] = set()
    for direction in config.directions:

        def trial(force_N: float, direction: PushDirection = direction) -> PushTrial:
            push = Push(
                push_time_s, config.push_duration_s, tuple(force_N * u for u in direction.unit)
            )
            folder = f"{direction.value}_{force_N:g}N"
            visited.add(folder)
            pushed = replace(scenario, pushes=(push,), duration_s=duration_s)
            metrics = run(pushed, out_dir / folder)
            fell = bool(metrics["fell"])
            log(f"  {direction.value} {force_N:g} N: {'fell' if fell else 'survived'}")
            return PushTrial(force_N, fell, metrics.get("fall_time_s") if fell else None)

        survived, fallen, trials = bisect_largest_survived(
            trial, config.max_force_N, config.resolution_N
        )
        results.append(
            DirectionResult(
                direction=direction,
                largest_survived_N=survived,
                smallest_fallen_N=fallen,
                largest_survived_impulse_Ns=survived * config.push_duration_s,
                trials=trials,
            )
        )
    _remove_stale_runs(Path(out_dir), visited)
    steps = baseline.get("steps_taken")
    return PushSweep(
        scenario=scenario.name,
        push_time_s=push_time_s,
        config=config,
        results=tuple(results),
        baseline_steps=int(steps) if steps is not None else None,
    )


_DIRECTIONS = "|".join(d.value for d in PushDirection)
_RUN_FOLDER = re.compile(rf"^({_DIRECTIONS})_[0-9.]+N$")


def _remove_stale_runs(out_dir: Path, visited: set[str]) -> None:
    """Delete push-run folders of an earlier sweep in ``out_dir`` that this one did not visit
    (a rerun that bisects to other forces left them beside the new ones). Only folders named
    like a run (``{direction}_{force}N``) are touched."""
    if not out_dir.is_dir():
        return
    for child in out_dir.iterdir():
        if child.is_dir() and _RUN_FOLDER.match(child.name) and child.name not in visited:
            shutil.rmtree(child)
