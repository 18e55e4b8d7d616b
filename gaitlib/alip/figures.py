"""Figures of the paper reproduced from gaitlib objects (matplotlib, no pyplot state).

Every function returns a :class:`matplotlib.figure.Figure` built without ``pyplot``, so it works
under any backend (Agg included) and leaves no global figure behind; save it with
:func:`save_figure` or display it in a notebook. The notebooks and ``scripts/make_figures.py``
call these same functions. Not imported by :mod:`gaitlib.alip` (matplotlib is loaded only here).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from gaitlib.alip.compare import GaitComparison
from gaitlib.alip.impact_check import ImpactCheck
from gaitlib.alip.nominal import Plane
from gaitlib.alip.responses import ClosedLoopResponse, PlacementSweep
from gaitlib.bezier import evaluate

__all__ = [
    "EXAMPLE_ORDER5_ALPHA",
    "bezier_order5_figure",
    "convex_hull",
    "foot_placement_figure",
    "frost_vs_alip_figure",
    "hold_start_figure",
    "impact_map_figure",
    "mpc_responses_figure",
    "save_figure",
]

EXAMPLE_ORDER5_ALPHA = (0.10, 0.35, -0.15, 0.55, 0.20, 0.40)
"""Control points of the example order-5 curve (an arbitrary output, in its own units)."""

_STANCE_COLOURS = {"right": "tab:blue", "left": "tab:orange"}


def save_figure(figure: Figure, path: Path | str, dpi: int = 110) -> Path:
    """Write ``figure`` as PNG to ``path`` (parent directories are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    return path


def frost_vs_alip_figure(comparison: GaitComparison) -> Figure:
    """Like the paper's Fig. 2: angular momentum and CoM angle, full order vs ALIP.

    Rows: sagittal and lateral plane; columns: L about the stance pivot and θ_c. Solid: the
    optimized full-order gait; dashed: the ALIP integrated from each domain's first sample with
    the gait's r_c(t) and ankle moment.
    """
    figure = Figure(figsize=(10, 6.5), layout="constrained")
    axes = figure.subplots(2, 2, sharex=True)
    for row, plane in enumerate((Plane.SAGITTAL, Plane.LATERAL)):
        rms_theta, rms_L = comparison.rms(plane)
        for domain in comparison.domains:
            part = domain.plane(plane)
            colour = _STANCE_COLOURS.get(domain.stance, "tab:gray")
            label = f"{domain.stance} stance"
            axes[row, 0].plot(
                part.t_s, part.L_full, color=colour, lw=2, label=f"full order, {label}"
            )
            axes[row, 0].plot(part.t_s, part.L_alip, "--", color="k", lw=1.2)
            axes[row, 1].plot(
                part.t_s, np.degrees(part.theta_full_rad), color=colour, lw=2, label=label
            )
            axes[row, 1].plot(part.t_s, np.degrees(part.theta_alip_rad), "--", color="k", lw=1.2)
        axes[row, 0].plot([], [], "--", color="k", label="ALIP prediction")
        axes[row, 0].set_ylabel(f"{plane.value} L [kg·m²/s]")
        axes[row, 1].set_ylabel(f"{plane.value} θ_c [deg]")
        axes[row, 0].set_title(f"{plane.value} angular momentum (RMS error {rms_L:.2f} kg·m²/s)")
        axes[row, 1].set_title(f"{plane.value} CoM angle (RMS error {np.degrees(rms_theta):.2f}°)")
        for ax in axes[row]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="best")
    for ax in axes[1]:
        ax.set_xlabel("time since the start of the gait [s]")
    figure.suptitle(
        f"Optimized full-order gait vs ALIP: {comparison.gait_id} "
        f"(u from {comparison.torque_source.value})"
    )
    return figure


def impact_map_figure(checks: Sequence[ImpactCheck]) -> Figure:
    """L⁺ about the new contact: full-order post-impact state vs the ALIP impact map."""
    figure = Figure(figsize=(10, 4), layout="constrained")
    axes = figure.subplots(1, 2)
    for ax, plane in zip(axes, (Plane.SAGITTAL, Plane.LATERAL), strict=True):
        rows = [c for c in checks if c.plane is plane]
        labels = [_impact_label(c) for c in rows]
        x = np.arange(len(rows))
        ax.bar(x - 0.2, [c.L_plus_full for c in rows], 0.4, label="full order L⁺")
        ax.bar(x + 0.2, [c.L_plus_map for c in rows], 0.4, label="ALIP impact map L⁺")
        ax.set_xticks(x, labels, fontsize=6, rotation=90)
        ax.set_ylabel("L⁺ about the new contact [kg·m²/s]")
        worst = max((abs(c.L_error) for c in rows), default=0.0)
        ax.set_title(f"{plane.value}: largest |map − full| = {worst:.2f} kg·m²/s")
        ax.grid(alpha=0.3, axis="y")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=8)
    figure.suptitle("Impact map vs full-order kinematics at every touchdown")
    return figure


