"""ALIP coordinates of a full-order robot state, computed with Pinocchio.

Given a configuration q, a velocity v and the stance contact point p (world frame), the
angular momentum about p is the centroidal angular momentum plus the moment of the CoM's linear
momentum, ``L_p = k_G + (c − p) × m v_c``. It and the CoM position are then expressed in the
sagittal and lateral planes of :mod:`gaitlib.alip.dynamics`:

* up ``z = −gravity_dir / |gravity_dir|``;
* forward ``x`` = ``forward_dir`` with its component along up removed, normalised;
* left ``y = z × x``.

Sagittal plane (x, z), normal y: ``θ = atan2(ρ·x, ρ·z)``, ``L = L_p·y``. Lateral plane (y, z),
normal ``z × y = −x``: ``θ = atan2(ρ·y, ρ·z)``, ``L = −L_p·x``. ``r`` is the length of ρ = c − p
projected on the plane (so that a point mass has ``L = m r² θ̇`` in both planes).

The lateral plane may take its own point (``lateral_point_world``): gaitlib's sagittal pivot is
on the toe axis and its lateral one the sole midpoint (:mod:`gaitlib.model.pivot`). Neither
plane depends on the point's position along its normal, so the two points differ only in what
each plane sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gaitlib.errors import ConfigError

__all__ = [
    "PlaneState",
    "ReducedState",
    "WorldPlanes",
    "plane_axes",
    "reduced_state",
    "world_planes",
]


@dataclass(frozen=True)
class PlaneState:
    """ALIP coordinates in one plane (see the module docstring for axes and signs).

    Attributes:
        theta_rad: CoM angle θ_c from the up axis, positive toward the plane's horizontal
            axis [rad].
        L: Angular momentum about the contact point along the plane normal [kg·m²/s].
        r_m: Length of the contact→CoM vector projected on the plane [m].
        rdot_mps: Its time derivative [m/s].
    """

    theta_rad: float
    L: float
    r_m: float
    rdot_mps: float


@dataclass(frozen=True, eq=False)
class ReducedState:
    """Reduced (ALIP) quantities of a full-order state.

    Attributes:
        sagittal: Coordinates in the sagittal plane (forward, up).
        lateral: Coordinates in the lateral plane (left, up).
        mass_kg: Total mass m [kg].
        com_position_world_m: CoM position c in the world frame, shape (3,) [m].
        com_velocity_world_mps: CoM velocity v_c in the world frame, shape (3,) [m/s].
        angular_momentum_about_contact_world: L_p in world axes, shape (3,) [kg·m²/s].
        forward_axis: Unit forward axis x used for the planes (world frame), shape (3,).
        lateral_axis: Unit left axis y = z × x (world frame), shape (3,).
        up_axis: Unit up axis z = −gravity direction (world frame), shape (3,).
    """

    sagittal: PlaneState
    lateral: PlaneState
    mass_kg: float
    com_position_world_m: NDArray[np.float64]
    com_velocity_world_mps: NDArray[np.float64]
    angular_momentum_about_contact_world: NDArray[np.float64]
    forward_axis: NDArray[np.float64]
    lateral_axis: NDArray[np.float64]
    up_axis: NDArray[np.float64]


def plane_axes(
    gravity_dir: ArrayLike = (0.0, 0.0, -1.0), forward_dir: ArrayLike = (1.0, 0.0, 0.0)
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Unit forward, left and up axes of the ALIP planes in the world frame.

    Args:
        gravity_dir: Direction of gravity (any length > 0), world frame.
        forward_dir: Heading direction; only its part perpendicular to gravity is used.

    Returns:
        ``(forward, left, up)`` unit 3-vectors, a right-handed orthonormal triad.

    Raises:
        ConfigError: A direction is zero or not finite, or forward is parallel to gravity.
    """
    up = -_unit("gravity_dir", gravity_dir)
    forward = np.asarray(forward_dir, dtype=float)
    forward = forward - forward.dot(up) * up
    forward = _unit("forward_dir (its part perpendicular to gravity)", forward)
    return forward, np.cross(up, forward), up


