"""Gait selection: the library's gaits prebuilt for the tick, and the gait of each step.

:class:`GaitBank` builds, once, a :class:`~gaitlib.control.gaits.ControlGait` per stored gait,
per interpolated incline (``interpolate``) and per rung of each incline's speed ladder (gaits
interpolated every ``speed_ladder_step_mps`` between an incline's slowest and fastest gait).
:class:`GaitSelector` picks a step's gait from the estimated incline (the paper's bands, or the
nearest stored incline) and the speed aimed for: the ladder's rung nearest it, but at most
``speed_ladder_window_mps`` from the last step's measured speed, never above both the target
and the current gait's speed, at most ``speed_ladder_max_rungs`` rungs per step, and with
hysteresis (``docs/decisions/0010-gait-selection.md``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from gaitlib.control import settings as s
from gaitlib.control.gaits import ControlGait, LibraryRefusedError
from gaitlib.control.output_dynamics import OUTPUT_NAMES
from gaitlib.errors import ConfigError
from gaitlib.model.cassie import CassieModel

__all__ = ["GaitBand", "GaitBank", "GaitSelectionConfig", "GaitSelector", "Selection"]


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


def _check_bands(name: str, value: object) -> tuple[GaitBand, ...]:
    allowed = "a non-empty list of bands (from_incline_deg, gait_incline_deg), rising edges"
    try:
        bands = tuple(
            b
            if isinstance(b, GaitBand)
            else GaitBand(**b)
            if isinstance(b, dict)
            else GaitBand(*(float(x) for x in b))
            for b in value  # type: ignore[union-attr]
        )
    except (TypeError, ValueError):
        raise ConfigError(name, value, allowed) from None
    edges = [float(b.from_incline_deg) for b in bands]
    if not bands or edges != sorted(edges) or len(set(edges)) != len(edges):
        raise ConfigError(name, value, allowed)
    if not all(math.isfinite(x) for b in bands for x in (b.from_incline_deg, b.gait_incline_deg)):
        raise ConfigError(name, value, allowed)
    return bands


@dataclass(frozen=True)
class GaitSelectionConfig:
    """Settings of :class:`GaitBank` and :class:`GaitSelector`."""

    SECTION: ClassVar[str] = "gait_selection"

    bands: tuple[GaitBand, ...] = s.custom(
        _paper_bands,
        "gait per band of estimated incline [deg] (the paper's three)",
        _check_bands,
        "rising band edges",
    )
    nearest_incline: bool = s.flag(
        False, "use the stored incline nearest the estimate instead of the bands"
    )
    start_speed_mps: float = s.number(
        0.5,
        "speed that picks among an incline's gaits before a command arrives [m/s]",
        low=0.0,
        high=5.0,
    )
    select_by_speed: bool = s.flag(True, "choose among an incline's gaits by the target speed")
    speed_ladder_step_mps: float = s.number(
        0.1, "spacing of the speed ladder's interpolated gaits (0: off) [m/s]", low=0.0
    )
    speed_ladder_max_rungs: int = s.integer(3, "most rungs moved in one step", low=1)
    speed_ladder_window_mps: float = s.number(
        0.25,
        "a rung at most this far from the last step's measured speed [m/s]",
        low=0.0,
        low_open=True,
    )
    interpolate: bool = s.flag(
        False, "use gaits interpolated at the estimated incline instead of the bands"
    )
    interpolation_step_deg: float = s.number(
        1.0, "spacing of the prebuilt interpolated gaits [deg]", low=0.0, low_open=True
    )
    incline_filter_s: float = s.number(
        0.15,
        "time constant of the incline estimate's low-pass filter [s]",
        low=0.0,
        low_open=True,
    )

    def __post_init__(self) -> None:
        s.validate(self)


class GaitBank:
    """Every gait the controller may walk, built once from a library.

    Args:
        library: An open :class:`~gaitlib.library.GaitLibrary`.
        path: Its file (for messages), or ``None``.
        robot: The design model.
        config: Gait-selection settings.
        mpc: MPC settings (each gait domain gets its own MPC).

    Raises:
        LibraryRefusedError: the library's model or gaits are not what the controller needs.
    """

    def __init__(self, library, path, robot: CassieModel, config: GaitSelectionConfig, mpc):
        self.config = config
        _check_model(library, path, robot)

        def build(gait, gait_id: str) -> ControlGait:
            return ControlGait.from_gait(gait, gait_id, robot, mpc, path)

        self.gaits = {gid: build(g, gid) for gid, g in library.gaits.items()}
        if not self.gaits:
            raise LibraryRefusedError(path, None, ["it holds no gaits"])
        self.inclines = sorted({g.incline_deg for g in self.gaits.values()})
        self._speeds = {
            i: sorted({g.speed_mps for g in self.gaits.values() if g.incline_deg == i})
            for i in self.inclines
        }
        self.interpolated: dict[float, ControlGait] = {}
        if config.interpolate:
            step = config.interpolation_step_deg
            grid = np.arange(math.floor(self.inclines[0]), self.inclines[-1] + 1e-9, step)
            speed = self.nearest(0.0, config.start_speed_mps).speed_mps
            for incline in grid:
                gait = library.gait_at(float(incline), speed, clamp=True)
                self.interpolated[float(incline)] = build(gait, f"interpolated_{incline:+.1f}deg")
        self.ladders: dict[float, list[ControlGait]] = {}
        if config.speed_ladder_step_mps > 0:
            for incline, speeds in self._speeds.items():
                if len(speeds) < 2:
                    continue
                grid = np.arange(speeds[0], speeds[-1] + 1e-9, config.speed_ladder_step_mps)
                self.ladders[incline] = [
                    build(
                        library.gait_at(incline, float(v), clamp=True),
                        f"interpolated_{incline:+.1f}deg_{v:.2f}mps",
                    )
                    for v in grid
                ]

    def nearest(self, incline_deg: float, speed_mps: float) -> ControlGait:
        """The gait nearest in incline; among those (within 0.5°), nearest in speed."""
        best = min(abs(g.incline_deg - incline_deg) for g in self.gaits.values())
        near = [g for g in self.gaits.values() if abs(g.incline_deg - incline_deg) <= best + 0.5]
        return min(near, key=lambda g: abs(g.speed_mps - speed_mps))

    def speed_beyond(self, gait: ControlGait, target_mps: float) -> float:
        """``target_mps`` minus the nearest speed the library has at ``gait``'s incline (only
        ``gait``'s own speed for an incline it does not store) [m/s]."""
        speeds = self._speeds.get(gait.incline_deg) or [gait.speed_mps]
        return target_mps - min(max(target_mps, speeds[0]), speeds[-1])