def _impact_label(check: ImpactCheck) -> str:
    gait = check.gait_id.replace("_speed_", "\n")
    return f"{gait}\n{check.from_domain}→{check.to_domain}"


def convex_hull(points: ArrayLike) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise, first vertex not repeated (monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def half(sequence):
        chain = []
        for p in sequence:
            while len(chain) >= 2 and cross(chain[-2], chain[-1], p) <= 0.0:
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def bezier_order5_figure(alpha: ArrayLike = EXAMPLE_ORDER5_ALPHA) -> Figure:
    """Like the paper's Fig. 3: an order-5 Bézier curve, its control points and convex hull.

    The control point α_i is drawn at phase i/5 (the curve is the graph (s, b(s))), so the
    graph lies inside the convex hull of the points (i/5, α_i) and starts at α_0, ends at α_5.
    """
    alpha = np.asarray(alpha, dtype=float)
    degree = alpha.size - 1
    s = np.linspace(0.0, 1.0, 401)
    control = np.column_stack([np.arange(degree + 1) / degree, alpha])
    hull = convex_hull(control)
    figure = Figure(figsize=(7, 4.5), layout="constrained")
    ax = figure.subplots()
    ax.fill(hull[:, 0], hull[:, 1], color="tab:blue", alpha=0.12, label="convex hull")
    ax.plot(control[:, 0], control[:, 1], "o--", color="tab:gray", label="control polygon")
    ax.plot(s, evaluate(alpha, s), color="tab:blue", lw=2.5, label=f"b(s), order {degree}")
    for i, (x, y) in enumerate(control):
        ax.annotate(f"α{i}", (x, y), textcoords="offset points", xytext=(6, 6))
    ax.set_xlabel("phase s [-]")
    ax.set_ylabel("output b(s) [output units]")
    ax.set_title(f"Bézier curve of order {degree}: b(0) = α0, b(1) = α{degree}")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return figure


def hold_start_figure(
    alpha_x: ArrayLike,
    held_x: ArrayLike,
    alpha_z: ArrayLike | None = None,
    *,
    amount: float | None = None,
    samples: tuple[ArrayLike, ArrayLike] | None = None,
    name: str = "swing_foot_x",
    context: str = "",
) -> Figure:
    """Swing-foot sagittal curve before and after :func:`gaitlib.bezier.hold_start`.

    Args:
        alpha_x: Original control points of the swing foot's sagittal position [m].
        held_x: The same after ``hold_start`` [m].
        alpha_z: Control points of the swing foot's height [m]; adds the x–z path panel.
        amount: The ``amount`` used (for the title).
        samples: Optional (s, x) samples of the optimized gait to overlay.
        name: Name of the output (axis labels).
        context: Where the curve comes from (gait, stance), appended to the title.
    """
    alpha_x, held_x = np.asarray(alpha_x, float), np.asarray(held_x, float)
    degree = alpha_x.size - 1
    s = np.linspace(0.0, 1.0, 301)
    phases = np.arange(degree + 1) / degree
    n_panels = 1 if alpha_z is None else 2
    figure = Figure(figsize=(5.5 * n_panels, 4.5), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, n_panels))
    ax = axes[0]
    ax.plot(s, evaluate(alpha_x, s), color="tab:blue", lw=2, label="original curve")
    ax.plot(phases, alpha_x, "o:", color="tab:blue", alpha=0.6, label="original control points")
    ax.plot(s, evaluate(held_x, s), color="tab:red", lw=2, label="after hold_start")
    ax.plot(phases, held_x, "s:", color="tab:red", alpha=0.6, label="moved control points")
    if samples is not None:
        ax.plot(*samples, "k.", ms=5, label="optimized gait samples")
    ax.set_xlabel("phase s [-]")
    ax.set_ylabel(f"{name} [m]")
    ax.set_title(f"{name}: interior control points pulled toward α0")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if alpha_z is not None:
        z = evaluate(np.asarray(alpha_z, float), s)
        path = axes[1]
        path.plot(evaluate(alpha_x, s), z, color="tab:blue", lw=2, label="original path")
        path.plot(evaluate(held_x, s), z, color="tab:red", lw=2, label="after hold_start")
        path.set_xlabel(f"{name} [m]")
        path.set_ylabel("swing_foot_z [m]")
        path.set_title("swing-foot path: rises before it travels")
        path.grid(alpha=0.3)
        path.legend(fontsize=8)
    suffix = "" if amount is None else f" (hold_start, amount = {amount:g})"
    figure.suptitle(
        f"Swing-foot control-point manipulation{suffix}" + (f"\n{context}" if context else "")
    )
    return figure


