"""Full-order gaits against the ALIP: angular momentum and CoM angle along each domain.

The paper (robust-walking-paper, "Nominal Periodic Orbit", Fig. 2) compares the angular
momentum about the stance pivots and the CoM angle of the optimized full-order gaits with the
variable-height ALIP. :func:`compare_gait` does the same for a
:class:`~gaitlib.library.GaitRecord`: per domain and plane, the full-order (θ_c, L) of
:func:`~gaitlib.alip.gait_samples.domain_samples`, and the ALIP integrated from the domain's
first sample with the gait's own r_c(t) (:class:`~gaitlib.alip.gait_samples.SampledHeight`)
and ankle moment u(t) (which torque that is: :class:`~gaitlib.alip.gait_samples.TorqueSource`).
The impact map is checked in :mod:`gaitlib.alip.impact_check`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gaitlib.alip.gait_samples import (
    PLANES,
    SampledHeight,
    TorqueSource,
    domain_samples,
)
from gaitlib.alip.integration import Integrator, integrate
from gaitlib.alip.nominal import Plane
from gaitlib.errors import ConfigError


@dataclass(frozen=True, eq=False)
class PlaneComparison:
    """Full order against ALIP in one plane of one domain, at the domain's samples.

    Attributes:
        plane: The plane.
        t_s: Sample times since the start of the gait [s].
        theta_full_rad, L_full: Full-order CoM angle [rad] and angular momentum [kg·m²/s].
        theta_alip_rad, L_alip: The ALIP integrated from the first sample [rad, kg·m²/s].
        u_nm: The ankle moment fed to the ALIP [N·m].
        r_m: The full-order pendulum length [m].
    """

    plane: Plane
    t_s: NDArray[np.float64]
    theta_full_rad: NDArray[np.float64]
    L_full: NDArray[np.float64]
    theta_alip_rad: NDArray[np.float64]
    L_alip: NDArray[np.float64]
    u_nm: NDArray[np.float64]
    r_m: NDArray[np.float64]

    @property
    def rms_theta_rad(self) -> float:
        """RMS of θ_ALIP − θ_full over the samples [rad]."""
        return _rms(self.theta_alip_rad - self.theta_full_rad)

    @property
    def rms_L(self) -> float:
        """RMS of L_ALIP − L_full over the samples [kg·m²/s]."""
        return _rms(self.L_alip - self.L_full)


@dataclass(frozen=True, eq=False)
class DomainComparison:
    """Both planes of one domain (``index`` in the gait, ``stance`` ``"left"``/``"right"``)."""

    index: int
    stance: str
    sagittal: PlaneComparison
    lateral: PlaneComparison

    def plane(self, plane: Plane) -> PlaneComparison:
        """The comparison in ``plane``."""
        return self.sagittal if plane is Plane.SAGITTAL else self.lateral


@dataclass(frozen=True, eq=False)
class GaitComparison:
    """Full order against ALIP for a whole gait.

    Attributes:
        gait_id: The gait.
        incline_deg: Its incline [deg].
        speed_mps: Its speed [m/s].
        torque_source: Where u came from.
        domains: Per domain, in time order.
    """

    gait_id: str
    incline_deg: float
    speed_mps: float
    torque_source: TorqueSource
    domains: tuple[DomainComparison, ...]

    def rms(self, plane: Plane) -> tuple[float, float]:
        """``(RMS θ error [rad], RMS L error [kg·m²/s])`` over every sample of every domain."""
        parts = [d.plane(plane) for d in self.domains]
        theta = np.concatenate([p.theta_alip_rad - p.theta_full_rad for p in parts])
        L = np.concatenate([p.L_alip - p.L_full for p in parts])
        return _rms(theta), _rms(L)

    def L_range(self, plane: Plane) -> float:
        """Peak-to-peak full-order L over the gait [kg·m²/s] (to scale the RMS error)."""
        return float(np.ptp(np.concatenate([d.plane(plane).L_full for d in self.domains])))


def _rms(values: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def compare_gait(
    gait,
    robot,
    *,
    torque_source: TorqueSource = TorqueSource.GROUND_MOMENT,
    dt_s: float = 5e-4,
    method: Integrator = Integrator.RK4,
    recompute: bool = False,
) -> GaitComparison:
    """Integrate the ALIP along every domain of ``gait`` and compare with the full order.

    Args:
        gait: A :class:`~gaitlib.library.GaitRecord`.
        robot: The design model it was generated with.
        torque_source: The ankle moment fed to the ALIP (default: the ground moment).
        dt_s: Integration step [s].
        method: Integrator (RK4 by default, so that the comparison measures the model).
        recompute: Recompute the full-order quantities instead of reading the extras.
    """
    if not isinstance(torque_source, TorqueSource):
        raise ConfigError("torque_source", torque_source, "a TorqueSource member")
    domains = []
    for index, domain in enumerate(gait.domains):
        samples = domain_samples(robot, domain, recompute=recompute)
        t_rel = samples.t_s - samples.t_s[0]
        T = float(t_rel[-1])
        per_plane = {}
        for plane in PLANES:
            u = samples.ankle_moment(plane, torque_source)
            height = SampledHeight(
                t_rel / T, samples.r_m[plane], samples.rdot_mps[plane], step_duration_s=T
            )
            theta, L = samples.theta_rad[plane], samples.L[plane]
            trajectory = integrate(
                float(theta[0]),
                float(L[0]),
                0.0,
                T,
                height=height,
                mass_kg=samples.mass_kg,
                dt_s=dt_s,
                method=method,
                torque_nm=lambda t, t_rel=t_rel, u=u: np.interp(t, t_rel, u),
            )
            per_plane[plane] = PlaneComparison(
                plane=plane,
                t_s=samples.t_s,
                theta_full_rad=theta,
                L_full=L,
                theta_alip_rad=np.interp(t_rel, trajectory.t_s, trajectory.theta_rad),
                L_alip=np.interp(t_rel, trajectory.t_s, trajectory.L),
                u_nm=u,
                r_m=samples.r_m[plane],
            )
        domains.append(
            DomainComparison(
                index=index,
                stance=domain.stance.value,
                sagittal=per_plane[Plane.SAGITTAL],
                lateral=per_plane[Plane.LATERAL],
            )
        )
    return GaitComparison(
        gait_id=gait.gait_id,
        incline_deg=float(gait.incline_deg),
        speed_mps=float(gait.speed_mps),
        torque_source=torque_source,
        domains=tuple(domains),
    )


def format_rms_table(comparisons: Sequence[GaitComparison]) -> str:
    """A Markdown table of the RMS errors per gait and plane (θ in mrad, L in kg·m²/s)."""
    lines = [
        "| gait | u from | sagittal θ [mrad] | sagittal L [kg·m²/s] (range) "
        "| lateral θ [mrad] | lateral L [kg·m²/s] (range) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c in comparisons:
        cells = [c.gait_id, c.torque_source.value]
        for plane in PLANES:
            theta, L = c.rms(plane)
            cells += [f"{1e3 * theta:.2f}", f"{L:.3f} ({c.L_range(plane):.1f})"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
