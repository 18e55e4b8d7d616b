"""Full-order gaits against the ALIP: angular momentum, CoM angle and the impact map.

The paper (robust-walking-paper, "Nominal Periodic Orbit", Fig. 2) compares the angular
momentum about the stance contact and the CoM angle of the optimized full-order gaits with the
variable-height ALIP. :func:`compare_gait` does the same for a :class:`~gaitlib.library.GaitRecord`:
per domain and plane, the full-order (θ_c, L) from the stored ``alip/*`` extras (or recomputed
with :func:`~gaitlib.alip.reduced_state`), and the ALIP integrated from the domain's first
sample with the gait's own r_c(t) (cubic Hermite through the stored r_c and ṙ_c) and ankle
moment u(t).

**Which torque is the ALIP input.** The ALIP's ``u`` is the external moment about the contact
point along the plane normal (:mod:`gaitlib.alip.dynamics`). For the full-order robot that is
the ground moment about the contact-frame origin, ``R_contact · wrench[3:6]`` projected on the
normal (:attr:`TorqueSource.GROUND_MOMENT`, the default), for which ``dL/dt = m g r sin θ + u``
holds exactly. The stance toe-motor torque (``tau`` column ``"<stance>-foot"``,
:attr:`TorqueSource.TOE_MOTOR`) is *not* that moment: the moment of the ground force about the
toe axis adds ``((p − j) × F)·a`` (p contact point, j toe joint, a its axis), and the optimized
gaits minimise the toe torque while the centre of pressure sits a few cm from the contact
frame origin. Using it drops most of u; it is kept for comparison.

:func:`impact_checks` confronts the paper's impact map, applied to the pre-impact reduced state
with the stance→swing vector P from kinematics, with the angular momentum about the new
contact computed from the full-order post-impact state. :func:`nominal_steps` builds the
:class:`~gaitlib.alip.NominalStep` of a real gait's domain for the foot-placement law and the MPC.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.height import HeightProfile, check_positive
from gaitlib.alip.impact import impact_map
from gaitlib.alip.integration import Integrator, integrate
from gaitlib.alip.nominal import NominalStep, Plane
from gaitlib.alip.reduced_state import plane_axes, reduced_state
from gaitlib.errors import ConfigError, GaitlibError

__all__ = [
    "LIBRARY_CANDIDATES",
    "DomainComparison",
    "DomainSamples",
    "GaitComparison",
    "ImpactCheck",
    "LibraryNotFoundError",
    "PlaneComparison",
    "SampledHeight",
    "TorqueSource",
    "compare_gait",
    "domain_samples",
    "find_library",
    "format_impact_table",
    "format_rms_table",
    "impact_checks",
    "nominal_steps",
]

LIBRARY_CANDIDATES: tuple[str, ...] = ("library/paper.h5",)
"""Library files the notebooks and tests use, in order of preference (relative to the repo)."""

_PLANES = (Plane.SAGITTAL, Plane.LATERAL)


class LibraryNotFoundError(GaitlibError, FileNotFoundError):
    """None of the candidate gait-library files exists.

    Attributes:
        tried: The paths that were looked for.
    """

    def __init__(self, tried: Sequence[Path]) -> None:
        self.tried = tuple(tried)
        names = ", ".join(str(p) for p in self.tried)
        super().__init__(
            f"no gait library found (looked for {names}): generate one with `gaitlib generate` "
            "or pass the path explicitly"
        )


def find_library(
    preferred: Path | str | None = None,
    *,
    root: Path | str | None = None,
    candidates: Sequence[str] = LIBRARY_CANDIDATES,
) -> Path:
    """The gait-library file to use: ``preferred`` if it exists, else the first candidate.

    Args:
        preferred: A path to try first (relative to the working directory), e.g. the
            notebooks' ``LIBRARY`` variable.
        root: Directory the candidates are relative to (default: the repository that holds
            this package, two levels above ``gaitlib/alip``).
        candidates: Relative paths in order of preference (default ``library/paper.h5``, the
            shipped library).

    Raises:
        LibraryNotFoundError: None of them exists.
    """
    base = Path(root) if root is not None else Path(__file__).resolve().parents[2]
    tried = [] if preferred is None else [Path(preferred)]
    tried += [base / name for name in candidates]
    for path in tried:
        if path.is_file():
            return path
    raise LibraryNotFoundError(tried)


class TorqueSource(enum.Enum):
    """Where the ALIP's ankle moment u comes from (see the module docstring)."""

    GROUND_MOMENT = "ground_moment"
    """Ground moment about the contact point along the plane normal (the physical u)."""
    TOE_MOTOR = "toe_motor"
    """Minus the stance toe-motor torque times (toe axis · normal): ignores the force's lever."""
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
        contact_point_world_m: Stance contact-frame origin, shape (N, 3) [m].
        ground_moment_world_nm: Ground moment on the foot about that point, world axes,
            shape (N, 3) [N·m].
        toe_torque_nm: Stance toe-motor torque (``tau`` column ``"<stance>-foot"``) [N·m].
        toe_axis_world: Unit toe-joint axis in the world, shape (N, 3).
        theta_rad, L, r_m, rdot_mps: Per plane (keys :class:`Plane`), shape (N,) each.
        mass_kg: Total mass [kg].
    """

    t_s: NDArray[np.float64]
    contact_point_world_m: NDArray[np.float64]
    ground_moment_world_nm: NDArray[np.float64]
    toe_torque_nm: NDArray[np.float64]
    toe_axis_world: NDArray[np.float64]
    theta_rad: dict[Plane, NDArray[np.float64]]
    L: dict[Plane, NDArray[np.float64]]
    r_m: dict[Plane, NDArray[np.float64]]
    rdot_mps: dict[Plane, NDArray[np.float64]]
    mass_kg: float

    def ankle_moment(self, plane: Plane, source: TorqueSource) -> NDArray[np.float64]:
        """The ALIP input u at the samples for ``plane`` [N·m] (see :class:`TorqueSource`)."""
        normal = _plane_normal(plane)
        if source is TorqueSource.GROUND_MOMENT:
            return self.ground_moment_world_nm @ normal
        if source is TorqueSource.TOE_MOTOR:
            return -self.toe_torque_nm * (self.toe_axis_world @ normal)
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
    contact = model.getFrameId(domain.contact_frame)
    actuator = robot.actuator_names.index(f"{stance}-foot")
    toe_joint = model.getJointId(f"{stance}-foot")
    toe_v = model.joints[toe_joint].idx_v
    points, moments, axes = [], [], []
    states = {plane: [] for plane in _PLANES}
    for qk, vk, wrench in zip(domain.q, domain.v, domain.wrench, strict=True):
        pin.forwardKinematics(model, data, qk)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, qk)
        placement = data.oMf[contact]
        points.append(placement.translation.copy())
        moments.append(placement.rotation @ wrench[3:6])
        jacobian = pin.getJointJacobian(model, data, toe_joint, pin.ReferenceFrame.WORLD)
        axis = jacobian[3:6, toe_v]
        axes.append(axis / np.linalg.norm(axis))
        if recompute or "alip/L_sagittal" not in domain.extras:
            rs = reduced_state(model, data, qk, vk, points[-1])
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
            for plane in _PLANES
        }
    return DomainSamples(
        t_s=np.asarray(domain.t, dtype=float),
        contact_point_world_m=np.array(points),
        ground_moment_world_nm=np.array(moments),
        toe_torque_nm=np.asarray(domain.tau, dtype=float)[:, actuator],
        toe_axis_world=np.array(axes),
        mass_kg=float(robot.total_mass),
        **quantities,
    )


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
        for plane in _PLANES:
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
        for plane in _PLANES:
            theta, L = c.rms(plane)
            cells += [f"{1e3 * theta:.2f}", f"{L:.3f} ({c.L_range(plane):.1f})"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


@dataclass(frozen=True)
class ImpactCheck:
    """The ALIP impact map against the full-order impact at one touchdown, in one plane.

    Attributes:
        gait_id: The gait.
        from_domain, to_domain: Domain indices before and after the impact (the last domain
            is followed by the first, the gait being periodic).
        plane: The plane.
        step_vector_m: P = p_A − p_B in the plane, (P_h, P_z) [m], from kinematics.
        theta_minus_rad, L_minus: Pre-impact full-order state about the old contact B.
        L_plus_full: Full-order L about the new contact A just after the impact [kg·m²/s].
        L_plus_map: The paper's impact map (with this package's sign) applied to the
            pre-impact reduced state (θ⁻, L⁻, r⁻, ṙ⁻) [kg·m²/s].
        L_minus_about_A: Full-order L about A just before the impact (exact transfer with the
            full-order CoM velocity) [kg·m²/s]; ``L_plus_full − L_minus_about_A`` is the
            impulsive moment about A, the part the map's conservation premise misses.
        theta_plus_full_rad, theta_plus_map_rad: CoM angle about A after the impact.
    """

    gait_id: str
    from_domain: int
    to_domain: int
    plane: Plane
    step_vector_m: tuple[float, float]
    theta_minus_rad: float
    L_minus: float
    L_plus_full: float
    L_plus_map: float
    L_minus_about_A: float
    theta_plus_full_rad: float
    theta_plus_map_rad: float

    @property
    def L_error(self) -> float:
        """Map minus full order, L⁺ [kg·m²/s]."""
        return self.L_plus_map - self.L_plus_full

    @property
    def L_jump(self) -> float:
        """Full-order L⁺ − L⁻ about the respective contacts [kg·m²/s] (what the map models)."""
        return self.L_plus_full - self.L_minus


def impact_checks(gait, robot) -> list[ImpactCheck]:
    """The impact map against the full-order impacts of a periodic gait, both planes.

    At the end of domain k the configuration q⁻ is shared by both sides of the impact; the
    new contact A is the next domain's contact frame at q⁻, the old one B this domain's. The
    post-impact velocity is the next domain's first sample (the first domain's for the last,
    by periodicity: velocities are invariant under the gait's translation).
    """
    model = robot.pinocchio
    data = model.createData()
    forward, left, up = plane_axes()
    checks = []
    n = len(gait.domains)
    for k, before in enumerate(gait.domains):
        after = gait.domains[(k + 1) % n]
        q_minus, v_minus, v_plus = before.q[-1], before.v[-1], after.v[0]
        pin.framesForwardKinematics(model, data, q_minus)
        p_B = data.oMf[model.getFrameId(before.contact_frame)].translation.copy()
        p_A = data.oMf[model.getFrameId(after.contact_frame)].translation.copy()
        pre = reduced_state(model, data, q_minus, v_minus, p_B)
        pre_A = reduced_state(model, data, q_minus, v_minus, p_A)
        post = reduced_state(model, data, q_minus, v_plus, p_A)
        for plane, horizontal in ((Plane.SAGITTAL, forward), (Plane.LATERAL, left)):
            name = plane.value
            P = (float((p_A - p_B) @ horizontal), float((p_A - p_B) @ up))
            state = getattr(pre, name)
            mapped = impact_map(state.theta_rad, state.L, state.r_m, state.rdot_mps, P, pre.mass_kg)
            checks.append(
                ImpactCheck(
                    gait_id=gait.gait_id,
                    from_domain=k,
                    to_domain=(k + 1) % n,
                    plane=plane,
                    step_vector_m=P,
                    theta_minus_rad=state.theta_rad,
                    L_minus=state.L,
                    L_plus_full=getattr(post, name).L,
                    L_plus_map=float(mapped.L),
                    L_minus_about_A=getattr(pre_A, name).L,
                    theta_plus_full_rad=getattr(post, name).theta_rad,
                    theta_plus_map_rad=float(mapped.theta_rad),
                )
            )
    return checks


def format_impact_table(checks: Sequence[ImpactCheck]) -> str:
    """A Markdown table of :func:`impact_checks` results."""
    lines = [
        "| gait | impact | plane | P_h, P_z [m] | L⁻ | L⁺ full | L⁺ map | map − full "
        "| impulsive moment about A | θ⁺ map − full [mrad] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c in checks:
        lines.append(
            f"| {c.gait_id} | {c.from_domain}→{c.to_domain} | {c.plane.value} "
            f"| {c.step_vector_m[0]:+.3f}, {c.step_vector_m[1]:+.3f} | {c.L_minus:+.2f} "
            f"| {c.L_plus_full:+.2f} | {c.L_plus_map:+.2f} | {c.L_error:+.2f} "
            f"| {c.L_plus_full - c.L_minus_about_A:+.2f} "
            f"| {1e3 * (c.theta_plus_map_rad - c.theta_plus_full_rad):+.2f} |"
        )
    return "\n".join(lines)


def nominal_steps(
    gait, robot, domain_index: int = 0, *, torque_source: TorqueSource = TorqueSource.GROUND_MOMENT
) -> tuple[NominalStep, NominalStep]:
    """Sagittal and lateral :class:`NominalStep` of one domain of a real gait.

    θ*, L*, r*, ṙ* are the domain's full-order values (the ``alip/*`` extras), u* the ground
    moment about the contact (sagittal; zero laterally, as the lateral ALIP assumes), and the
    step vector the kinematic stance→swing vector at the end of the domain.
    """
    domain = gait.domains[domain_index]
    following = gait.domains[(domain_index + 1) % len(gait.domains)]
    samples = domain_samples(robot, domain)
    model = robot.pinocchio
    data = model.createData()
    pin.framesForwardKinematics(model, data, domain.q[-1])
    p_B = data.oMf[model.getFrameId(domain.contact_frame)].translation
    p_A = data.oMf[model.getFrameId(following.contact_frame)].translation
    forward, left, up = plane_axes()
    t_rel = samples.t_s - samples.t_s[0]
    T = float(t_rel[-1])
    steps = []
    for plane, horizontal in ((Plane.SAGITTAL, forward), (Plane.LATERAL, left)):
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
            )
        )
    return steps[0], steps[1]
