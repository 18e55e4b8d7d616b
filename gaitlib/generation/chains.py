"""Ordering the gaits of a build and splitting the order into warm-start chains.

Consecutive gaits of a chain are neighbours in (incline, speed), so each starts from a nearby
solved gait: :func:`order_points` orders them, :func:`split_chains` cuts the order into one
contiguous chain per worker. Distances are in the normalised units of the library's
interpolation (:data:`~gaitlib.library.interpolation.INCLINE_SCALE_DEG`,
:data:`~gaitlib.library.interpolation.SPEED_SCALE_MPS`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitlib.library.interpolation import INCLINE_SCALE_DEG, SPEED_SCALE_MPS


def _scaled(points: Sequence[tuple[float, float]]) -> np.ndarray:
    return np.asarray(points, dtype=float).reshape(-1, 2) / [INCLINE_SCALE_DEG, SPEED_SCALE_MPS]


def point_distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Distance between two (incline [deg], speed [m/s]) points in normalised units.

    One unit is ``INCLINE_SCALE_DEG`` of incline or ``SPEED_SCALE_MPS`` of speed, the scales
    the library's interpolation uses.
    """
    return float(np.linalg.norm(_scaled([a])[0] - _scaled([b])[0]))


def order_points(points: Sequence[tuple[float, float]]) -> list[int]:
    """Visiting order of (incline, speed) points in which consecutive points are neighbours.

    A full grid is walked in snake (boustrophedon) order along its finer axis (the one with the
    smaller step in normalised units), so consecutive points are always grid neighbours.
    Scattered points form a nearest-neighbour chain from the lowest (incline, speed) point.

    Returns:
        Indices into ``points``.
    """
    n = len(points)
    if n <= 1:
        return list(range(n))
    scaled = _scaled(points)
    inclines = sorted({round(p[0], 9) for p in points})
    speeds = sorted({round(p[1], 9) for p in points})
    index = {(round(p[0], 9), round(p[1], 9)): i for i, p in enumerate(points)}
    if len(index) == n == len(inclines) * len(speeds) and len(inclines) > 1 and len(speeds) > 1:
        incline_step = np.min(np.diff(inclines)) / INCLINE_SCALE_DEG
        speed_step = np.min(np.diff(speeds)) / SPEED_SCALE_MPS
        outer, inner = (inclines, speeds) if speed_step <= incline_step else (speeds, inclines)
        order = []
        for k, a in enumerate(outer):
            row = inner if k % 2 == 0 else inner[::-1]
            for b in row:
                key = (a, b) if outer is inclines else (b, a)
                order.append(index[key])
        return order
    start = min(range(n), key=lambda i: (points[i][0], points[i][1]))
    order, left = [start], set(range(n)) - {start}
    while left:
        here = scaled[order[-1]]
        nearest = min(left, key=lambda i: (float(np.linalg.norm(scaled[i] - here)), i))
        order.append(nearest)
        left.remove(nearest)
    return order


def split_chains(items: Sequence[Any], n_chains: int) -> list[list[Any]]:
    """Splits an ordered list into ``n_chains`` contiguous chains of near-equal length.

    Fewer chains are returned when there are fewer items; no chain is empty.
    """
    n_chains = max(1, min(n_chains, len(items)))
    size, extra = divmod(len(items), n_chains)
    chains, start = [], 0
    for k in range(n_chains):
        stop = start + size + (1 if k < extra else 0)
        chains.append(list(items[start:stop]))
        start = stop
    return [c for c in chains if c]