def _check_model(library, path, robot: CassieModel) -> None:
    model = library.model
    problems = []
    if tuple(model.output_names) != OUTPUT_NAMES:
        problems.append(f"outputs {tuple(model.output_names)} are not {OUTPUT_NAMES}")
    if tuple(model.joint_names) != robot.joint_names:
        problems.append("its joint names differ from the design model's")
    if tuple(model.actuator_names) != robot.actuator_names:
        problems.append("its actuator names differ from the design model's")
    if problems:
        raise LibraryRefusedError(path, None, problems)


class Selection(NamedTuple):
    """A step's gait, and why it is not the band's if it is not (``missing``)."""

    gait: ControlGait
    missing: str | None


class GaitSelector:
    """Picks each step's gait (stateless: the current gait is passed in)."""

    def __init__(self, config: GaitSelectionConfig, bank: GaitBank) -> None:
        self.config = config
        self.bank = bank
        self.bands = config.bands
        if config.nearest_incline:
            stored = bank.inclines
            edges = [-90.0] + [(a + b) / 2 for a, b in itertools.pairwise(stored)]
            self.bands = tuple(GaitBand(e, i) for e, i in zip(edges, stored, strict=True))
        self.start_gait = bank.nearest(0.0, config.start_speed_mps)

    def select(
        self,
        incline_deg: float,
        target_mps: float | None,
        measured_mps: float | None,
        current: ControlGait,
    ) -> Selection:
        """The gait of the next step.

        Args:
            incline_deg: The estimated incline [deg].
            target_mps: The speed aimed for (``None`` without a command) [m/s].
            measured_mps: The last step's mean speed (``None`` if unknown) [m/s].
            current: The gait of the step that ends.
        """
        cfg, bank = self.config, self.bank
        if bank.interpolated:
            key = min(bank.interpolated, key=lambda k: abs(k - incline_deg))
            return Selection(bank.interpolated[key], None)
        band = self.bands[0]
        for candidate in self.bands:
            if incline_deg >= candidate.from_incline_deg:
                band = candidate
        target = target_mps if cfg.select_by_speed else None
        speed = target
        if speed is not None and measured_mps is not None:
            # The orbit nearest the robot's state, not up and away from the command.
            window = cfg.speed_ladder_window_mps
            speed = min(max(speed, measured_mps - window), measured_mps + window)
            speed = min(speed, max(target, current.speed_mps))
        gait = bank.nearest(band.gait_incline_deg, cfg.start_speed_mps if speed is None else speed)
        ladder = bank.ladders.get(gait.incline_deg)
        if ladder is not None and speed is not None:
            rung = min(range(len(ladder)), key=lambda i: abs(ladder[i].speed_mps - speed))
            now = next((i for i, g in enumerate(ladder) if g is current), None)
            if now is not None:
                most = cfg.speed_ladder_max_rungs
                rung = now + max(-most, min(most, rung - now))
                if abs(ladder[now].speed_mps - speed) < 0.75 * cfg.speed_ladder_step_mps:
                    rung = now  # hysteresis (record 0010)
            gait = ladder[rung]
        missing = None
        if abs(gait.incline_deg - band.gait_incline_deg) > 0.5:
            missing = f"no gait at {band.gait_incline_deg}°; using {gait.gait_id}"
        return Selection(gait, missing)
