"""Which stored gaits make up an (incline, speed) query, and with what weights.

The rules, in order (``docs/library-format.md`` states the same):

1. **Exact**: a stored gait whose incline and speed are both within 1e-9 of the query is used
   as it is.
2. The axes are normalised before any geometry: ``u = incline_deg / 1 deg`` and
   ``w = speed_mps / 0.1 m/s``, so that 1 deg of incline weighs as much as 0.1 m/s of speed.
3. **One gait**: only its own point is covered.
4. **Linear**: when the points are collinear (a 1-D library, typically all gaits sharing one
   incline or one speed), between the two neighbours of the query along the line. Queries off
   the line are outside.
5. **Bilinear**: when the four corners of the grid cell around the query (the neighbouring
   distinct inclines and speeds) are all stored gaits.
6. **Barycentric**: otherwise, in the triangle of the Delaunay triangulation (normalised axes)
   that contains the query. Outside the convex hull of the points is outside.

Outside the covered region, :class:`~gaitlib.library.errors.OutsideLibraryRange` is raised, or
with ``clamp=True`` the nearest covered point (Euclidean distance in normalised axes) is used
instead and the result records that it was clamped. Weights are non-negative and sum to 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.spatial import ConvexHull, Delaunay, QhullError

from gaitlib.errors import ConfigError
from gaitlib.library.errors import OutsideLibraryRange
from gaitlib.library.records import POINT_TOLERANCE

INCLINE_SCALE_DEG = 1.0
"""Incline that counts as one normalised unit [deg]."""

SPEED_SCALE_MPS = 0.1
"""Speed that counts as one normalised unit [m/s]: 1 deg of incline ~ 0.1 m/s."""

_SCALE = np.array([INCLINE_SCALE_DEG, SPEED_SCALE_MPS])
_TOLERANCE = 1e-9
"""Geometric tolerance in normalised units."""

_Located = tuple[tuple[int, ...], np.ndarray, "InterpolationMethod"]


class InterpolationMethod(Enum):
    """How the weights of an interpolated gait were found."""

    EXACT = "exact"
    LINEAR = "linear"
    BILINEAR = "bilinear"
    BARYCENTRIC = "barycentric"


@dataclass(frozen=True, eq=False)
class Stencil:
    """The stored points that make up a query, and their weights.

    Attributes:
        indices: Indices into the ``points`` given to :func:`stencil`.
        weights: Non-negative weights summing to 1, one per index.
        method: How the weights were found.
        incline_deg: Incline of the point actually interpolated (after clamping) [deg].
        speed_mps: Speed of the point actually interpolated (after clamping) [m/s].
        clamped: Whether the query was outside and moved to the nearest covered point.
    """

    indices: tuple[int, ...]
    weights: np.ndarray
    method: InterpolationMethod
    incline_deg: float
    speed_mps: float
    clamped: bool


def stencil(
    points: Sequence[tuple[float, float]] | np.ndarray,
    incline_deg: float,
    speed_mps: float,
    *,
    clamp: bool = False,
) -> Stencil:
    """Finds the stored points and weights that interpolate the query (rules in module doc).

    Args:
        points: Stored ``(incline_deg, speed_mps)`` points, shape ``(n, 2)``, all distinct.
        incline_deg: Requested incline [deg].
        speed_mps: Requested speed [m/s].
        clamp: Use the nearest covered point instead of raising when the query is outside.

    Raises:
        OutsideLibraryRange: The query is not covered and ``clamp`` is false, or there are no
            points.
        ConfigError: The query is not finite.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    query = np.array([incline_deg, speed_mps], dtype=np.float64)
    if not np.all(np.isfinite(query)):
        raise ConfigError("(incline_deg, speed_mps)", (incline_deg, speed_mps), "finite numbers")
    if len(points) == 0:
        raise OutsideLibraryRange(incline_deg, speed_mps, None, None, "empty")
    scaled = points / _SCALE
    x = query / _SCALE
    located = _locate(points, scaled, x)
    clamped = located is None
    if located is None:
        if not clamp:
            raise _outside(points, scaled, query)
        x = _nearest_covered(scaled, x)
        located = _locate(points, scaled, x)
        if located is None:  # numerically on the boundary yet not found: use nearest gait
            nearest = int(np.argmin(np.linalg.norm(scaled - x, axis=1)))
            located = ((nearest,), np.ones(1), InterpolationMethod.EXACT)
    indices, weights, method = located
    if method is InterpolationMethod.EXACT:
        point = points[indices[0]]
    else:
        point = x * _SCALE if clamped else query
    weights = np.asarray(weights, dtype=np.float64)
    weights.flags.writeable = False
    return Stencil(indices, weights, method, float(point[0]), float(point[1]), clamped)


