"""Bernstein polynomials: the basis in which every gaitlib Bézier curve is written.

A Bézier curve of degree M over the phase s ∈ [0, 1] is ``b(s) = Σ_i α_i B_{i,M}(s)`` with
``B_{i,M}(s) = C(M, i) s^i (1 − s)^(M − i)``. Derivatives in s follow from
``B'_{i,M}(s) = M (B_{i−1,M−1}(s) − B_{i,M−1}(s))``, where out-of-range terms are zero, so
the d-th derivative basis is the degree ``M − d`` basis pushed through d difference steps.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.bezier._validate import check_degree, check_derivative, phase_array

__all__ = ["bernstein_basis"]


@lru_cache(maxsize=64)
def binomials(degree: int) -> tuple[float, ...]:
    """Binomial coefficients ``C(degree, i)`` for ``i = 0..degree``, as floats (cached)."""
    return tuple(float(math.comb(degree, i)) for i in range(degree + 1))


def bernstein_basis(
    s: ArrayLike, degree: int, derivative: int = 0, *, extrapolate: bool = False
) -> NDArray[np.float64]:
    """Evaluate the Bernstein basis of a degree, or its derivative in the phase, at phases s.

    Args:
        s: Phase [-], a scalar or a 1-D array, inside [0, 1] unless ``extrapolate``.
        degree: Polynomial degree M >= 0; there are M + 1 basis polynomials.
        derivative: 0 for ``B_{i,M}(s)``, 1 for ``dB/ds``, 2 for ``d²B/ds²`` [1/phase^d].
        extrapolate: Allow phases outside [0, 1], where the polynomials are simply continued
            (they may then be negative and no longer sum to a convex combination).

    Returns:
        Array of shape (len(s), M + 1) whose entry (k, i) is the i-th basis polynomial (or its
        derivative) at ``s[k]``. A scalar ``s`` gives shape (M + 1,). At each phase the rows sum
        to 1 for ``derivative=0`` and to 0 otherwise.

    Raises:
        ConfigError: ``degree`` or ``derivative`` is out of range, ``s`` is not a scalar or 1-D
            array, or a phase is outside [0, 1] (the field names its index, e.g. ``s[3]``).
    """
    degree = check_degree(degree)
    derivative = check_derivative(derivative)
    scalar = np.ndim(s) == 0
    phases = phase_array(s, extrapolate)
    basis = basis_matrix(phases, degree, derivative)
    return basis[0] if scalar else basis


def basis_matrix(phases: NDArray[np.float64], degree: int, derivative: int) -> np.ndarray:
    """Unchecked vectorised basis: shape (len(phases), degree + 1)."""
    low = degree - derivative
    if low < 0:  # differentiating a polynomial more times than its degree
        return np.zeros((phases.size, degree + 1))
    powers = np.arange(low + 1)
    column = phases[:, None]
    basis = np.asarray(binomials(low)) * column**powers * (1.0 - column) ** (low - powers)
    for order in range(low + 1, degree + 1):
        raised = np.zeros((phases.size, order + 1))
        raised[:, 1:] += basis  # B_{i−1, order−1}
        raised[:, :-1] -= basis  # − B_{i, order−1}
        basis = order * raised
    return basis


def basis_at_phase(phase: float, degree: int, derivative: int) -> list[float]:
    """Unchecked basis at one phase in plain Python floats (the fast path of ``evaluate``).

    For the small degrees used in gaits (M <= 10) Python float arithmetic on a short list is
    several times faster than the equivalent NumPy calls, whose per-call overhead dominates.
    """
    low = degree - derivative
    if low < 0:
        return [0.0] * (degree + 1)
    rest = 1.0 - phase
    coefficients = binomials(low)
    phase_powers = [1.0] * (low + 1)
    rest_powers = [1.0] * (low + 1)
    for k in range(1, low + 1):
        phase_powers[k] = phase_powers[k - 1] * phase
        rest_powers[k] = rest_powers[k - 1] * rest
    basis = [coefficients[k] * phase_powers[k] * rest_powers[low - k] for k in range(low + 1)]
    for order in range(low + 1, degree + 1):
        shifted = [0.0, *basis]
        basis.append(0.0)
        basis = [order * (before - here) for before, here in zip(shifted, basis, strict=True)]
    return basis