def foot_placement_figure(sweep: PlacementSweep, title: str = "") -> Figure:
    """Lateral foothold from the lookup table vs the direct procedure, over δL and t_left."""
    figure = Figure(figsize=(11, 4.5), layout="constrained")
    left, right = figure.subplots(1, 2)
    colours = [f"C{i}" for i in range(len(sweep.t_left_s))]
    for i, (t_left, colour) in enumerate(zip(sweep.t_left_s, colours, strict=True)):
        left.plot(
            sweep.L_offsets,
            sweep.y_direct_m[i],
            color=colour,
            lw=2,
            label=f"direct, t_left = {t_left:.2f} s",
        )
        left.plot(sweep.L_offsets, sweep.y_table_m[i], "x", color=colour, ms=7)
        right.plot(
            sweep.L_offsets,
            1e3 * np.abs(sweep.y_table_m[i] - sweep.y_direct_m[i]),
            "o-",
            color=colour,
            label=f"t_left = {t_left:.2f} s",
        )
    left.plot([], [], "kx", label="lookup table")
    left.set_xlabel("perturbation of the lateral L, δL [kg·m²/s]")
    left.set_ylabel("lateral foothold y_des (stance → swing) [m]")
    left.set_title("Foot placement: table vs direct procedure")
    left.grid(alpha=0.3)
    left.legend(fontsize=8)
    right.set_xlabel("perturbation of the lateral L, δL [kg·m²/s]")
    right.set_ylabel("|table − direct| [mm]")
    right.set_title(f"Table error (largest {1e3 * sweep.max_error_m:.3f} mm)")
    right.grid(alpha=0.3)
    right.legend(fontsize=8)
    if title:
        figure.suptitle(title)
    return figure


def mpc_responses_figure(
    responses: Sequence[ClosedLoopResponse], torque_bound_nm: float, title: str = ""
) -> Figure:
    """Ankle-torque MPC in closed loop after perturbations δL: torque and L deviation."""
    figure = Figure(figsize=(11, 4.5), layout="constrained")
    torque, deviation = figure.subplots(1, 2, sharex=True)
    for i, response in enumerate(responses):
        colour = f"C{i}"
        label = f"δL = {response.delta_L:+g} kg·m²/s"
        torque.step(response.s, response.u_nm, where="post", color=colour, label=label)
        deviation.plot(
            response.s,
            response.L - response.L_nominal,
            color=colour,
            label=f"{label}: end {response.end_L_error:+.2f} "
            f"(open loop {response.open_loop_end_L_error:+.2f})",
        )
    if responses:
        first = responses[0]
        torque.plot(first.s, first.u_nominal, "k--", lw=1.5, label="nominal u*")
    for bound in (torque_bound_nm, -torque_bound_nm):
        torque.axhline(bound, color="tab:red", ls=":", lw=1.5)
    torque.plot([], [], color="tab:red", ls=":", label=f"QP bound ±{torque_bound_nm:g} N·m")
    torque.set_xlabel("step phase s [-]")
    torque.set_ylabel("ankle moment about the pivot u [N·m]")
    at = f" at s = {responses[0].start_phase:g}" if responses else ""
    torque.set_title(f"MPC torque after a perturbation of L{at}")
    torque.grid(alpha=0.3)
    torque.legend(fontsize=7)
    deviation.axhline(0.0, color="k", lw=0.8)
    deviation.set_xlabel("step phase s [-]")
    deviation.set_ylabel("L − L* [kg·m²/s]")
    deviation.set_title("Sagittal angular-momentum deviation (closed loop)")
    deviation.grid(alpha=0.3)
    deviation.legend(fontsize=7)
    if title:
        figure.suptitle(title)
    return figure
