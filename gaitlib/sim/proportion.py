"""Confidence intervals of a success rate (a binomial proportion).

:func:`wilson_interval` is the Wilson score interval (Wilson 1927, "Probable inference, the law
of succession, and statistical inference", JASA 22:209): unlike the normal approximation it
stays inside [0, 1] and is not empty at 0 or n successes, which matters for the few runs of a
Monte Carlo row (20 runs all passing give [0.839, 1], not [1, 1]).
"""

from __future__ import annotations

import math

from gaitlib.errors import ConfigError

__all__ = ["Z_95", "wilson_interval"]

Z_95 = 1.959963984540054
"""The standard normal quantile of 0.975 (a two-sided 95 % interval)."""


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval ``(low, high)`` of ``successes`` out of ``trials``.

    ``centre ± half`` with ``centre = (p + z²/2n) / (1 + z²/n)`` and
    ``half = z·sqrt(p(1-p)/n + z²/4n²) / (1 + z²/n)``, ``p = successes / trials``.

    Raises:
        ConfigError: ``trials < 1`` or ``successes`` outside ``[0, trials]``.
    """
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ConfigError("trials", trials, "an integer >= 1")
    if isinstance(successes, bool) or not isinstance(successes, int):
        raise ConfigError("successes", successes, f"an integer in [0, {trials}]")
    if not 0 <= successes <= trials:
        raise ConfigError("successes", successes, f"an integer in [0, {trials}]")
    n, p = trials, successes / trials
    z2 = z * z
    denominator = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denominator
    # The exact ends at 0 and n successes (rounding would leave 1e-17 off).
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high
