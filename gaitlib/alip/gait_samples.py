"""A stored gait domain in ALIP coordinates: (θ_c, L, r_c, ṙ_c) per plane, ankle moment u.

:func:`domain_samples` reads them from a :class:`~gaitlib.library.DomainRecord` (its ``alip/*``
extras, or recomputed with :func:`~gaitlib.alip.reduced_state`); :class:`SampledHeight` is the
gait's own r_c(s) (cubic Hermite through the stored r_c and ṙ_c); :func:`nominal_steps` builds
the :class:`~gaitlib.alip.NominalStep` of a real gait's domain for the foot-placement law and
the MPC.

**Which torque is the ALIP input.** The ALIP's ``u`` is the external moment about the pivot
along the plane normal (:mod:`gaitlib.alip.dynamics`). The pivot is the point of the stance toe
axis nearest the sole midpoint (:mod:`gaitlib.model.pivot`), and for the full-order robot u is
the ground moment about it, the contact wrench moved from the contact-frame origin
(:attr:`TorqueSource.GROUND_MOMENT`, the default), for which ``dL/dt = m g r sin θ + u`` holds
exactly. Along the toe axis that moment is ``−τ_toe + τ_foot``: the toe-motor torque less what
the foot's and the toe rotor's inertia and the foot's weight take
(:attr:`DomainSamples.toe_inertia_nm`, from Pinocchio's RNEA without the ground). Projected on
the plane normal (:attr:`TorqueSource.TOE_MOTOR`) it misses only the share of the other moment
components when the axis is not exactly along the normal (the stance foot rolls by ~3°, so the
contact's yaw moment adds up to ≈ 1 N·m: ``docs/decisions/0301-alip-pivot.md``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.height import HeightProfile, check_positive
from gaitlib.alip.nominal import NominalStep, Plane
from gaitlib.alip.reduced_state import plane_axes, reduced_state
from gaitlib.errors import ConfigError
from gaitlib.model.pivot import alip_pivot

PLANES = (Plane.SAGITTAL, Plane.LATERAL)


class TorqueSource(enum.Enum):
    """Where the ALIP's ankle moment u comes from (see the module docstring)."""

    GROUND_MOMENT = "ground_moment"
    """Ground moment about the pivot along the plane normal (the physical u)."""
    TOE_MOTOR = "toe_motor"
    """(τ_foot − τ_toe) (toe axis · normal): the moment the toe motor sets about its axis."""
    ZERO = "zero"
    """No ankle moment."""