def reduced_state(
    model: pin.Model,
    data: pin.Data,
    q: ArrayLike,
    v: ArrayLike,
    contact_point_world: ArrayLike,
    gravity_dir: ArrayLike = (0.0, 0.0, -1.0),
    forward_dir: ArrayLike = (1.0, 0.0, 0.0),
    lateral_point_world: ArrayLike | None = None,
) -> ReducedState:
    """ALIP coordinates of a full-order state about a stance contact point.

    Args:
        model: Pinocchio model (with its free-flyer, if any).
        data: Its data (overwritten: CoM and centroidal quantities are recomputed).
        q: Configuration, shape (model.nq,).
        v: Generalized velocity, shape (model.nv,) (Pinocchio's convention: free-flyer
            velocity in the base frame).
        contact_point_world: Stance contact point p in the world frame [m], shape (3,).
        gravity_dir: Direction of gravity in the world frame (default −z; tilt it to describe
            an incline in a frame attached to the slope).
        forward_dir: Heading direction defining the sagittal plane (world frame).
        lateral_point_world: The lateral plane's point [m], shape (3,) (default: the
            contact point; :attr:`ReducedState.angular_momentum_about_contact_world` stays
            about the contact point).

    Returns:
        The reduced state; θ, L, r, ṙ per plane as in the module docstring.
    """
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    if q.shape != (model.nq,):
        raise ConfigError("q.shape", q.shape, f"({model.nq},) for this model")
    if v.shape != (model.nv,):
        raise ConfigError("v.shape", v.shape, f"({model.nv},) for this model")
    p = np.asarray(contact_point_world, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ConfigError("contact_point_world", contact_point_world, "a finite 3-vector [m]")
    p_lateral = p if lateral_point_world is None else np.asarray(lateral_point_world, float)
    if p_lateral.shape != (3,) or not np.all(np.isfinite(p_lateral)):
        raise ConfigError("lateral_point_world", lateral_point_world, "a finite 3-vector [m]")
    forward, left, up = plane_axes(gravity_dir, forward_dir)

    momentum = pin.computeCentroidalMomentum(model, data, q, v)  # about the CoM, world axes
    com = np.array(data.com[0])
    mass = float(data.mass[0])
    com_velocity = np.array(momentum.linear) / mass
    rho = com - p
    L_contact = np.array(momentum.angular) + np.cross(rho, mass * com_velocity)
    rho_lat = com - p_lateral
    L_lat = np.array(momentum.angular) + np.cross(rho_lat, mass * com_velocity)

    sagittal = _plane_state(rho, com_velocity, L_contact, horizontal=forward, up=up, normal=left)
    lateral = _plane_state(rho_lat, com_velocity, L_lat, horizontal=left, up=up, normal=-forward)
    return ReducedState(
        sagittal=sagittal,
        lateral=lateral,
        mass_kg=mass,
        com_position_world_m=com,
        com_velocity_world_mps=com_velocity,
        angular_momentum_about_contact_world=L_contact,
        forward_axis=forward,
        lateral_axis=left,
        up_axis=up,
    )


def _plane_state(rho, velocity, L_contact, *, horizontal, up, normal) -> PlaneState:
    """θ, L, r, ṙ in the plane (horizontal, up) with the given normal = up × horizontal."""
    rho_h, rho_z = float(rho @ horizontal), float(rho @ up)
    v_h, v_z = float(velocity @ horizontal), float(velocity @ up)
    r = float(np.hypot(rho_h, rho_z))
    rdot = (rho_h * v_h + rho_z * v_z) / r if r > 0.0 else 0.0
    return PlaneState(
        theta_rad=float(np.arctan2(rho_h, rho_z)),
        L=float(L_contact @ normal),
        r_m=r,
        rdot_mps=rdot,
    )


def _unit(field: str, vector: ArrayLike) -> NDArray[np.float64]:
    """Normalise a 3-vector, or raise :class:`ConfigError` if it is zero or not finite."""
    array = np.asarray(vector, dtype=float)
    norm = float(np.linalg.norm(array)) if array.shape == (3,) else 0.0
    if not (np.isfinite(norm) and norm > 1e-12):
        raise ConfigError(field, vector, "a finite, non-zero 3-vector")
    return array / norm


class WorldPlanes(NamedTuple):
    """θ, L, r in the sagittal and lateral planes of world x (forward) and z (up) (a named
    tuple: the controller builds one every tick).

    Attributes:
        theta_sagittal_rad, L_sagittal, r_sagittal_m: Sagittal plane (normal +y).
        theta_lateral_rad, L_lateral, r_lateral_m: Lateral plane (normal −x).
        com_velocity_mps: CoM velocity relative to the contact point (3,) [m/s].
    """

    theta_sagittal_rad: float
    L_sagittal: float
    r_sagittal_m: float
    theta_lateral_rad: float
    L_lateral: float
    r_lateral_m: float
    com_velocity_mps: NDArray[np.float64]


def world_planes(
    mass_kg: float,
    com_world_m: NDArray[np.float64],
    com_velocity_world_mps: NDArray[np.float64],
    angular_momentum_about_com: NDArray[np.float64],
    contact_point_world_m: NDArray[np.float64],
    contact_velocity_world_mps: NDArray[np.float64],
    lateral_point_world_m: NDArray[np.float64] | None = None,
) -> WorldPlanes:
    """:func:`reduced_state`'s θ, L, r for gravity along −z and forward along world x, from
    the CoM and the angular momentum about it, without input checks (the runtime
    controller's 2 kHz tick).

    The CoM velocity is taken relative to the contact point's (a belt's on a treadmill), so L
    is the momentum about a point moving with the surface. With a contact at rest it equals
    :func:`reduced_state` (tested), ``lateral_point_world_m`` its ``lateral_point_world``.
    """
    m = mass_kg
    vc = com_velocity_world_mps - contact_velocity_world_mps
    rho = com_world_m - contact_point_world_m
    k = angular_momentum_about_com
    lat = rho if lateral_point_world_m is None else com_world_m - lateral_point_world_m
    # L about the point = k_G + rho × m v_c
    Lx = k[0] + m * (lat[1] * vc[2] - lat[2] * vc[1])
    Ly = k[1] + m * (rho[2] * vc[0] - rho[0] * vc[2])
    return WorldPlanes(
        math.atan2(rho[0], rho[2]),
        Ly,
        math.hypot(rho[0], rho[2]),
        math.atan2(lat[1], lat[2]),
        -Lx,
        math.hypot(lat[1], lat[2]),
        vc,
    )
