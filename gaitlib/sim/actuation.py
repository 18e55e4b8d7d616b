"""Actuation delay: the motor commands reach the simulated motors ``delay_s`` late.

The runner steps MuJoCo once per control tick (period ``dt``, 0.5 ms), holding ``ctrl`` for the
whole step. A delay ``τ = k·dt + f·dt`` (``k`` whole periods, ``0 ≤ f < 1``) is applied as a
**sub-step delay**: over step ``n`` the true delayed command is ``u[n-k]`` for the last
``(1 - f)·dt`` of the step and ``u[n-k-1]`` for the first ``f·dt``, so the step is given their
time-weighted mean ``(1 - f)·u[n-k] + f·u[n-k-1]``, the impulse the delayed command would apply
over that step. Whole periods come from a ring buffer of past commands; commands before the
first tick are zero (the motors are off before the controller's first command). A delay of 0
passes the command through unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from gaitlib.errors import ConfigError

__all__ = ["MAX_DELAY_S", "ActuationDelay"]

MAX_DELAY_S = 0.05  # a longer delay is a typo (50 ms is 100 control periods)


class ActuationDelay:
    """A delay line for the actuator command vector (``MjData.ctrl``).

    Args:
        delay_s: The delay [s], 0 ≤ delay ≤ :data:`MAX_DELAY_S`.
        period_s: The control period, one MuJoCo step [s].
        size: Length of the command vector (``MjModel.nu``).
    """

    def __init__(self, delay_s: float, period_s: float, size: int) -> None:
        if not (math.isfinite(delay_s) and 0.0 <= delay_s <= MAX_DELAY_S):
            raise ConfigError("actuation_delay_s", delay_s, f"a delay in [0, {MAX_DELAY_S:g}] s")
        if not (math.isfinite(period_s) and period_s > 0):
            raise ConfigError("period_s", period_s, "a control period > 0 [s]")
        periods = delay_s / period_s
        self.whole_periods = math.floor(periods + 1e-9)
        self.fraction = max(0.0, periods - self.whole_periods)
        if self.fraction < 1e-9:
            self.fraction = 0.0
        self.delay_s = delay_s
        # history[0] is the newest command; k + 2 commands cover u[n-k] and u[n-k-1].
        self._history = np.zeros((self.whole_periods + 2, size))

    @property
    def passthrough(self) -> bool:
        """True when the delay is zero (the command is applied as given)."""
        return self.whole_periods == 0 and self.fraction == 0.0

    def apply(self, ctrl: np.ndarray) -> None:
        """Take this tick's command ``ctrl`` and overwrite it, in place, with the delayed one."""
        if self.passthrough:
            return
        h = self._history
        h[1:] = h[:-1]
        h[0] = ctrl
        k, f = self.whole_periods, self.fraction
        ctrl[:] = (1.0 - f) * h[k] + f * h[k + 1]
