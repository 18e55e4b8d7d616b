"""Bézier curves given by their control points: evaluation and exact degree elevation.

Control points ``alpha`` have shape (n_out, M + 1), one row per output (a virtual-constraint
output such as a joint angle [rad] or a foot position [m]), or (M + 1,) for a single output.
Column i is the coefficient of the Bernstein polynomial ``B_{i,M}`` (see
:mod:`gaitlib.bezier.basis`). The curves are functions of a dimensionless phase s ∈ [0, 1];
derivatives are per unit phase. For time derivatives apply the chain rule with the phase rate:
``db/dt = b'(s) ṡ`` and ``d²b/dt² = b''(s) ṡ² + b'(s) s̈``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.bezier._validate import (
    check_degree,
    check_derivative,
    control_points,
    phase_array,
    scalar_phase,
)
from gaitlib.bezier.basis import basis_at_phase, basis_matrix

__all__ = ["elevate_degree", "evaluate"]

_SCALAR_TYPES = (float, int, np.floating, np.integer)


def evaluate(
    alpha: ArrayLike, s: ArrayLike, derivative: int = 0, *, extrapolate: bool = False
) -> NDArray[np.float64] | float:
    """Evaluate Bézier curves, or their first or second derivative in the phase.

    A scalar phase takes a fast path built for runtime control loops (a 2 kHz controller
    evaluates 9 outputs per tick). Measured on the development machine with
    ``python -m timeit -s "import numpy as np; from gaitlib.bezier import evaluate;
    a = np.random.default_rng(0).normal(size=(9, 6))" "evaluate(a, 0.37, 1)"``: for 9 outputs
    at degree 5, about 3.6 µs per call for ``derivative=0``, 4.7 µs for 1 and 5.3 µs for 2.

    Args:
        alpha: Control points, shape (n_out, M + 1) or (M + 1,), in the outputs' units. Their
            finiteness is not checked here (for speed); :class:`BezierCurves` checks it once.
        s: Phase [-], a scalar or a 1-D array, inside [0, 1] unless ``extrapolate``.
        derivative: 0 for ``b(s)``, 1 for ``db/ds``, 2 for ``d²b/ds²`` [output unit / phase^d].
        extrapolate: Continue the polynomials outside [0, 1] instead of raising. Runtime code
            whose phase may overshoot 1 before impact is detected usually prefers to clip.

    Returns:
        For 2-D ``alpha``: shape (n_out, len(s)), or (n_out,) for a scalar ``s``. For 1-D
        ``alpha``: shape (len(s),), or a float for a scalar ``s``.

    Raises:
        ConfigError: ``alpha`` has the wrong shape, ``derivative`` is not 0, 1 or 2, or a phase
            is outside [0, 1] (the field names its index, e.g. ``s[3]``).
    """
    coefficients = control_points(alpha)
    degree = coefficients.shape[-1] - 1
    derivative = check_derivative(derivative)
    if isinstance(s, _SCALAR_TYPES) or np.ndim(s) == 0:
        basis = basis_at_phase(scalar_phase(s, extrapolate), degree, derivative)
        return coefficients @ np.array(basis)
    basis = basis_matrix(phase_array(s, extrapolate), degree, derivative)
    return coefficients @ basis.T


def elevate_degree(alpha: ArrayLike, times: int = 1) -> NDArray[np.float64]:
    """Raise the degree of Bézier curves without changing them.

    Each elevation from degree M to M + 1 uses the exact identity
    ``α'_i = (i / (M + 1)) α_{i−1} + (1 − i / (M + 1)) α_i`` for ``i = 0..M+1``: the curve,
    its derivatives and its endpoints are unchanged, and the new control polygon lies closer
    to the curve. Useful to bring curves of different degrees to a common one before storing or
    interpolating them.

    Args:
        alpha: Control points, shape (n_out, M + 1) or (M + 1,).
        times: Number of elevations, an integer >= 0 (0 returns a copy).

    Returns:
        New control points of shape (n_out, M + 1 + times) (or 1-D), the input untouched.

    Raises:
        ConfigError: ``alpha`` has the wrong shape or non-finite entries, or ``times`` is not a
            non-negative integer.
    """
    elevated = np.array(control_points(alpha, finite=True), dtype=float)
    times = check_degree(times, field="times")
    for _ in range(times):
        new_degree = elevated.shape[-1]  # M + 1
        ratio = np.arange(new_degree + 1) / new_degree  # i / (M + 1)
        padded_before = np.concatenate([elevated[..., :1], elevated], axis=-1)  # α_{i−1}
        padded_here = np.concatenate([elevated, elevated[..., -1:]], axis=-1)  # α_i
        elevated = ratio * padded_before + (1.0 - ratio) * padded_here
    return elevated