def _locate(points: np.ndarray, scaled: np.ndarray, x: np.ndarray) -> _Located | None:
    """Applies rules 1 and 3-6 at the normalised point ``x``; ``None`` when outside."""
    exact = np.flatnonzero(np.all(np.abs(points - x * _SCALE) <= POINT_TOLERANCE, axis=1))
    if exact.size:
        return (int(exact[0]),), np.ones(1), InterpolationMethod.EXACT
    if len(scaled) == 1:
        return None
    direction = _line_direction(scaled)
    if direction is not None:
        return _on_line(scaled, x, direction)
    return _in_grid_cell(scaled, x) or _in_triangle(scaled, x)


def _line_direction(scaled: np.ndarray) -> np.ndarray | None:
    """Unit direction of the line through all points, or ``None`` if they are not collinear."""
    centred = scaled - scaled.mean(axis=0)
    _, singular, vt = np.linalg.svd(centred)
    if len(singular) < 2 or singular[1] <= _TOLERANCE * max(1.0, singular[0]):
        return vt[0]
    return None


def _on_line(scaled: np.ndarray, x: np.ndarray, direction: np.ndarray) -> _Located | None:
    origin = scaled.mean(axis=0)
    s = (scaled - origin) @ direction
    sx = float((x - origin) @ direction)
    if np.linalg.norm(x - origin - sx * direction) > _TOLERANCE:
        return None
    if not s.min() - _TOLERANCE <= sx <= s.max() + _TOLERANCE:
        return None
    sx = float(np.clip(sx, s.min(), s.max()))
    below, above = np.flatnonzero(s <= sx), np.flatnonzero(s >= sx)
    lo, hi = int(below[np.argmax(s[below])]), int(above[np.argmin(s[above])])
    if lo == hi:
        return (lo,), np.ones(1), InterpolationMethod.LINEAR
    t = (sx - s[lo]) / (s[hi] - s[lo])
    return (lo, hi), np.array([1.0 - t, t]), InterpolationMethod.LINEAR


def _levels(values: np.ndarray) -> np.ndarray:
    """Distinct values, merging those closer than the tolerance."""
    ordered = np.sort(values)
    keep = [ordered[0]]
    for value in ordered[1:]:
        if value - keep[-1] > _TOLERANCE:
            keep.append(value)
    return np.array(keep)


def _bracket(levels: np.ndarray, value: float) -> tuple[float, float] | None:
    if not levels[0] - _TOLERANCE <= value <= levels[-1] + _TOLERANCE:
        return None
    lo = levels[levels <= value + _TOLERANCE].max()
    hi = levels[levels >= value - _TOLERANCE].min()
    return (lo, lo) if hi < lo else (lo, hi)


def _in_grid_cell(scaled: np.ndarray, x: np.ndarray) -> _Located | None:
    u = _bracket(_levels(scaled[:, 0]), float(x[0]))
    w = _bracket(_levels(scaled[:, 1]), float(x[1]))
    if u is None or w is None:
        return None
    corners = [(u[0], w[0]), (u[1], w[0]), (u[0], w[1]), (u[1], w[1])]
    indices = []
    for corner in corners:
        match = np.flatnonzero(np.all(np.abs(scaled - corner) <= _TOLERANCE, axis=1))
        if match.size == 0:
            return None
        indices.append(int(match[0]))
    tu = 0.0 if u[1] == u[0] else float(np.clip((x[0] - u[0]) / (u[1] - u[0]), 0.0, 1.0))
    tw = 0.0 if w[1] == w[0] else float(np.clip((x[1] - w[0]) / (w[1] - w[0]), 0.0, 1.0))
    corner_weights = [(1 - tu) * (1 - tw), tu * (1 - tw), (1 - tu) * tw, tu * tw]
    merged: dict[int, float] = {}
    for index, weight in zip(indices, corner_weights, strict=True):
        merged[index] = merged.get(index, 0.0) + weight
    return _nonzero(merged, InterpolationMethod.BILINEAR)


