"""Least-squares fit of Bézier curves to sampled trajectories, with optional pinned endpoints.

This is the step that turns an optimized gait (outputs sampled at collocation phases) into the
virtual constraints stored in a library file.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.bezier._validate import check_degree, control_points, phase_array
from gaitlib.bezier.basis import basis_matrix
from gaitlib.errors import ConfigError, GaitlibError

__all__ = ["BezierFitError", "fit"]

ENDPOINT_PHASE_TOLERANCE = 1e-9
"""How far s[0] may be from 0 (and s[-1] from 1) when that endpoint is pinned [-]."""


class BezierFitError(GaitlibError):
    """The samples do not determine the Bézier coefficients (numerically rank-deficient fit).

    Attributes:
        degree: Degree M of the requested fit.
        rank: Numerical rank of the (weighted) design matrix of the free coefficients.
        n_free: Number of free coefficients per output (M + 1 minus the pinned endpoints).
        n_samples: Number of samples given.
    """

    def __init__(self, degree: int, rank: int, n_free: int, n_samples: int) -> None:
        self.degree = degree
        self.rank = rank
        self.n_free = n_free
        self.n_samples = n_samples
        super().__init__(
            f"the degree-{degree} Bézier fit is rank deficient (rank {rank} < {n_free} free "
            f"coefficients, {n_samples} samples): spread the phases over [0, 1] or lower the "
            "degree"
        )


def fit(
    s: ArrayLike,
    y: ArrayLike,
    degree: int,
    *,
    fix_start: bool = False,
    fix_end: bool = False,
    weights: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Fit Bézier control points to sampled trajectories by (weighted) least squares.

    Minimises ``Σ_k w_k ‖b(s_k) − y_k‖²`` over the control points, independently for each output
    (all outputs share one design matrix, so this is a single multi-right-hand-side solve).

    Pinned endpoints are equality constraints ``b(0) = y[:, 0]`` and/or ``b(1) = y[:, -1]``.
    Because a Bézier curve interpolates its end control points (``b(0) = α_0``,
    ``b(1) = α_M``), the constraint matrix selects coefficients: its null space is spanned by the
    remaining coefficients. The null-space method therefore solves the constrained problem
    exactly by fixing those coefficients, moving their columns to the right-hand side and
    solving the least-squares problem in the free ones. The pinned values are copied bit for bit.

    Args:
        s: Sample phases [-], 1-D, strictly increasing, inside [0, 1].
        y: Samples, shape (n_out, n_samples) or (n_samples,), in the outputs' units.
        degree: Degree M of the fitted curves (M + 1 control points per output); needs at least
            M + 1 samples, and M >= 1 when both endpoints are pinned.
        fix_start: Pin ``b(0) = y[:, 0]``; requires ``s[0] == 0`` (to within 1e-9).
        fix_end: Pin ``b(1) = y[:, -1]``; requires ``s[-1] == 1`` (to within 1e-9).
        weights: Optional positive weight per sample, shape (n_samples,) [-]; default all ones.

    Returns:
        Control points of shape (n_out, M + 1), or (M + 1,) for 1-D ``y``.

    Raises:
        ConfigError: An input is malformed: too few samples for the degree, phases not strictly
            increasing or outside [0, 1], ``y`` or ``weights`` not matching ``s``, non-finite
            samples, or a pinned endpoint whose phase is not 0 (or 1). The field names it.
        BezierFitError: The samples do not determine the coefficients numerically.
    """
    degree = check_degree(degree, minimum=1 if fix_start and fix_end else 0)
    phases = _sample_phases(s, degree, fix_start, fix_end)
    samples = control_points(y, field="y", finite=True)
    if samples.shape[-1] != phases.size:
        expected = f"(n_out, {phases.size}) or ({phases.size},) to match len(s) = {phases.size}"
        raise ConfigError("y.shape", samples.shape, expected)
    sample_weights = _sample_weights(weights, phases.size)

    rows = np.atleast_2d(samples)  # (n_out, n_samples)
    alpha = np.zeros((rows.shape[0], degree + 1))
    pinned = []
    if fix_start:
        alpha[:, 0] = rows[:, 0]
        pinned.append(0)
    if fix_end:
        alpha[:, degree] = rows[:, -1]
        pinned.append(degree)
    free = [i for i in range(degree + 1) if i not in pinned]

    if free:
        design = basis_matrix(phases, degree, 0)  # (n_samples, M + 1)
        target = rows.T - design[:, pinned] @ alpha[:, pinned].T  # (n_samples, n_out)
        scale = np.sqrt(sample_weights)[:, None]
        solution, _, rank, _ = np.linalg.lstsq(scale * design[:, free], scale * target, rcond=None)
        if rank < len(free):
            raise BezierFitError(degree, int(rank), len(free), phases.size)
        alpha[:, free] = solution.T
    return alpha if samples.ndim == 2 else alpha[0]


def _sample_phases(s: ArrayLike, degree: int, fix_start: bool, fix_end: bool) -> np.ndarray:
    """Check the sample phases of a fit and return them as a 1-D float array."""
    if np.ndim(s) != 1:
        raise ConfigError("s.shape", np.shape(s), "a 1-D array of sample phases")
    phases = phase_array(s, extrapolate=False)
    if phases.size < degree + 1:
        raise ConfigError(
            "len(s)",
            phases.size,
            f">= {degree + 1} samples to fit degree {degree}: lower the degree or sample more",
        )
    steps = np.diff(phases)
    if (steps <= 0.0).any():
        index = int(np.argmax(steps <= 0.0)) + 1
        raise ConfigError(
            f"s[{index}]", float(phases[index]), f"strictly greater than s[{index - 1}]"
        )
    if fix_start and abs(phases[0]) > ENDPOINT_PHASE_TOLERANCE:
        raise ConfigError("s[0]", float(phases[0]), "0.0 when fix_start=True (b(0) is pinned)")
    if fix_end and abs(phases[-1] - 1.0) > ENDPOINT_PHASE_TOLERANCE:
        raise ConfigError("s[-1]", float(phases[-1]), "1.0 when fix_end=True (b(1) is pinned)")
    return phases


def _sample_weights(weights: ArrayLike | None, n_samples: int) -> np.ndarray:
    """Check per-sample weights (default all ones) and return them as a float array."""
    if weights is None:
        return np.ones(n_samples)
    try:
        values = np.asarray(weights, dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError("weights", weights, "a real array of positive weights") from err
    if values.shape != (n_samples,):
        raise ConfigError("weights.shape", values.shape, f"({n_samples},) to match len(s)")
    bad = ~(np.isfinite(values) & (values > 0.0))
    if bad.any():
        index = int(np.argmax(bad))
        raise ConfigError(f"weights[{index}]", float(values[index]), "a finite weight > 0")
    return values
