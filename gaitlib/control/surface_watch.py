"""Surface watch: the speed of the surface under the stance foot, and stepping onto a walkway.

* **Surface speed**: the median stance-foot speed over s ∈ [0.05, 0.25] of each step (a median:
  the foot may slip or bounce early in stance). A change of more than ``change_mps``
  from the last step's is a :class:`SurfaceChange`: the step's sagittal range widens on the side
  that recovers from it (``docs/decisions/0005-surface-change.md``).
* **Boarding step**: a new stance foot carried ``boarding_speed_mps`` (Δv) or more faster than
  the last step's surface for half of ``boarding_window_s`` on end, between
  ``boarding_window_s`` and ``boarding_latest_s`` into the step, with the sagittal momentum
  about it m H Δv or more below the gait's, came down on a walkway much faster than the robot
  walks. The step is taken back: the last stance foot, still on the slower ground, carries the
  robot again and this foot swings once more, placed for a landing on the faster surface and
  not behind where it was (``docs/decisions/0006-boarding-step.md``). A foot carried by a
  surface moves steadily: a last half window of samples spread by more than Δv is an impact's
  kick, not a boarding (``docs/decisions/0302-agility-model-differences.md``). No step is
  checked after a partial carry: a stance foot that read faster than the surface before and
  ended its step back at that surface's speed (a foot across a walkway's edge, whose reading is
  neither surface's; ``docs/decisions/0013-partial-carry.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from gaitlib.control import settings as s
from gaitlib.units import CONTROL_PERIOD_S

__all__ = ["BoardingStep", "SurfaceChange", "SurfaceConfig", "SurfaceWatch"]

_WINDOW_PHASES = (0.05, 0.25)
# A step's stance foot that read more than _PARTIAL_CARRY_MPS faster than its speed from
# _LATE_PHASE on, which is within _PARTIAL_CARRY_MPS of the surface before, was dragged and
# then held (across a walkway's edge; decision 0013).
_LATE_PHASE = 0.6
_PARTIAL_CARRY_MPS = 0.1


@dataclass(frozen=True)
class SurfaceConfig:
    """Settings of :class:`SurfaceWatch`."""

    SECTION: ClassVar[str] = "surface"

    change_mps: float = s.number(
        0.2,
        "stance-foot speed change from the last step's that marks a new surface [m/s]",
        low=0.0,
    )
    boarding_speed_mps: float = s.number(
        0.4, "Δv of the boarding step (0: no boarding steps) [m/s]", low=0.0
    )
    boarding_window_s: float = s.number(
        0.04, "earliest boarding decision, from the step start [s]", low=0.0
    )
    boarding_latest_s: float = s.number(
        0.12, "latest boarding decision, from the step start [s]", low=0.0
    )
    overspeed_mps: float = s.number(
        0.6,
        "a step after one this much faster than aimed for may brake harder (0: off) [m/s]",
        low=0.0,
    )

    def __post_init__(self) -> None:
        s.validate(self)
        if self.boarding_latest_s < self.boarding_window_s:
            from gaitlib.errors import ConfigError

            raise ConfigError(
                "surface.boarding_latest_s", self.boarding_latest_s, ">= boarding_window_s [s]"
            )


class SurfaceChange(NamedTuple):
    """The surface under the new stance foot moves at another speed than the last one's.

    Attributes:
        faster: It moves further forward (onto a walkway: shorter steps recover); else
            further back (off it, onto a treadmill: longer steps).
        speed_mps: Its speed (median stance-foot speed along world x) [m/s].
    """

    faster: bool
    speed_mps: float


class BoardingStep(NamedTuple):
    """A boarding step to take now.

    Attributes:
        gain_mps: How much faster the new surface moves than the last [m/s].
        floor_x_m: World x of the belt foot: the next two footholds may not land behind it.
    """

    gain_mps: float
    floor_x_m: float


class SurfaceWatch:
    """Per-step surface speed and the boarding test (the state of both across steps)."""

    def __init__(self, config: SurfaceConfig) -> None:
        self.config = config
        self.forget()

    def forget(self) -> None:
        """Clear what was learnt while walking."""
        self.surface_speed_mps: float | None = None
        self._speed_before: float | None = None  # the reading of the step before
        self.floor_x_m: float | None = None  # world x the footholds may not land behind
        self._window: list[float] = []
        self._late: list[float] = []  # this step's stance-foot speeds from _LATE_PHASE on
        self._pending_gain_mps = 0.0  # > 0: the next step start is a boarding step
        self._after_boarding = False
        self._board_speed_sum = 0.0
        self._board_ticks = 0
        self._board_run: list[float] = []  # the counted run's speeds, for their spread
        self._checking = False

    def start_step(self) -> float:
        """A new step starts; returns the boarding gain [m/s] if it is a boarding step, else 0.

        A boarding step and the step after it are not checked (the first's stance foot is the
        one that was checked, the second lands on the faster surface on purpose), and both
        keep the floor behind the belt foot.
        """
        gain, self._pending_gain_mps = self._pending_gain_mps, 0.0
        pair = gain > 0 or self._after_boarding
        self._checking = self.config.boarding_speed_mps > 0 and not pair and self._steady()
        self._board_speed_sum, self._board_ticks = 0.0, 0
        self._board_run.clear()
        if not pair:
            self.floor_x_m = None
        self._after_boarding = gain > 0
        self._window, self._late = [], []
        return gain

    def _steady(self) -> bool:
        """False after a partial carry: the last step's stance foot read faster than the
        surface before it, but ended that step at the earlier surface's speed. A foot landing
        across a walkway's edge is dragged early in stance and then held by the ground, so its
        reading is neither surface's and no boarding test can rest on it."""
        speed, before, late = self.surface_speed_mps, self._speed_before, self._late
        if speed is None or before is None or not late:
            return True
        held = float(np.median(late))
        band = _PARTIAL_CARRY_MPS
        return not (speed - held > band and abs(held - before) <= band)

    def observe(self, stance_speed_mps: float, phase: float) -> SurfaceChange | None:
        """One tick's stance-foot speed along world x [m/s]; a change, once per step."""
        window = self._window
        if phase >= _LATE_PHASE:
            self._late.append(stance_speed_mps)
        if _WINDOW_PHASES[0] <= phase <= _WINDOW_PHASES[1]:
            window.append(stance_speed_mps)
        elif phase > _WINDOW_PHASES[1] and window:
            speed = float(np.median(window))
            window.clear()
            previous, self.surface_speed_mps = self.surface_speed_mps, speed
            self._speed_before = previous
            if previous is not None and abs(speed - previous) > self.config.change_mps:
                return SurfaceChange(speed > previous, speed)
        return None

    def boarding_candidate(self, elapsed_s: float, stance_speed_mps: float) -> float | None:
        """The speed gain [m/s] if the stance foot has been carried Δv faster long enough, and
        steadily (its last half window of samples spread by at most Δv).

        Call every tick with the time since the step start and the stance contact point's
        speed along world x; ``None`` while there is no candidate (the caller then still has
        to check the momentum deficit and call :meth:`board`).
        """
        if not self._checking:
            return None
        cfg = self.config
        if elapsed_s > cfg.boarding_latest_s:
            self._checking = False
            return None
        previous = self.surface_speed_mps
        if previous is None:
            return None
        if stance_speed_mps - previous >= cfg.boarding_speed_mps:
            self._board_run.append(stance_speed_mps)
            self._board_speed_sum += stance_speed_mps
            self._board_ticks += 1
        else:
            self._board_speed_sum, self._board_ticks = 0.0, 0
            self._board_run.clear()
        if (
            elapsed_s < cfg.boarding_window_s
            or self._board_ticks * CONTROL_PERIOD_S < 0.5 * cfg.boarding_window_s
        ):
            return None
        recent = self._board_run[-round(0.5 * cfg.boarding_window_s / CONTROL_PERIOD_S) :]
        if max(recent) - min(recent) > cfg.boarding_speed_mps:
            return None  # not carried steadily: a kick (decision 0302)
        return self._board_speed_sum / self._board_ticks - previous

    def board(self, gain_mps: float, belt_foot_x_m: float) -> BoardingStep:
        """Take the boarding step: the next step start is a boarding step of ``gain_mps``."""
        self._checking = False
        self._pending_gain_mps = gain_mps
        self.floor_x_m = belt_foot_x_m
        return BoardingStep(gain_mps, belt_foot_x_m)

    def deficit_threshold(self, mass_kg: float, height_m: float) -> float:
        """The momentum deficit m H Δv [kg·m²/s] that confirms a boarding candidate."""
        return mass_kg * height_m * self.config.boarding_speed_mps
