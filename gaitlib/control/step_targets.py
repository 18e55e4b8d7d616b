"""The output targets of one step: the gait's Bézier curves, started where the robot is.

At every step start the gait domain's control points α (9 × (M+1)) get α₀, α₁ moved to the
measured output and rate, so the targets do not jump at impacts or gait switches. The first
step after the weight shift starts far from the gait (feet side by side): it may keep the
nominal shape shifted onto the measured outputs (``first``), except swing_foot_z and
swing_foot_pitch, which must end on the ground. A boarding step holds its swing foot where it
is (``hold_swing_x``). The curves are evaluated in the power basis (one matrix product per
tick gives the targets and both time derivatives). Past s = 1 the targets are held, but the
swing foot keeps descending at ``late_descent_mps``; :func:`onto_slope` moves the swing height
target from the gait's slope onto the estimated one.
"""

from __future__ import annotations

import math

import numpy as np

from gaitlib.control.gaits import bernstein_to_power
from gaitlib.control.output_dynamics import OutputState
from gaitlib.control.placement import smoothstep
from gaitlib.model.outputs import Output

__all__ = ["StepCurves", "Targets", "onto_slope"]

_X, _Z, _PITCH = int(Output.SWING_FOOT_X), int(Output.SWING_FOOT_Z), int(Output.SWING_FOOT_PITCH)

Targets = tuple[np.ndarray, np.ndarray, np.ndarray]
"""``(y_d, ẏ_d, ÿ_d)``: output targets (9,) and their time derivatives."""


class StepCurves:
    """The nine target curves of one step.

    Args:
        alpha: The gait domain's control points (9 × (M+1)); not modified.
        out: The measured outputs at the step start (``None``: the gait's own start).
        step_duration_s: T [s].
        first: Shift the whole curve onto the measured outputs (first step after the launch).
        hold_swing_x: Hold swing_foot_x at its measured value (a boarding step).
    """

    def __init__(
        self,
        alpha: np.ndarray,
        out: OutputState | None,
        step_duration_s: float,
        *,
        first: bool = False,
        hold_swing_x: bool = False,
    ) -> None:
        alpha = alpha.copy()
        if out is not None and first:
            shift = out.y - alpha[:, 0]
            shift[[_Z, _PITCH]] = 0.0
            alpha += shift[:, None]
        if out is not None:
            M = alpha.shape[1] - 1
            alpha[:, 0] = out.y
            alpha[:, 1] = out.y + out.dy * step_duration_s / M
            if hold_swing_x:
                alpha[_X, 2:] = out.y[_X]
        self.alpha = alpha
        self.T = step_duration_s
        powers = alpha @ bernstein_to_power(alpha.shape[1] - 1)
        k = np.arange(alpha.shape[1], dtype=float)
        self._exponents = k
        # y, dy/dt and d²y/dt² of the power basis stacked: one product per tick gives all three.
        n = alpha.shape[0]
        self._stacked = np.zeros((3 * n, alpha.shape[1]))
        self._stacked[:n] = powers
        self._stacked[n : 2 * n, :-1] = powers[:, 1:] * k[1:] / step_duration_s
        self._stacked[2 * n :, :-2] = powers[:, 2:] * (k[2:] * (k[2:] - 1.0)) / step_duration_s**2
        self._rows = n
        self._end = alpha[:, -1].tolist()

    @property
    def stacked(self) -> np.ndarray:
        """y, dy/dt, d²y/dt² in the power basis, stacked (27 × (M+1)): ``stacked @ s**k``."""
        return self._stacked

    def end(self, row: int) -> float:
        """The target of output ``row`` at s = 1."""
        return self._end[row]

    def at(self, phase: float, late_descent_mps: float) -> Targets:
        """Targets at ``phase`` (fresh arrays, views of one; held past s = 1, the swing foot
        descending)."""
        sc = min(max(phase, 0.0), 1.0)
        values = self._stacked @ sc**self._exponents  # basis 1, s, s², …
        n = self._rows
        yd, dyd, ddyd = values[:n], values[n : 2 * n], values[2 * n :]
        if phase >= 1.0:
            dyd[:] = ddyd[:] = 0.0
            yd[_Z] -= late_descent_mps * (phase - 1.0) * self.T
            dyd[_Z] = -late_descent_mps
        return yd, dyd, ddyd


def onto_slope(
    targets: Targets, gait_incline_deg: float, slope: float, phase: float, T: float
) -> None:
    """Move the swing_foot_z target from the gait's slope onto ``slope`` (tan of the
    estimated incline), x · (tan θ_est − tan θ_gait) blended in over the step, in place."""
    yd, dyd, ddyd = targets
    rise = math.tan(math.radians(gait_incline_deg)) - slope
    w, dw, ddw = smoothstep(phase)
    x, dx, ddx = yd[_X], dyd[_X], ddyd[_X]
    yd[_Z] -= rise * x * w
    dyd[_Z] -= rise * (dx * w + x * dw / T)
    ddyd[_Z] -= rise * (ddx * w + 2 * dx * dw / T + x * ddw / T**2)