class SampledHeight(HeightProfile):
    """Pendulum length by cubic Hermite interpolation of samples of r_c and ṙ_c.

    Args:
        s: Sample phases, strictly increasing from 0 to 1.
        r_m: r_c at the samples [m].
        rdot_mps: ṙ_c at the samples [m/s].
        step_duration_s: Step duration T [s] (dr/ds = ṙ T).
    """

    def __init__(
        self, s: ArrayLike, r_m: ArrayLike, rdot_mps: ArrayLike, step_duration_s: float
    ) -> None:
        self.step_duration_s = check_positive("step_duration_s", step_duration_s)
        self._s = np.asarray(s, dtype=float)
        self._r = np.asarray(r_m, dtype=float)
        self._m = np.asarray(rdot_mps, dtype=float) * self.step_duration_s
        if self._s.ndim != 1 or self._s.size < 2 or np.any(np.diff(self._s) <= 0.0):
            raise ConfigError("s", self._s.shape, "(n >= 2,) strictly increasing phases")
        if self._r.shape != self._s.shape or self._m.shape != self._s.shape:
            raise ConfigError("r_m.shape", self._r.shape, f"{self._s.shape} to match s")

    def _pieces(self, s: ArrayLike):
        phase = np.clip(np.asarray(s, dtype=float), self._s[0], self._s[-1])
        i = np.clip(np.searchsorted(self._s, phase, side="right") - 1, 0, self._s.size - 2)
        h = self._s[i + 1] - self._s[i]
        return phase, i, h, (phase - self._s[i]) / h

    def r(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """r_c(s) [m]."""
        _, i, h, x = self._pieces(s)
        value = (
            (2 * x**3 - 3 * x**2 + 1) * self._r[i]
            + (x**3 - 2 * x**2 + x) * h * self._m[i]
            + (-2 * x**3 + 3 * x**2) * self._r[i + 1]
            + (x**3 - x**2) * h * self._m[i + 1]
        )
        return float(value) if np.ndim(s) == 0 else value

    def dr_ds(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """dr_c/ds [m per unit phase]."""
        _, i, h, x = self._pieces(s)
        value = (
            (6 * x**2 - 6 * x) / h * self._r[i]
            + (3 * x**2 - 4 * x + 1) * self._m[i]
            + (-6 * x**2 + 6 * x) / h * self._r[i + 1]
            + (3 * x**2 - 2 * x) * self._m[i + 1]
        )
        return float(value) if np.ndim(s) == 0 else value


@dataclass(frozen=True, eq=False)
class DomainSamples:
    """Full-order quantities of one domain at its samples, in ALIP coordinates.

    Attributes:
        t_s: Sample times since the start of the gait [s].
        contact_point_world_m: Stance contact-frame origin (the sole midpoint), (N, 3) [m].
        pivot_world_m: The ALIP pivot (:mod:`gaitlib.model.pivot`), (N, 3) [m].
        ground_force_world_n: Ground force on the stance foot, world axes, (N, 3) [N].
        ground_moment_world_nm: Ground moment on the foot about the pivot, world axes,
            shape (N, 3) [N·m] (the lateral u is about the sole midpoint:
            :meth:`ground_moment_about`).
        toe_torque_nm: Stance toe-motor torque (``tau`` column ``"<stance>-foot"``) [N·m].
        toe_inertia_nm: The toe torque the foot's and the rotor's inertia and the foot's
            weight take (RNEA without the ground, toe coordinate), (N,) [N·m].
        toe_axis_world: Unit toe-joint axis in the world, shape (N, 3).
        theta_rad, L, r_m, rdot_mps: Per plane (keys :class:`Plane`), shape (N,) each.
        mass_kg: Total mass [kg].
    """

    t_s: NDArray[np.float64]
    contact_point_world_m: NDArray[np.float64]
    pivot_world_m: NDArray[np.float64]
    ground_force_world_n: NDArray[np.float64]
    ground_moment_world_nm: NDArray[np.float64]
    toe_torque_nm: NDArray[np.float64]
    toe_inertia_nm: NDArray[np.float64]
    toe_axis_world: NDArray[np.float64]
    theta_rad: dict[Plane, NDArray[np.float64]]
    L: dict[Plane, NDArray[np.float64]]
    r_m: dict[Plane, NDArray[np.float64]]
    rdot_mps: dict[Plane, NDArray[np.float64]]
    mass_kg: float

    def ground_moment_about(self, point_world_m) -> NDArray[np.float64]:
        """Ground moment on the foot about other points (N, 3) or (3,) [m], world axes [N·m]."""
        lever = self.pivot_world_m - np.asarray(point_world_m, dtype=float)
        return self.ground_moment_world_nm + np.cross(lever, self.ground_force_world_n)

    def ankle_moment(self, plane: Plane, source: TorqueSource) -> NDArray[np.float64]:
        """The ALIP input u at the samples for ``plane`` [N·m] (see :class:`TorqueSource`)."""
        normal = _plane_normal(plane)
        if source is TorqueSource.GROUND_MOMENT and plane is Plane.LATERAL:
            return self.ground_moment_about(self.contact_point_world_m) @ normal
        if source is TorqueSource.GROUND_MOMENT:
            return self.ground_moment_world_nm @ normal
        if source is TorqueSource.TOE_MOTOR:
            return (self.toe_inertia_nm - self.toe_torque_nm) * (self.toe_axis_world @ normal)
        if source is TorqueSource.ZERO:
            return np.zeros_like(self.t_s)
        raise ConfigError("source", source, "a TorqueSource member")


def _plane_normal(plane: Plane) -> NDArray[np.float64]:
    forward, left, _ = plane_axes()
    return left if plane is Plane.SAGITTAL else -forward


def domain_samples(robot, domain, *, recompute: bool = False) -> DomainSamples:
    """Full-order ALIP quantities of a :class:`~gaitlib.library.DomainRecord`.

    Args:
        robot: The design model (:func:`gaitlib.model.cassie.load_cassie`).
        domain: The domain; its ``q``, ``v`` are in the Pinocchio layout.
        recompute: Recompute θ, L, r, ṙ with :func:`reduced_state` even if the domain has the
            ``alip/*`` extras (gravity −z, heading +x, as :mod:`gaitlib.generation.records`).
    """
    model = robot.pinocchio
    data = model.createData()
    stance = domain.stance.value
    pivot = alip_pivot(robot, domain.contact_frame)
    contact = model.getFrameId(domain.contact_frame)
    actuator = robot.actuator_names.index(f"{stance}-foot")
    toe_joint = model.getJointId(f"{stance}-foot")
    toe_v = model.joints[toe_joint].idx_v
    points, pivots, forces, moments, axes, inertia = [], [], [], [], [], []
    states = {plane: [] for plane in PLANES}
    for qk, vk, ak, wrench in zip(domain.q, domain.v, domain.a, domain.wrench, strict=True):
        inertia.append(float(pin.rnea(model, data, qk, vk, ak)[toe_v]))
        pin.forwardKinematics(model, data, qk)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, qk)
        placement = data.oMf[contact]
        points.append(placement.translation.copy())
        pivots.append(pivot.world(placement.translation, placement.rotation))
        force = placement.rotation @ wrench[0:3]
        forces.append(force)
        moments.append(placement.rotation @ wrench[3:6] + np.cross(points[-1] - pivots[-1], force))
        jacobian = pin.getJointJacobian(model, data, toe_joint, pin.ReferenceFrame.WORLD)
        axis = jacobian[3:6, toe_v]
        axes.append(axis / np.linalg.norm(axis))
        if recompute or "alip/L_sagittal" not in domain.extras:
            rs = reduced_state(model, data, qk, vk, pivots[-1], lateral_point_world=points[-1])
            states[Plane.SAGITTAL].append(rs.sagittal)
            states[Plane.LATERAL].append(rs.lateral)
    quantities: dict[str, dict[Plane, NDArray[np.float64]]] = {}
    for key, attribute, extra in (
        ("theta_rad", "theta_rad", "theta"),
        ("L", "L", "L"),
        ("r_m", "r_m", "r"),
        ("rdot_mps", "rdot_mps", "rdot"),
    ):
        quantities[key] = {
            plane: (
                np.array([getattr(state, attribute) for state in states[plane]])
                if states[plane]
                else np.asarray(domain.extras[f"alip/{extra}_{plane.value}"], dtype=float)
            )
            for plane in PLANES
        }
    return DomainSamples(
        t_s=np.asarray(domain.t, dtype=float),
        contact_point_world_m=np.array(points),
        pivot_world_m=np.array(pivots),
        ground_force_world_n=np.array(forces),
        ground_moment_world_nm=np.array(moments),
        toe_torque_nm=np.asarray(domain.tau, dtype=float)[:, actuator],
        toe_inertia_nm=np.array(inertia),
        toe_axis_world=np.array(axes),
        mass_kg=float(robot.total_mass),
        **quantities,
    )


def nominal_steps(
    gait, robot, domain_index: int = 0, *, torque_source: TorqueSource = TorqueSource.GROUND_MOMENT
) -> tuple[NominalStep, NominalStep]:
    """Sagittal and lateral :class:`NominalStep` of one domain of a real gait.

    θ*, L*, r*, ṙ* are the domain's full-order values (the ``alip/*`` extras), u* the ground
    moment about the pivot (sagittal; zero laterally, as the lateral ALIP assumes), λ* the
    lever between the pivot and the sole midpoint (sagittal), and the
    step vector the kinematic vector from the stance foot's point of the plane to the swing
    foot's at the end of the domain.
    """
    domain = gait.domains[domain_index]
    following = gait.domains[(domain_index + 1) % len(gait.domains)]
    samples = domain_samples(robot, domain)
    model = robot.pinocchio
    data = model.createData()
    pin.framesForwardKinematics(model, data, domain.q[-1])
    B = alip_pivot(robot, domain.contact_frame).points_of(model, data)
    A = alip_pivot(robot, following.contact_frame).points_of(model, data)
    forward, left, up = plane_axes()
    # The moment about the sole midpoint is u + λ* (the MPC bounds both, decision 0301).
    ground = samples.ankle_moment(Plane.SAGITTAL, TorqueSource.GROUND_MOMENT)
    lever = (
        samples.ground_moment_about(samples.contact_point_world_m) @ _plane_normal(Plane.SAGITTAL)
        - ground
    )
    t_rel = samples.t_s - samples.t_s[0]
    T = float(t_rel[-1])
    steps = []
    for k, (plane, horizontal) in enumerate(((Plane.SAGITTAL, forward), (Plane.LATERAL, left))):
        p_A, p_B = A[k], B[k]
        u = (
            samples.ankle_moment(plane, torque_source)
            if plane is Plane.SAGITTAL
            else np.zeros_like(t_rel)
        )
        steps.append(
            NominalStep(
                plane=plane,
                s=t_rel / T,
                theta_rad=samples.theta_rad[plane],
                L=samples.L[plane],
                r_m=samples.r_m[plane],
                rdot_mps=samples.rdot_mps[plane],
                u_nm=u,
                step_duration_s=T,
                mass_kg=samples.mass_kg,
                step_vector_m=(float((p_A - p_B) @ horizontal), float((p_A - p_B) @ up)),
                sole_lever_nm=lever if plane is Plane.SAGITTAL else None,
            )
        )
    return steps[0], steps[1]