_TRIANGULATIONS: dict[bytes, Delaunay | None] = {}
"""Delaunay triangulations by their points' bytes: a library's points are triangulated once
per process (the first point location of a triangulation, which computes its barycentric
transforms, costs up to ~0.5 s on a loaded 2-core machine, decision 0103)."""


def _triangulation(scaled: np.ndarray) -> Delaunay | None:
    key = scaled.tobytes() + repr(scaled.shape).encode()
    if key not in _TRIANGULATIONS:
        if len(_TRIANGULATIONS) >= 16:
            _TRIANGULATIONS.clear()
        try:
            _TRIANGULATIONS[key] = Delaunay(scaled)
        except QhullError:
            _TRIANGULATIONS[key] = None
    return _TRIANGULATIONS[key]


def _in_triangle(scaled: np.ndarray, x: np.ndarray) -> _Located | None:
    triangulation = _triangulation(scaled)
    if triangulation is None:
        return None
    # The plain directed walk first (~0.3 ms); with a tolerance SciPy searches every simplex
    # (~0.3 s for a 21-gait library), so only a point just outside the hull pays for it.
    simplex = int(triangulation.find_simplex(x[np.newaxis, :])[0])
    if simplex < 0:
        simplex = int(triangulation.find_simplex(x[np.newaxis, :], tol=_TOLERANCE)[0])
    if simplex < 0:
        return None
    transform = triangulation.transform[simplex]
    b = transform[:2] @ (x - transform[2])
    barycentric = np.clip(np.append(b, 1.0 - b.sum()), 0.0, None)
    barycentric /= barycentric.sum()
    vertices = triangulation.simplices[simplex]
    weights = {int(i): float(wi) for i, wi in zip(vertices, barycentric, strict=True)}
    return _nonzero(weights, InterpolationMethod.BARYCENTRIC)


def _nonzero(weights: dict[int, float], method: InterpolationMethod) -> _Located:
    kept = {index: weight for index, weight in weights.items() if weight > 1e-15}
    total = sum(kept.values())
    return tuple(kept), np.array([w / total for w in kept.values()]), method


def _nearest_covered(scaled: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The covered point nearest to ``x`` (normalised axes): a point, segment or hull."""
    if len(scaled) == 1:
        return scaled[0]
    direction = _line_direction(scaled)
    if direction is not None:
        origin = scaled.mean(axis=0)
        s = (scaled - origin) @ direction
        sx = float((x - origin) @ direction)
        if sx <= s.min():
            return scaled[np.argmin(s)]
        if sx >= s.max():
            return scaled[np.argmax(s)]
        return origin + sx * direction
    best, best_distance = scaled[0], np.inf
    for i, j in ConvexHull(scaled).simplices:
        a, b = scaled[i], scaled[j]
        t = float(np.clip((x - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0))
        candidate = a if t == 0.0 else b if t == 1.0 else a + t * (b - a)
        distance = float(np.linalg.norm(x - candidate))
        if distance < best_distance:
            best, best_distance = candidate, distance
    return best


def _outside(points: np.ndarray, scaled: np.ndarray, query: np.ndarray) -> OutsideLibraryRange:
    if len(points) == 1:
        region = "a single gait: only its own point"
    elif _line_direction(scaled) is not None:
        region = "a 1-D library: only the segment through its points"
    else:
        region = "the convex hull of the gait points"
    inclines, speeds = points[:, 0], points[:, 1]
    return OutsideLibraryRange(
        float(query[0]),
        float(query[1]),
        (float(inclines.min()), float(inclines.max())),
        (float(speeds.min()), float(speeds.max())),
        region,
    )
