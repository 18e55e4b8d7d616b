"""The incline estimate: the stance sole's pitch, low-passed while the foot is flat.

Read between s = 0.2 and 0.8 while the stance sole does not rotate (pitch rate below
0.3 rad/s): elsewhere the foot rolls onto its heel or toe. The filter runs one step of
``dt / (dt + τ)`` per accepted tick, so its lag is several times τ (``filter_s``).
"""

from __future__ import annotations

import math

from gaitlib.control.output_dynamics import OutputState
from gaitlib.units import CONTROL_PERIOD_S

__all__ = ["InclineEstimator"]

_FLAT_PHASES = (0.2, 0.8)
_MAX_PITCH_RATE_RADPS = 0.3


class InclineEstimator:
    """Low-pass filter of the stance sole's pitch.

    Args:
        filter_s: Time constant τ of the filter [s].
    """

    def __init__(self, filter_s: float) -> None:
        self._gain = CONTROL_PERIOD_S / (CONTROL_PERIOD_S + filter_s)
        self.estimate_deg = 0.0

    def reset(self) -> None:
        """Back to level ground."""
        self.estimate_deg = 0.0

    def update(self, out: OutputState, phase: float) -> float:
        """Take this tick's sole pitch if the foot is flat; returns the estimate [deg]."""
        if not _FLAT_PHASES[0] <= phase <= _FLAT_PHASES[1]:
            return self.estimate_deg
        if abs(out.stance_pitch_rate_radps) > _MAX_PITCH_RATE_RADPS:
            return self.estimate_deg
        x_axis = out.stance_rotation[:, 0]
        measured = math.degrees(math.atan2(x_axis[2], math.hypot(x_axis[0], x_axis[1])))
        self.estimate_deg += self._gain * (measured - self.estimate_deg)
        return self.estimate_deg
