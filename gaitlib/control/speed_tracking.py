"""Speed tracking: the commanded speed and the integral that corrects the gaits' speed error.

The speed aimed for is the command plus a bias, integrated once per step from the step's mean
error (command − CoM speed along the slope relative to the stance foot). Steps during a command
ramp do not count; a step whose error is beyond ``integral_window_mps`` is a transient (a
surface change, a push) unless it unwinds the bias or has lasted ``integral_persist_steps``
steps the same way, and then it counts at the window's size. Why:
``docs/decisions/0004-speed-integral.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from gaitlib.control import settings as s

__all__ = ["SpeedTracker", "SpeedTrackingConfig"]


@dataclass(frozen=True)
class SpeedTrackingConfig:
    """Settings of :class:`SpeedTracker`."""

    SECTION: ClassVar[str] = "speed"

    integral_gain: float = s.number(
        0.3,
        "per step, the bias grows by this fraction of the step's mean error [-]",
        low=0.0,
        high=1.0,
    )
    max_bias_mps: float = s.number(0.5, "bound on the bias [m/s]", low=0.0)
    integral_window_mps: float = s.number(
        0.3,
        "a step's error beyond this is a transient (see the module) [m/s]",
        low=0.0,
        low_open=True,
    )
    integral_persist_steps: int = s.integer(
        3,
        "an error beyond the window this many steps the same way is a bias after all",
        low=1,
    )
    ramp_mps: float = s.number(
        0.05,
        "a step whose command changed more than this is a ramp and not integrated [m/s]",
        low=0.0,
    )

    def __post_init__(self) -> None:
        s.validate(self)


class SpeedTracker:
    """The command, the bias and the per-step speed means.

    Call :meth:`sample` every tick with the measured forward speed, :meth:`end_step` at a
    touchdown and :meth:`start_step` when the next step starts.
    """

    def __init__(self, config: SpeedTrackingConfig) -> None:
        self.config = config
        self.command_mps: float | None = None
        self.forget()

    def forget(self) -> None:
        """Clear what was learnt while walking (the command stays)."""
        self.bias_mps = 0.0
        self._beyond = 0  # signed: consecutive steps with an error beyond the window
        self.last_step_speed_mps: float | None = None
        self._speed_sum = 0.0
        self._command_sum = 0.0
        self._ticks = 0
        self._start_command_mps = 0.0

    def set_command(self, forward_speed_mps: float) -> None:
        """The commanded speed [m/s] (a non-finite value clears it)."""
        value = float(forward_speed_mps)
        self.command_mps = value if math.isfinite(value) else None

    def target_mps(self) -> float | None:
        """The speed aimed for: command + bias [m/s] (``None`` without a command)."""
        if self.command_mps is None:
            return None
        return self.command_mps + self.bias_mps

    def sample(self, forward_speed_mps: float) -> None:
        """Add one tick's measured forward speed to the step's means (with a command only)."""
        if self.command_mps is not None:
            self._speed_sum += forward_speed_mps
            self._ticks += 1
            self._command_sum += self.command_mps

    def start_step(self) -> None:
        """A new step: its means start empty."""
        self._speed_sum = self._command_sum = 0.0
        self._ticks = 0
        self._start_command_mps = self.command_mps or 0.0

    def end_step(self, integrate: bool) -> None:
        """The step ended: keep its mean speed, and integrate its error if ``integrate``."""
        ticks = self._ticks
        self.last_step_speed_mps = self._speed_sum / ticks if ticks else None
        if integrate:
            self._integrate()

    def overspeed_mps(self, gait_speed_mps: float) -> float:
        """The last step's mean speed minus the speed aimed for (the gait's without a command)."""
        measured = self.last_step_speed_mps
        if measured is None:
            return 0.0
        target = self.target_mps()
        return measured - (gait_speed_mps if target is None else target)

    def _integrate(self) -> None:
        cfg = self.config
        if self._ticks == 0 or self.command_mps is None:
            return
        if abs(self.command_mps - self._start_command_mps) > cfg.ramp_mps:
            self._beyond = 0
            return
        error = (self._command_sum - self._speed_sum) / self._ticks
        window = cfg.integral_window_mps
        if abs(error) > window:
            same = self._beyond * error > 0
            count = abs(self._beyond) + 1 if same else 1
            self._beyond = int(math.copysign(count, error))
            persistent = count >= cfg.integral_persist_steps
            if not persistent and error * self.bias_mps >= 0.0:
                return
            error = math.copysign(window, error)
        else:
            self._beyond = 0
        bound = cfg.max_bias_mps
        bias = self.bias_mps + cfg.integral_gain * error
        self.bias_mps = min(max(bias, -bound), bound)
