"""Step-up reflex: lift a swing foot that is caught on an edge early in its swing.

The gaits are made for an even surface, and the controller is blind: a swing foot that starts
just behind a raised edge (a treadmill's belt standing above the ground in front of it) meets
the edge with its toe and is held there, dragging along the belt for the whole step, while the
targets run on ahead. The reflex sees that as a swing foot that, between ``min_phase`` and
``max_phase``, lags its swing_foot_x target by more than ``lag_m`` while moving forward at less
than ``stall_fraction`` of the target's rate. It then raises the swing_foot_z target by
``lift_m`` (a smoothstep over ``rise_s``), holds the lift to ``hold_phase`` and blends it out
by s = 1, so the foot clears the edge and still comes down where the gait sends it, on whatever
is there (the touchdown rules of :mod:`~gaitlib.control.touchdown` see a landing on a higher
surface by the loaded swing spring). Once per step. Why these values:
``docs/decisions/0014-step-up-reflex.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from gaitlib.control import settings as s
from gaitlib.control.output_dynamics import OutputState
from gaitlib.control.placement import smoothstep
from gaitlib.errors import ConfigError
from gaitlib.model.outputs import Output

__all__ = ["StepUpConfig", "StepUpReflex"]

_X, _Z = int(Output.SWING_FOOT_X), int(Output.SWING_FOOT_Z)


@dataclass(frozen=True)
class StepUpConfig:
    """Settings of :class:`StepUpReflex`."""

    SECTION: ClassVar[str] = "step_up"

    lift_m: float = s.number(
        0.08, "swing_foot_z target raised by this once the foot is caught (0: off) [m]", low=0.0
    )
    lag_m: float = s.number(
        0.04,
        "caught: the swing foot this far behind its swing_foot_x target [m] ...",
        low=0.0,
        low_open=True,
    )
    stall_fraction: float = s.number(
        0.5,
        "... and moving forward at less than this fraction of the target's rate [-]",
        low=0.0,
    )
    min_phase: float = s.number(
        0.05, "earliest phase a caught foot is looked for [-]", low=0.0, high=1.0
    )
    max_phase: float = s.number(
        0.5, "latest phase a caught foot is looked for [-]", low=0.0, high=1.0
    )
    rise_s: float = s.number(0.04, "time over which the lift is raised [s]", low=0.0, low_open=True)
    hold_phase: float = s.number(
        0.75,
        "the lift is held to this phase and blended out by s = 1 [-]",
        low=0.0,
        high=1.0,
        high_open=True,
    )

    def __post_init__(self) -> None:
        s.validate(self)
        if not self.min_phase <= self.max_phase < self.hold_phase:
            raise ConfigError(
                "step_up.max_phase",
                self.max_phase,
                f">= min_phase ({self.min_phase}) and < hold_phase ({self.hold_phase}) [-]",
            )


class StepUpReflex:
    """Watches the swing foot of one step and lifts it once it is caught (reset every step)."""

    def __init__(self, config: StepUpConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """A new step: not caught."""
        self.caught_at_s: float | None = None  # time into the step the foot was caught [s]

    def watching(self, phase: float) -> bool:
        """Whether :meth:`apply` looks for a caught foot at this phase (on, not yet caught)."""
        cfg = self.config
        return (
            cfg.lift_m > 0.0
            and self.caught_at_s is None
            and cfg.min_phase <= phase <= cfg.max_phase
        )

    def apply(
        self,
        out: OutputState,
        targets: tuple[np.ndarray, np.ndarray, np.ndarray],
        phase: float,
        elapsed_s: float,
        step_duration_s: float,
        x_shift: tuple[float, float] = (0.0, 0.0),
    ) -> bool:
        """Add the lift to the targets ``(y_d, ẏ_d, ÿ_d)`` in place; whether the foot was
        found caught at this tick.

        Args:
            out: The measured outputs of this tick.
            targets: The output targets and their time derivatives (final but for the lift).
            phase: The step's phase s [-].
            elapsed_s: Time since the step started [s].
            step_duration_s: The gait's step duration T [s].
            x_shift: What is still to be added to the swing_foot_x target and its rate before
                tracking (the footholds' offset, :meth:`FootholdPlanner.x_shift`): the foot is
                judged against the target it tracks.
        """
        cfg = self.config
        if cfg.lift_m <= 0.0:
            return False
        yd, dyd, ddyd = targets
        caught = False
        if self.caught_at_s is None:
            if not self.watching(phase):
                return False
            lag = yd[_X] + x_shift[0] - out.y[_X]
            rate = dyd[_X] + x_shift[1]
            if lag <= cfg.lag_m or out.dy[_X] >= cfg.stall_fraction * rate:
                return False
            self.caught_at_s = elapsed_s
            caught = True
        u, du, ddu = smoothstep((elapsed_s - self.caught_at_s) / cfg.rise_s)
        du, ddu = du / cfg.rise_s, ddu / cfg.rise_s**2
        fade_s = (1.0 - cfg.hold_phase) * step_duration_s
        f, df, ddf = smoothstep((phase - cfg.hold_phase) / (1.0 - cfg.hold_phase))
        w, dw, ddw = 1.0 - f, -df / fade_s, -ddf / fade_s**2
        h = cfg.lift_m
        yd[_Z] += h * u * w
        dyd[_Z] += h * (du * w + u * dw)
        ddyd[_Z] += h * (ddu * w + 2.0 * du * dw + u * ddw)
        return caught
