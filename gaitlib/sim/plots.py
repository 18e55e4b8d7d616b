"""PNG plots of a simulation run (matplotlib, no display needed)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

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
        tmp = out_dir / f".{name}.tmp.png"
        fig.savefig(tmp, dpi=100)
        plt.close(fig)
        os.replace(tmp, out_dir / name)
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
