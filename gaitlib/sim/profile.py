"""Time profiles given as knots ``[[t, value], …]``: belt speed, incline, commanded speed.

Between two knots the value follows a quintic smoothstep (``10 s³ - 15 s⁴ + 6 s⁵``), so its
rate and acceleration are zero at every knot and bounded in between: over a segment of duration
``T`` and change ``Δ`` the peak rate is ``15/8 · Δ/T`` and the peak acceleration
``10/√3 · Δ/T²``. Before the first knot and after the last the value is held.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from gaitlib.errors import ConfigError

PEAK_RATE_FACTOR = 15.0 / 8.0
PEAK_ACCEL_FACTOR = 10.0 / math.sqrt(3.0)


@dataclass(frozen=True)
class Profile:
    """A smooth piecewise profile through ``knots`` (``(t_s, value)``, strictly increasing t)."""

    knots: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if not self.knots:
            raise ConfigError("profile", [], "at least one [t, value] knot")
        last = -math.inf
        for i, knot in enumerate(self.knots):
            if len(knot) != 2:
                raise ConfigError(f"[{i}]", list(knot), "a pair [t, value]")
            t, value = knot
            if not (math.isfinite(t) and math.isfinite(value)):
                raise ConfigError(f"[{i}]", list(knot), "finite numbers")
            if t < 0:
                raise ConfigError(f"[{i}]", list(knot), "a time t >= 0 [s]")
            if t <= last:
                raise ConfigError(f"[{i}]", list(knot), "times strictly increasing")
            last = t

    @staticmethod
    def constant(value: float) -> Profile:
        return Profile(((0.0, float(value)),))

    def _segment(self, t: float) -> tuple[int, float, float]:
        """Index of the segment holding ``t``, its duration and the phase ``s`` in [0, 1]."""
        knots = self.knots
        if t <= knots[0][0]:
            return -1, 1.0, 0.0
        for i in range(len(knots) - 1):
            t0, t1 = knots[i][0], knots[i + 1][0]
            if t < t1:
                return i, t1 - t0, (t - t0) / (t1 - t0)
        return len(knots) - 1, 1.0, 0.0

    def value(self, t: float) -> float:
        i, _, s = self._segment(t)
        if i < 0:
            return self.knots[0][1]
        if i == len(self.knots) - 1:
            return self.knots[-1][1]
        v0, v1 = self.knots[i][1], self.knots[i + 1][1]
        return v0 + (v1 - v0) * s**3 * (10.0 - 15.0 * s + 6.0 * s * s)

    def rate(self, t: float) -> float:
        """d value / dt at ``t``."""
        i, T, s = self._segment(t)
        if i < 0 or i == len(self.knots) - 1:
            return 0.0
        v0, v1 = self.knots[i][1], self.knots[i + 1][1]
        return (v1 - v0) / T * 30.0 * s * s * (1.0 - s) ** 2

    def acceleration(self, t: float) -> float:
        """d² value / dt² at ``t``."""
        i, T, s = self._segment(t)
        if i < 0 or i == len(self.knots) - 1:
            return 0.0
        v0, v1 = self.knots[i][1], self.knots[i + 1][1]
        return (v1 - v0) / T**2 * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)

    def peak_rate(self) -> float:
        """Largest |rate| over all segments (analytic)."""
        return max(
            (
                PEAK_RATE_FACTOR * abs(b[1] - a[1]) / (b[0] - a[0])
                for a, b in zip(self.knots, self.knots[1:], strict=False)
            ),
            default=0.0,
        )

    def peak_acceleration(self) -> float:
        """Largest |acceleration| over all segments (analytic)."""
        return max(
            (
                PEAK_ACCEL_FACTOR * abs(b[1] - a[1]) / (b[0] - a[0]) ** 2
                for a, b in zip(self.knots, self.knots[1:], strict=False)
            ),
            default=0.0,
        )

    def extremes(self) -> tuple[float, float]:
        values = [v for _, v in self.knots]
        return min(values), max(values)

    def constant_spans(self, end_s: float) -> list[tuple[float, float, float]]:
        """Spans ``(t0_s, t1_s, value)`` over ``[0, end_s]`` on which the profile is constant.

        Two consecutive knots with the same value bound a span, so do the time before the first
        knot and after the last (cut at ``end_s``); touching spans of one value merge.
        """
        knots = self.knots
        spans = []
        if knots[0][0] > 0:
            spans.append((0.0, knots[0][0], knots[0][1]))
        for (t0, v0), (t1, v1) in itertools.pairwise(knots):
            if v0 == v1:
                spans.append((t0, t1, v0))
        spans.append((knots[-1][0], max(end_s, knots[-1][0]), knots[-1][1]))
        merged: list[tuple[float, float, float]] = []
        for t0, t1, v in spans:
            t0, t1 = min(t0, end_s), min(t1, end_s)
            if t1 <= t0:
                continue
            if merged and merged[-1][2] == v and merged[-1][1] >= t0:
                merged[-1] = (merged[-1][0], t1, v)
            else:
                merged.append((t0, t1, v))
        return merged
