"""PNG plots of a simulation run (matplotlib, no display needed)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from gaitlib.cache import write_atomic
from gaitlib.sim.scenario import Scenario


def write_plots(
    out_dir: Path, rows: np.ndarray, columns: list[str], scenario: Scenario, band_Nm: float
) -> list[str]:
    """Write ``pelvis.png``, ``ankle_torque.png`` and ``surfaces.png``; return their names."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    col = {name: i for i, name in enumerate(columns)}
    rows = rows.reshape(-1, len(columns))
    t = rows[:, col["t_s"]]
    written = []

    def save(fig, name: str) -> None:
        fig.tight_layout()
        write_atomic(out_dir / name, lambda f: fig.savefig(f, dpi=100, format="png"))
        plt.close(fig)
        written.append(name)

    fig, (ax_h, ax_v) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    ax_h.plot(t, rows[:, col["pelvis_height_above_surface_m"]], label="pelvis above surface")
    ax_h.axhline(0.55, color="r", ls="--", lw=1, label="fall threshold 0.55 m")
    ax_h.set_ylabel("height [m]")
    ax_h.legend(loc="lower right", fontsize=8)
    ax_v.plot(t, rows[:, col["pelvis_speed_x_mps"]], lw=0.8, alpha=0.6, label="pelvis, world")
    ax_v.plot(t, rows[:, col["pelvis_speed_rel_surface_mps"]], lw=0.8, label="pelvis, rel. surface")
    ax_v.plot(t, rows[:, col["commanded_speed_mps"]], "k--", lw=1, label="commanded (rel. surface)")
    ax_v.set_ylabel("speed x [m/s]")
    ax_v.set_xlabel("t [s]")
    ax_v.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"{scenario.name}: pelvis")
    save(fig, "pelvis.png")

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for side, style in (("left", "-"), ("right", "-")):
        ax.plot(
            t, rows[:, col[f"{side}_ankle_torque_Nm"]], style, lw=0.8, label=f"{side} toe joint"
        )
    ax.axhspan(-band_Nm, band_Nm, color="g", alpha=0.1, label=f"±{band_Nm:g} N·m")
    ax.axhline(band_Nm, color="g", lw=0.8)
    ax.axhline(-band_Nm, color="g", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ankle torque [N·m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{scenario.name}: ankle (toe) torques, joint side")
    save(fig, "ankle_torque.png")

    fig, (ax_i, ax_b) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    times = np.linspace(0.0, scenario.duration_s, 400)
    for surface in scenario.surfaces:
        if surface.moving:
            ax_i.plot(
                times, [np.degrees(surface.incline_rad(x)) for x in times], label=surface.name
            )
            ax_b.plot(
                times,
                [surface.speed_mps.value(x) for x in times],
                label=f"{surface.name} ({surface.kind.value})",
            )
        elif surface.incline_deg:
            ax_i.plot(times, np.full_like(times, surface.incline_deg), label=surface.name)
    ax_i.set_ylabel("incline [deg]")
    ax_b.set_ylabel("belt speed [m/s]")
    ax_b.set_xlabel("t [s]")
    for ax in (ax_i, ax_b):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"{scenario.name}: surfaces")
    save(fig, "surfaces.png")
    return written


PUSH_BINS_N = (0.0, 1e-9, 20.0, 40.0, 60.0, 80.0)  # the first bin: no push
FRICTION_BINS = (0.6, 0.7, 0.8, 0.9, 1.0)


def binned_success(values, passed, edges) -> list[tuple[float, float, int, int]]:
    """Per bin ``[edges[i], edges[i+1])`` (the last one closed): ``(low, high, passed, runs)``."""
    values, passed = np.asarray(values, dtype=float), np.asarray(passed, dtype=bool)
    out = []
    for i, (low, high) in enumerate(itertools.pairwise(edges)):
        last = i == len(edges) - 2
        inside = (values >= low) & ((values <= high) if last else (values < high))
        out.append((low, high, int(passed[inside].sum()), int(inside.sum())))
    return out


def write_success_plots(out_dir: Path, runs: list[dict]) -> list[str]:
    """``success_vs_push.png`` and ``success_vs_friction.png`` of the perturbed runs (rows of
    ``runs.json``): the fraction of runs passing per bin, with its 95 % Wilson interval and the
    number of runs; returns the names written."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from gaitlib.sim.proportion import wilson_interval

    passed = [r["passed"] for r in runs]
    figures = (
        ("success_vs_push.png", [r["largest_push_N"] for r in runs], PUSH_BINS_N,
         "largest pelvis push applied in the run [N] (first bar: none)"),
        ("success_vs_friction.png", [r["perturbation"]["friction"] for r in runs], FRICTION_BINS,
         "sole and surface friction [-]"),
    )  # fmt: skip
    written = []
    for name, values, edges, label in figures:
        bins = [b for b in binned_success(values, passed, edges) if b[3] > 0]
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for k, (_, _, ok, n) in enumerate(bins):
            rate = ok / n
            lo, hi = wilson_interval(ok, n)
            ax.bar(k, rate, color="tab:blue", alpha=0.6)
            ax.errorbar(k, rate, yerr=[[rate - lo], [hi - rate]], color="k", capsize=4)
            ax.text(k, 0.02, f"n={n}", ha="center", fontsize=8)
        ticks = [
            "none" if h <= 1e-9 else f"{0 if lo <= 1e-9 else lo:g}–{h:g}" for lo, h, _, _ in bins
        ]
        ax.set_xticks(range(len(bins)), ticks)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("runs passing (95 % Wilson)")
        ax.set_xlabel(label)
        ax.set_title(f"Monte Carlo: {len(runs)} perturbed runs of all rows run")
        fig.tight_layout()
        write_atomic(out_dir / name, lambda f, fig=fig: fig.savefig(f, dpi=100, format="png"))
        plt.close(fig)
        written.append(name)
    return written
