"""Heading: turn the pelvis back to the start heading and land the swing foot along it.

The nine outputs leave the heading free. The stance hip-yaw target turns the pelvis by
its yaw error (less the gait's own yaw sway); the swing hip-yaw target is corrected by the swing
sole's own heading error, less the part the hip-yaw joint's tracking error explains, blended in
over the step (on a slope the hip roll and pitch yaw the pitched foot). Why:
``docs/decisions/0007-heading.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from gaitlib.control import settings as s
from gaitlib.control.output_dynamics import OutputState
from gaitlib.control.placement import smoothstep
from gaitlib.model.outputs import Output
from gaitlib.side import Side

__all__ = ["HeadingConfig", "HeadingCorrection", "HeadingKeeper", "wrap_angle", "yaw_of"]

_SWING_YAW = int(Output.SWING_HIP_YAW)  # a plain int indexes an array faster than IntEnum


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped to [-π, π) [rad]."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def yaw_of(q: np.ndarray) -> float:
    """Yaw of the base quaternion ``q[3:7]`` (x y z w) [rad]."""
    x, y, z, w = q[3:7].tolist()
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@dataclass(frozen=True)
class HeadingConfig:
    """Settings of :class:`HeadingKeeper`."""

    SECTION: ClassVar[str] = "heading"

    gain: float = s.number(1.0, "gain on the hip-yaw targets (0: off) [-]", low=0.0)
    max_error_rad: float = s.number(
        0.3, "heading errors are clipped to ± this [rad]", low=0.0, low_open=True
    )

    def __post_init__(self) -> None:
        s.validate(self)


class HeadingCorrection(NamedTuple):
    """Changes of the hip-yaw targets [rad] and the pelvis heading error [rad]."""

    stance_yaw_rad: float
    swing_yaw_rad: float
    error_rad: float


class HeadingKeeper:
    """Keeps the start heading.

    Args:
        config: Settings.
        hip_yaw_up: The world-z component of each hip-yaw axis at the neutral pose (its sign
            says which way a positive hip yaw turns the pelvis).
    """

    def __init__(self, config: HeadingConfig, hip_yaw_up: dict[Side, float]) -> None:
        self.config = config
        self.hip_yaw_up = hip_yaw_up
        self.heading_rad = 0.0

    def reset(self, heading_rad: float) -> None:
        """Hold ``heading_rad`` [rad] from now on."""
        self.heading_rad = heading_rad

    def correct(
        self,
        q: np.ndarray,
        phase: float,
        swing_yaw_target_rad: float,
        nominal_yaw_rad: float,
        nominal_swing_heading_rad: float,
        out: OutputState,
        stance: Side,
    ) -> HeadingCorrection | None:
        """The hip-yaw target changes at phase ``phase`` (``None`` when the gain is 0)."""
        gain = self.config.gain
        if gain <= 0.0:
            return None
        bound = self.config.max_error_rad
        error = wrap_angle(yaw_of(q) - self.heading_rad - nominal_yaw_rad)
        error = min(max(error, -bound), bound)
        axis = self.hip_yaw_up[stance.other]
        foot = wrap_angle(out.swing_heading_rad - self.heading_rad - nominal_swing_heading_rad)
        foot -= axis * (float(out.y[_SWING_YAW]) - float(swing_yaw_target_rad))
        foot = min(max(foot, -bound), bound)
        return HeadingCorrection(
            gain * self.hip_yaw_up[stance] * error, gain * axis * foot * smoothstep(phase)[0], error
        )
