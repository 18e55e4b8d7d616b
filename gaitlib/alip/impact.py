"""Impact map of the variable-height ALIP: the state about the new stance foot after touchdown.

Point B is the old stance contact, point A the touchdown point of the swing foot, and
``P = p_A − p_B = (P_h, P_z)`` the stance→swing vector in the plane of the model (horizontal,
up). The impact is instantaneous: the CoM does not move and the angular momentum about A is
conserved through it (the impulse acts at A). Before the impact, the CoM velocity in the plane
follows from ``ρ = r_c (sin θ_c, cos θ_c)``::

    v_h = r_c⁻ cos θ_c⁻ θ̇_c⁻ + ṙ_c⁻ sin θ_c⁻
    v_z = −r_c⁻ sin θ_c⁻ θ̇_c⁻ + ṙ_c⁻ cos θ_c⁻          with θ̇_c⁻ = L⁻ / (m r_c⁻²)

The transfer formula ``L_A = L_B + m (p_B − p_A) × v_c`` along the plane normal gives::

    L⁺ = L⁻ − m [P_z v_h − P_h v_z]
    θ_c⁺ = sgn(r_c⁻ sin θ_c⁻ − P_h) · arccos((r_c⁻ cos θ_c⁻ − P_z) / r_c⁺)

Relation to the paper (robust-walking-paper, section "Impact Map for the New ALIP Model"):

* The bracket is the paper's. The paper prints ``L⁺ = L⁻ + m[…]``; that sign holds for the
  opposite orientation of L (``L = m(ρ_h v_z − ρ_z v_h) = −m r_c² θ̇_c``). With this package's
  convention ``L = +m r_c² θ̇_c`` (the one under which ``dθ_c/dt = L/(m r_c²)`` and
  ``dL/dt = m g r_c sin θ_c + u`` hold), the transfer formula requires the minus sign. The
  tests check both statements against Cartesian positions and velocities.
* arccos returns a value in [0, π]: it loses the side of the new contact on which the CoM is.
  The sign is restored from the horizontal offset of the CoM from A, ``r_c⁻ sin θ_c⁻ − P_h``
  (after a forward step the CoM is behind the new foot, so θ_c⁺ < 0).
* ``r_c⁺`` defaults to the geometric length ``|ρ⁻ − P|``; then the map is exact and
  θ_c⁺ = atan2(ρ_h − P_h, ρ_z − P_z). A caller may pass another r_c⁺ (e.g. the next step's
  nominal r_c(0)): the CoM height is then kept and its horizontal offset is not, and an
  arccos argument outside [−1, 1] raises :class:`ImpactGeometryError`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.errors import GaitlibError

__all__ = [
    "ImpactGeometryError",
    "PostImpactState",
    "com_velocity_in_plane",
    "impact_jacobian",
    "impact_map",
    "transfer_angular_momentum",
]

ARCCOS_ROUNDOFF = 1e-12
"""An arccos argument this far outside [−1, 1] is rounding and is clipped; beyond, it raises."""


class ImpactGeometryError(GaitlibError, ValueError):
    """The impact map's arccos argument is outside [−1, 1]: no pendulum of length r_c⁺ reaches.

    Attributes:
        argument: The offending value ``(r_c⁻ cos θ_c⁻ − P_z) / r_c⁺`` (the worst one of a
            batch).
        height_m: CoM height above the new contact, ``r_c⁻ cos θ_c⁻ − P_z`` [m].
        r_plus_m: The post-impact pendulum length that was asked for [m].
    """

    def __init__(self, argument: float, height_m: float, r_plus_m: float) -> None:
        self.argument = argument
        self.height_m = height_m
        self.r_plus_m = r_plus_m
        super().__init__(
            f"impact map: arccos argument {argument!r} is outside [-1, 1] (CoM height above the "
            f"new contact {height_m!r} m, r_c+ = {r_plus_m!r} m): pass r_plus_m=None to use the "
            "geometric length, or check the step vector and the nominal pendulum length"
        )


class PostImpactState(NamedTuple):
    """State just after touchdown, about the new stance contact A.

    Attributes:
        theta_rad: CoM angle θ_c⁺ [rad].
        L: Angular momentum L⁺ about A along the plane normal [kg·m²/s].
        r_m: Pendulum length r_c⁺ used by the map [m].
    """

    theta_rad: NDArray[np.float64] | float
    L: NDArray[np.float64] | float
    r_m: NDArray[np.float64] | float


def com_velocity_in_plane(
    theta_rad: ArrayLike, L: ArrayLike, r_m: ArrayLike, rdot_mps: ArrayLike, mass_kg: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """CoM velocity (v_h, v_z) [m/s] of the reduced model, with θ̇_c = L / (m r_c²)."""
    theta = np.asarray(theta_rad, dtype=float)
    r = np.asarray(r_m, dtype=float)
    rdot = np.asarray(rdot_mps, dtype=float)
    theta_dot = np.asarray(L, dtype=float) / (mass_kg * r * r)
    sin, cos = np.sin(theta), np.cos(theta)
    return r * cos * theta_dot + rdot * sin, -r * sin * theta_dot + rdot * cos


def transfer_angular_momentum(
    L_B: ArrayLike,
    point_B_m: ArrayLike,
    point_A_m: ArrayLike,
    com_velocity_mps: ArrayLike,
    mass_kg: float,
) -> NDArray[np.float64]:
    """Angular momentum about point A from that about B: ``L_A = L_B + m (p_B − p_A) × v_c``.

    Args:
        L_B: Angular momentum about B, a 3-vector [kg·m²/s].
        point_B_m: Position of B [m], 3-vector.
        point_A_m: Position of A [m], 3-vector.
        com_velocity_mps: CoM velocity v_c [m/s], 3-vector.
        mass_kg: Total mass m [kg].

    Returns:
        L_A, a 3-vector [kg·m²/s] (same frame as the inputs).
    """
    lever = np.asarray(point_B_m, dtype=float) - np.asarray(point_A_m, dtype=float)
    return np.asarray(L_B, dtype=float) + mass_kg * np.cross(lever, com_velocity_mps)


def impact_map(
    theta_minus_rad: ArrayLike,
    L_minus: ArrayLike,
    r_minus_m: ArrayLike,
    rdot_minus_mps: ArrayLike,
    step_vector_m: tuple[ArrayLike, ArrayLike],
    mass_kg: float,
    r_plus_m: ArrayLike | None = None,
) -> PostImpactState:
    """Map the pre-impact state about the old stance foot to the post-impact one about the new.

    Args:
        theta_minus_rad: θ_c⁻ [rad] (scalar or array; all inputs broadcast).
        L_minus: L⁻ about the old stance contact B [kg·m²/s].
        r_minus_m: r_c⁻ [m].
        rdot_minus_mps: ṙ_c⁻ [m/s].
        step_vector_m: ``(P_h, P_z)``, the vector from the stance to the swing foot in the
            plane: P_h along the plane's horizontal axis, P_z along up [m].
        mass_kg: Total mass m [kg].
        r_plus_m: r_c⁺ [m]; ``None`` (default) uses the geometric ``|ρ⁻ − P|``.

    Returns:
        The post-impact state (θ_c⁺, L⁺, r_c⁺).

    Raises:
        ImpactGeometryError: The arccos argument is outside [−1, 1] (only possible with an
            explicit ``r_plus_m``), or the CoM sits on the new contact (r_c⁺ = 0).
    """
    theta = np.asarray(theta_minus_rad, dtype=float)
    r = np.asarray(r_minus_m, dtype=float)
    P_h = np.asarray(step_vector_m[0], dtype=float)
    P_z = np.asarray(step_vector_m[1], dtype=float)
    v_h, v_z = com_velocity_in_plane(theta, L_minus, r, rdot_minus_mps, mass_kg)
    L_plus = np.asarray(L_minus, dtype=float) - mass_kg * (P_z * v_h - P_h * v_z)

    offset_h = r * np.sin(theta) - P_h  # CoM offset from the new contact, horizontal
    height = r * np.cos(theta) - P_z  # and vertical
    r_plus = np.hypot(offset_h, height) if r_plus_m is None else np.asarray(r_plus_m, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        argument = height / r_plus
    bad = ~(np.abs(argument) <= 1.0 + ARCCOS_ROUNDOFF)  # also catches NaN from r_plus = 0
    if np.any(bad):
        worst = np.flatnonzero(np.ravel(bad))[0]
        raise ImpactGeometryError(
            float(np.ravel(argument)[worst]),
            float(np.ravel(np.broadcast_to(height, np.shape(argument)))[worst]),
            float(np.ravel(np.broadcast_to(r_plus, np.shape(argument)))[worst]),
        )
    side = np.where(offset_h >= 0.0, 1.0, -1.0)
    theta_plus = side * np.arccos(np.clip(argument, -1.0, 1.0))
    if theta_plus.ndim == 0:
        return PostImpactState(float(theta_plus), float(L_plus), float(r_plus))
    return PostImpactState(theta_plus, L_plus, r_plus)


def impact_jacobian(
    theta_minus_rad: float,
    L_minus: float,
    r_minus_m: float,
    rdot_minus_mps: float,
    step_vector_m: tuple[float, float],
    mass_kg: float,
) -> NDArray[np.float64]:
    """Jacobian of the geometric impact map (``r_plus_m=None``) in the pre-impact state.

    The step vector, r_c⁻ and ṙ_c⁻ are held fixed (they follow the nominal gait).

    Returns:
        ``∂(θ_c⁺, L⁺) / ∂(θ_c⁻, L⁻)``, shape (2, 2).
    """
    theta, L, r, rdot = (
        float(theta_minus_rad),
        float(L_minus),
        float(r_minus_m),
        float(rdot_minus_mps),
    )
    P_h, P_z = float(step_vector_m[0]), float(step_vector_m[1])
    sin, cos = np.sin(theta), np.cos(theta)
    theta_dot = L / (mass_kg * r * r)
    # L⁺ = L − m [P_z v_h − P_h v_z]
    dvh_dtheta = -r * sin * theta_dot + rdot * cos
    dvz_dtheta = -r * cos * theta_dot - rdot * sin
    dvh_dL = cos / (mass_kg * r)
    dvz_dL = -sin / (mass_kg * r)
    dLp_dtheta = -mass_kg * (P_z * dvh_dtheta - P_h * dvz_dtheta)
    dLp_dL = 1.0 - mass_kg * (P_z * dvh_dL - P_h * dvz_dL)
    # θ⁺ = atan2(r sin θ − P_h, r cos θ − P_z)
    offset_h, height = r * sin - P_h, r * cos - P_z
    dthp_dtheta = (height * r * cos + offset_h * r * sin) / (offset_h**2 + height**2)
    return np.array([[dthp_dtheta, 0.0], [dLp_dtheta, dLp_dL]])
