"""Edits of Bézier control points that reshape a gait without re-solving it.

:func:`mirror` turns a gait for one stance leg into the gait for the other; :func:`hold_start`
delays the swing foot's sagittal motion so it rises before it travels (stepping onto a stair).
Both return new arrays and leave their input untouched. Because a Bézier curve is linear in its
control points, both act on the whole curve in a predictable way.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.bezier._validate import check_fraction, control_points, is_integer
from gaitlib.errors import ConfigError

__all__ = ["hold_start", "hold_start_weights", "mirror"]


def mirror(alpha: ArrayLike, signs: Sequence[float]) -> NDArray[np.float64]:
    """Mirror gait outputs between left and right stance by flipping the sign of some outputs.

    The outputs are assumed to be written in stance/swing terms (stance leg, swing leg) so that
    switching the stance leg maps each output onto itself, possibly with a sign change (a
    lateral position [m], a roll or yaw angle [rad]). No rows are swapped. Applying the same
    mirror twice returns the original control points.

    Args:
        alpha: Control points, shape (n_out, M + 1) or (M + 1,) for a single output.
        signs: One sign per output, each exactly +1 or -1 (length n_out, or 1 for 1-D alpha).

    Returns:
        New control points, each row multiplied by its sign; same shape as ``alpha``.

    Raises:
        ConfigError: ``alpha`` is malformed or ``signs`` has the wrong length or an entry that
            is not ±1.
    """
    coefficients = control_points(alpha, finite=True)
    rows = np.atleast_2d(coefficients)
    try:
        sign_values = np.asarray(signs, dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError("signs", signs, "a sequence of +1/-1, one per output") from err
    if sign_values.shape != (rows.shape[0],):
        raise ConfigError("signs.shape", sign_values.shape, f"({rows.shape[0]},), one per output")
    bad = np.abs(sign_values) != 1.0
    if bad.any():
        index = int(np.argmax(bad))
        raise ConfigError(f"signs[{index}]", float(sign_values[index]), "+1 or -1")
    mirrored = sign_values[:, None] * rows
    return mirrored if coefficients.ndim == 2 else mirrored[0]


def hold_start_weights(degree: int, n_points: int | None = None) -> NDArray[np.float64]:
    """Per-control-point weights ``w_i`` used by :func:`hold_start`, shape (degree + 1,).

    ``w_0 = 0`` and ``w_M = 0`` (the endpoints never move), ``w_i = 1`` for the first
    ``n_points`` interior points ``i = 1..n_points``, and beyond them the weight tapers linearly
    to zero at the end point: ``w_i = (M − i) / (M − n_points)`` for ``n_points < i < M``. The
    default ``n_points = M − 1`` gives every interior point full weight. The weights never
    increase along the curve, so early control points move at least as far as later ones.

    Args:
        degree: Curve degree M >= 2 (a curve needs interior points to hold).
        n_points: Number of interior points at full weight, 1..M − 1 (default M − 1).

    Raises:
        ConfigError: ``degree`` < 2 or ``n_points`` out of range.
    """
    if not is_integer(degree) or degree < 2:
        raise ConfigError("degree", degree, "an integer >= 2 (interior control points to move)")
    if n_points is None:
        n_points = degree - 1
    if not is_integer(n_points) or not 1 <= n_points <= degree - 1:
        raise ConfigError("n_points", n_points, f"an integer in [1, {degree - 1}] or None")
    index = np.arange(degree + 1)
    weights = np.clip((degree - index) / (degree - n_points), 0.0, 1.0)
    weights[0] = 0.0
    return weights


def hold_start(
    alpha: ArrayLike,
    rows: int | Sequence[int],
    amount: float,
    n_points: int | None = None,
) -> NDArray[np.float64]:
    """Make some outputs linger near their initial value early in the phase.

    Following the Cassie stair-stepping practice ("reposition the interior control points
    associated with the sagittal plane motion of the swing foot, moving them closer to the
    initial control point"), each interior control point of the chosen rows becomes
    ``α_i ← α_0 + (1 − amount · w_i)(α_i − α_0)`` with the weights of
    :func:`hold_start_weights` (1 for the first ``n_points`` interior points, then tapering to 0
    at the end point).

    Effect on the curve ``b``:

    * ``b(0) = α_0`` and ``b(1) = α_M`` are unchanged (the endpoints have zero weight).
    * The initial slope ``b'(0) = M(α_1 − α_0)`` is scaled by ``1 − amount · w_1``, so the
      output leaves its initial value more slowly and stays near ``α_0`` longer; with
      ``amount = 1`` it starts with zero slope. The motion is made up later in the phase, so
      the final slope ``b'(1)`` grows in magnitude whenever ``α_{M−1}`` moves.
    * If all ``α_i − α_0`` have one sign (e.g. a swing foot that only moves forward), then
      ``|b(s) − α_0|`` does not increase at any phase s: ``b − α_0`` is a non-negative
      combination of the ``α_i − α_0``, each shrunk by ``1 − amount · w_i`` ∈ [0, 1].

    Args:
        alpha: Control points, shape (n_out, M + 1) or (M + 1,) for a single output; M >= 2.
        rows: Index (or indices) of the output rows to hold, e.g. the swing foot's sagittal
            position; each in [0, n_out), no repeats. Other rows are copied unchanged.
        amount: How far to pull the interior points toward ``α_0``, in [0, 1] [-]; 0 leaves the
            curve unchanged, 1 moves the full-weight points onto ``α_0``.
        n_points: Number of interior points at full weight, 1..M − 1 (default M − 1, all).

    Returns:
        New control points with the same shape as ``alpha``; the input is untouched.

    Raises:
        ConfigError: ``alpha`` is malformed or of degree < 2, ``rows`` has an out-of-range or
            repeated index, or ``amount`` or ``n_points`` is out of range.
    """
    held = np.array(control_points(alpha, finite=True), dtype=float)
    table = np.atleast_2d(held)  # a view: edits reach ``held``
    amount = check_fraction(amount, "amount")
    weights = hold_start_weights(table.shape[1] - 1, n_points)
    selected = _row_indices(rows, table.shape[0])
    start = table[selected, :1]
    # α_i − amount·w_i·(α_i − α_0) equals the documented update and is exact where w_i = 0.
    table[selected] -= amount * weights * (table[selected] - start)
    return held


def _row_indices(rows: int | Sequence[int], n_out: int) -> list[int]:
    """Check row indices (one int or a sequence) against the number of outputs."""
    indices = [rows] if is_integer(rows) else rows
    try:
        indices = list(indices)  # type: ignore[arg-type]
    except TypeError as err:
        raise ConfigError("rows", rows, "an output index or a sequence of indices") from err
    for position, index in enumerate(indices):
        if not is_integer(index) or not 0 <= index < n_out:
            raise ConfigError(f"rows[{position}]", index, f"an integer in [0, {n_out - 1}]")
    if len(set(indices)) != len(indices):
        raise ConfigError("rows", rows, "distinct output indices")
    return [int(index) for index in indices]
