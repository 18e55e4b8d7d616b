"""The paper's ALIP impact map against the full-order impacts of a stored gait.

:func:`impact_checks` applies the impact map to the pre-impact reduced state, with the
stance→swing vector P from kinematics, and confronts it with the angular momentum about the new
contact computed from the full-order post-impact state; :func:`format_impact_table` prints them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import pinocchio as pin

from gaitlib.alip.impact import impact_map
from gaitlib.alip.nominal import Plane
from gaitlib.alip.reduced_state import plane_axes, reduced_state
from gaitlib.model.pivot import alip_pivot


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
    new contact A is the next domain's ALIP point of the plane at q⁻ (:mod:`gaitlib.model.pivot`),
    the old one B this domain's. The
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
        B = alip_pivot(robot, before.contact_frame).points_of(model, data)
        A = alip_pivot(robot, after.contact_frame).points_of(model, data)
        pre = reduced_state(model, data, q_minus, v_minus, B[0], lateral_point_world=B[1])
        pre_A = reduced_state(model, data, q_minus, v_minus, A[0], lateral_point_world=A[1])
        post = reduced_state(model, data, q_minus, v_plus, A[0], lateral_point_world=A[1])
        for k, (plane, horizontal) in enumerate(((Plane.SAGITTAL, forward), (Plane.LATERAL, left))):
            name = plane.value
            P = (float((A[k] - B[k]) @ horizontal), float((A[k] - B[k]) @ up))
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
