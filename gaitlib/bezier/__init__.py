"""Bézier virtual constraints over a gait phase s ∈ [0, 1] (NumPy only, no solver imports).

A gait's outputs (joint angles [rad], foot positions [m]) are written as Bézier curves
``b(s) = Σ_i α_i B_{i,M}(s)`` with control points ``alpha`` of shape (n_out, M + 1):

* :func:`bernstein_basis` and :func:`evaluate` compute the basis and the curves, with first and
  second phase derivatives; :func:`evaluate` has a fast scalar path for runtime control.
* :func:`fit` turns sampled trajectories into control points (optionally pinning endpoints).
* :func:`elevate_degree`, :func:`mirror` and :func:`hold_start` edit control points without
  changing (respectively: while predictably reshaping) the curves.
* :class:`BezierCurves` holds validated, named control points for one gait.
"""

from gaitlib.bezier.basis import bernstein_basis
from gaitlib.bezier.bezier_curves import BezierCurves
from gaitlib.bezier.curve import elevate_degree, evaluate
from gaitlib.bezier.fit import BezierFitError, fit
from gaitlib.bezier.manipulate import hold_start, hold_start_weights, mirror

__all__ = [
    "BezierCurves",
    "BezierFitError",
    "bernstein_basis",
    "elevate_degree",
    "evaluate",
    "fit",
    "hold_start",
    "hold_start_weights",
    "mirror",
]
