"""Input checks shared by the Bézier modules.

Every check raises :class:`gaitlib.errors.ConfigError` naming the offending field (with an index
when one entry is at fault), the value and what is allowed. The checks on the evaluation path
are kept cheap because a runtime controller calls :func:`gaitlib.bezier.evaluate` at kHz rates.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.errors import ConfigError

DERIVATIVES = (0, 1, 2)
"""Derivative orders in the phase s supported by evaluation and the basis."""


def is_integer(value: object) -> bool:
    """Whether ``value`` is a Python or NumPy integer (booleans excluded)."""
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def check_degree(degree: object, field: str = "degree", minimum: int = 0) -> int:
    """Return ``degree`` as an int after checking it is an integer ``>= minimum``."""
    if not is_integer(degree) or degree < minimum:
        raise ConfigError(field, degree, f"an integer >= {minimum}")
    return int(degree)


def check_derivative(derivative: object) -> int:
    """Return ``derivative`` as an int after checking it is 0, 1 or 2."""
    if not is_integer(derivative) or derivative not in DERIVATIVES:
        raise ConfigError("derivative", derivative, "0 (value), 1 (d/ds) or 2 (d²/ds²)")
    return int(derivative)


def scalar_phase(s: object, extrapolate: bool) -> float:
    """Return a scalar phase as a float, inside [0, 1] unless ``extrapolate``."""
    try:
        phase = float(s)  # type: ignore[arg-type]
    except (TypeError, ValueError) as err:
        raise ConfigError("s", s, "a real phase in [0, 1]") from err
    if extrapolate:
        if not math.isfinite(phase):
            raise ConfigError("s", phase, "a finite phase")
    elif not 0.0 <= phase <= 1.0:  # also rejects NaN
        raise ConfigError("s", phase, "a phase in [0, 1]; pass extrapolate=True to go outside")
    return phase


def phase_array(s: ArrayLike, extrapolate: bool) -> NDArray[np.float64]:
    """Return phases as a 1-D float array (a scalar becomes length 1), range-checked."""
    try:
        phases = np.asarray(s, dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError("s", s, "a real phase or 1-D array of phases in [0, 1]") from err
    if phases.ndim > 1:
        raise ConfigError("s.shape", phases.shape, "a scalar phase or a 1-D array of phases")
    phases = phases.reshape(-1)
    bad = ~np.isfinite(phases) if extrapolate else ~((phases >= 0.0) & (phases <= 1.0))
    if bad.any():
        index = int(np.argmax(bad))
        allowed = (
            "a finite phase"
            if extrapolate
            else "a phase in [0, 1]; pass extrapolate=True to go outside"
        )
        raise ConfigError(f"s[{index}]", float(phases[index]), allowed)
    return phases


def control_points(
    alpha: ArrayLike, field: str = "alpha", finite: bool = False
) -> NDArray[np.float64]:
    """Return Bézier coefficients as a float array of shape (n_out, M+1) or (M+1,).

    Args:
        alpha: Control points, one row per output.
        field: Name used in error messages.
        finite: Also reject NaN and infinite entries (skipped on the fast evaluation path).
    """
    try:
        array = np.asarray(alpha, dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, alpha, "a real array of Bézier control points") from err
    if array.ndim not in (1, 2) or array.size == 0:
        raise ConfigError(
            f"{field}.shape",
            array.shape,
            "(n_out, M+1) or (M+1,) with at least one output and one control point",
        )
    if finite and not np.isfinite(array).all():
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ConfigError(f"{field}[{', '.join(map(str, index))}]", array[index], "finite")
    return array


def check_fraction(value: object, field: str) -> float:
    """Return ``value`` as a float after checking it is a real number in [0, 1]."""
    if not isinstance(value, int | float | np.integer | np.floating) or isinstance(value, bool):
        raise ConfigError(field, value, "a real number in [0, 1]")
    if not 0.0 <= float(value) <= 1.0:
        raise ConfigError(field, value, "a real number in [0, 1]")
    return float(value)
