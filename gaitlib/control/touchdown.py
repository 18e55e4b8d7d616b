"""Touchdown: when the swing foot has landed and the step ends.

A step ends at the first tick past ``min_phase`` at which the swing knee spring is loaded, or
the swing sole is at the expected ground (the stance sole's lower point plus the estimated
incline's rise over the step) and descending or loaded, or the foot has stalled within reach
of the ground after s = 1; at ``max_phase`` it ends regardless (a *forced* step end). The lower
sole points are used, not the contact frames, because the stance foot often rolls onto its toe
late in the step, lifting its contact frame. Why each threshold:
``docs/decisions/0003-touchdown.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from gaitlib.control import settings as s
from gaitlib.control.output_dynamics import OutputState
from gaitlib.model.outputs import Output

__all__ = ["TouchdownConfig", "TouchdownDetector"]

_X, _Z = Output.SWING_FOOT_X, Output.SWING_FOOT_Z


@dataclass(frozen=True)
class TouchdownConfig:
    """Settings of :class:`TouchdownDetector`."""

    SECTION: ClassVar[str] = "touchdown"

    min_phase: float = s.number(
        0.6,
        "earliest phase at which a touchdown is accepted [-]",
        low=0.0,
        high=1.0,
        high_open=True,
    )
    height_m: float = s.number(
        0.01,
        "swing sole's lower point this close above the expected ground [m] ...",
        low=0.0,
        low_open=True,
    )
    spring_rad: float = s.number(
        0.03,
        "... and descending, or the swing knee spring deflected beyond this [rad]",
        low=0.0,
        low_open=True,
    )
    load_spring_rad: float = s.number(
        0.03,
        "swing knee spring deflected beyond this: touchdown, whatever the geometry [rad]",
        low=0.0,
        low_open=True,
    )
    stalled_height_m: float = s.number(
        0.2,
        "10 ms past s = 1, a foot no longer descending within this of the ground [m]",
        low=0.0,
        low_open=True,
    )
    max_phase: float = s.number(
        1.15, "phase at which the step ends without a detected touchdown [-]", low=1.0, high=2.0
    )
    late_descent_mps: float = s.number(
        0.3,
        "past s = 1 the swing-foot height target keeps descending at this speed [m/s]",
        low=0.0,
        high=2.0,
    )

    def __post_init__(self) -> None:
        s.validate(self)


class TouchdownDetector:
    """Decides whether the swing foot has landed (stateless; one call per tick)."""

    def __init__(self, config: TouchdownConfig) -> None:
        self.config = config

    def landed(
        self,
        out: OutputState,
        phase: float,
        swing_spring_rad: float,
        incline_deg: float,
        step_duration_s: float,
    ) -> bool:
        """Whether the step ends now.

        Args:
            out: The outputs of this tick (current stance).
            phase: The step's phase s [-].
            swing_spring_rad: The swing knee spring deflection as measured [rad].
            incline_deg: The estimated incline [deg] (the ground rises over the step).
            step_duration_s: The gait's step duration T [s].
        """
        cfg = self.config
        if phase < cfg.min_phase:
            return False
        if phase >= cfg.max_phase:
            return True
        spring = abs(swing_spring_rad)
        if spring > cfg.load_spring_rad:
            return True
        rise = out.y[_X] * math.tan(math.radians(incline_deg))
        height = out.swing_sole_low_m - out.stance_sole_low_m - rise
        if height < cfg.height_m and (out.dy[_Z] < 0.0 or spring > cfg.spring_rad):
            return True
        late = phase >= 1.0 + 0.01 / max(step_duration_s, 1e-3)
        return late and out.dy[_Z] > -0.1 and height < cfg.stalled_height_m

    def forced(self, phase: float) -> bool:
        """Whether a step end at ``phase`` is forced (no touchdown was seen)."""
        return phase >= self.config.max_phase
