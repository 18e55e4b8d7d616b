"""Continuous dynamics of the ALIP models: the variable-height ALIP and its constant-height form.

Conventions (see ``docs/alip.md`` for the diagram). Each model lives in one vertical plane
spanned by a horizontal axis ``h`` and the up axis ``z = −gravity / |gravity|``:

* sagittal plane: ``h`` = forward (heading) axis ``x``; plane normal ``n = z × h = y`` (left);
* lateral plane: ``h`` = left axis ``y``; plane normal ``n = z × h = −x`` (backward).

With ``ρ = (ρ_h, ρ_z)`` the vector from the stance contact point to the CoM in the plane,

* ``θ_c = atan2(ρ_h, ρ_z)`` [rad]: angle of ρ from the up axis (from gravity's direction, so it
  holds on inclines), positive when the CoM is on the +h side of the contact (ahead of it in the
  sagittal plane, left of it in the lateral plane);
* ``r_c = |ρ|`` [m], so ``ρ = r_c (sin θ_c, cos θ_c)``;
* ``L`` [kg·m²/s]: whole-body angular momentum about the contact point, component along ``n``.
  For a point mass ``L = m (ρ_z v_h − ρ_h v_z) = m r_c² θ̇_c``: L is positive when θ_c grows
  (sagittal: ``L = L_y``; lateral: ``L = −L_x``);
* ``u`` [N·m]: external moment about the contact point along ``n`` from the ground on the
  stance foot (the stance ankle torque as felt by the whole robot). Positive u increases L.
  Cassie has no lateral ankle torque, so the lateral model uses ``u = 0``.

Variable-height ALIP (per plane, r_c(t) given by the nominal gait)::

    dθ_c/dt = L / (m r_c²)
    dL/dt   = m g r_c sin θ_c + u

It has no closed form. For a constant CoM height H (``ρ_z = H``) it reduces to the
constant-height ALIP in ``x_c = ρ_h``: ``ẋ_c = L / (m H)``, ``L̇ = m g x_c + u``, whose solution
is :class:`ConstantHeightAlip`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.height import check_positive
from gaitlib.units import GRAVITY_MPS2

__all__ = ["STANDARD_GRAVITY_MPS2", "ConstantHeightAlip", "alip_rates"]

STANDARD_GRAVITY_MPS2 = GRAVITY_MPS2  # the package's one value (gaitlib.units)
"""Gravitational acceleration used by default [m/s²] (Pinocchio's and MuJoCo's default)."""


def alip_rates(
    theta_rad: ArrayLike,
    L: ArrayLike,
    r_m: ArrayLike,
    mass_kg: float,
    u_nm: ArrayLike = 0.0,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Time derivatives of the variable-height ALIP state.

    Args:
        theta_rad: CoM angle θ_c from the up axis [rad] (scalar or array).
        L: Angular momentum about the contact point along the plane normal [kg·m²/s].
        r_m: Pendulum length r_c at this instant [m].
        mass_kg: Total mass m [kg].
        u_nm: Ankle moment u along the plane normal [N·m] (0 for the lateral plane).
        gravity_mps2: Gravitational acceleration g [m/s²].

    Returns:
        ``(dθ_c/dt [rad/s], dL/dt [N·m])``, broadcast over the inputs.
    """
    theta = np.asarray(theta_rad, dtype=float)
    r = np.asarray(r_m, dtype=float)
    theta_dot = np.asarray(L, dtype=float) / (mass_kg * r * r)
    L_dot = mass_kg * gravity_mps2 * r * np.sin(theta) + np.asarray(u_nm, dtype=float)
    return theta_dot, L_dot


@dataclass(frozen=True)
class ConstantHeightAlip:
    """Closed-form constant-height ALIP (Gong & Grizzle), the reference for the variable model.

    State ``(x_c, L)``: ``x_c = ρ_h`` the horizontal CoM offset from the contact [m] and L as in
    the module docstring. With ``ℓ = sqrt(g / H)`` and no ankle moment::

        x_c(t) = cosh(ℓt) x_c0 + sinh(ℓt) / (m H ℓ) L_0
        L(t)   = m H ℓ sinh(ℓt) x_c0 + cosh(ℓt) L_0

    Attributes:
        mass_kg: Total mass m [kg].
        height_m: Constant CoM height H above the contact point, along the up axis [m].
        gravity_mps2: Gravitational acceleration g [m/s²].
    """

    mass_kg: float
    height_m: float
    gravity_mps2: float = STANDARD_GRAVITY_MPS2

    def __post_init__(self) -> None:
        check_positive("mass_kg", self.mass_kg)
        check_positive("height_m", self.height_m)
        check_positive("gravity_mps2", self.gravity_mps2)

    @property
    def omega_1ps(self) -> float:
        """Natural frequency ℓ = sqrt(g / H) [1/s]."""
        return math.sqrt(self.gravity_mps2 / self.height_m)

    def transition_matrix(self, t_s: float) -> NDArray[np.float64]:
        """State transition matrix Φ(t) with ``(x_c, L)(t) = Φ(t) (x_c, L)(0)``, shape (2, 2)."""
        ell = self.omega_1ps
        mh_ell = self.mass_kg * self.height_m * ell
        c, s = math.cosh(ell * t_s), math.sinh(ell * t_s)
        return np.array([[c, s / mh_ell], [mh_ell * s, c]])

    def propagate(
        self, x_m: ArrayLike, L: ArrayLike, t_s: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Closed-form state after ``t_s`` seconds without ankle moment.

        Args:
            x_m: Initial horizontal CoM offset x_c0 [m].
            L: Initial angular momentum L_0 [kg·m²/s].
            t_s: Elapsed time(s) [s]; broadcast with the initial state.

        Returns:
            ``(x_c(t) [m], L(t) [kg·m²/s])``.
        """
        ell = self.omega_1ps
        mh_ell = self.mass_kg * self.height_m * ell
        t = np.asarray(t_s, dtype=float)
        x0, L0 = np.asarray(x_m, dtype=float), np.asarray(L, dtype=float)
        c, s = np.cosh(ell * t), np.sinh(ell * t)
        return c * x0 + s / mh_ell * L0, mh_ell * s * x0 + c * L0

    def pendulum(self, x_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Variable-height ALIP coordinates of a constant-height state.

        Args:
            x_m: Horizontal CoM offset x_c [m].

        Returns:
            ``(θ_c = atan2(x_c, H) [rad], r_c = hypot(x_c, H) [m])``; the angular momentum is
            the same in both models.
        """
        x = np.asarray(x_m, dtype=float)
        return np.arctan2(x, self.height_m), np.hypot(x, self.height_m)
