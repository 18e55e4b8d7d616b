"""Figures of stored gaits (PNG, Matplotlib's Agg back end, no pyplot state).

For each gait :func:`plot_library` draws five figures over the gait's time axis, with the domain
boundaries marked:

* ``joints``: joint positions [rad], a colour per joint kind and a line style per side;
* ``outputs``: each virtual-constraint output's Bézier curve [rad or m], its control points
  placed at phases ``s = i / M``, and the output sampled from the stored configurations (domain
  extra ``outputs``) when present;
* ``torques``: actuator torques [N·m] with the model's limits when they are known;
* ``grf``: the contact force: normal force ``F_z``, tangential ``|F_t|`` against the friction
  cone bound ``μ F_z`` [N];
* ``ankle``: the stance ankle (toe) torque [N·m], the quantity the gaits minimize.

Time-based phase is ``s = (t - t0) / T``; for a state-based phase the same time map is used to
place the curves, which the figure title says.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from gaitlib.bezier import evaluate
from gaitlib.library.inspect import stance_ankle_column
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.reader import GaitLibrary
from gaitlib.library.records import GaitRecord, Phase

FIGURES = ("joints", "outputs", "torques", "grf", "ankle")
DPI = 110


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=DPI)
    return path


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 3 if n <= 9 else 5)
    return math.ceil(n / cols), cols


def _mark_domains(ax, gait: GaitRecord) -> None:
    for domain in gait.domains[1:]:
        ax.axvline(domain.t[0], color="0.6", lw=0.8, ls=":")


def _title(gait: GaitRecord, what: str) -> str:
    phase = "" if gait.phase is Phase.TIME else " (state phase drawn against time)"
    mark = "" if gait.verified else " [NOT VERIFIED]"
    return (
        f"{gait.gait_id}: {what}{phase}{mark}\nincline {gait.incline_deg:g} deg, speed "
        f"{gait.speed_mps:g} m/s, step {gait.step_duration_s:.3f} s"
    )


def torque_limits_Nm(model: ModelInfo) -> np.ndarray | None:
    """The actuator torque limits of the model, if it is the Cassie design model."""
    try:
        from gaitlib.model.cassie import load_cassie

        robot = load_cassie()
    except Exception:  # no model files: plot without limits
        return None
    if robot.urdf_sha256 != model.urdf_sha256:
        return None
    return np.asarray(robot.torque_limits(), dtype=float)


SIDE_LINE_STYLES = {"left": "-", "right": "--"}
"""Line style of a joint by its side (``left-…`` solid, ``right-…`` dashed)."""


def joint_styles(joint_names: tuple[str, ...] | list[str]) -> list[dict[str, str]]:
    """Distinguishable Matplotlib styles, one per joint: a colour per joint kind (``hip-roll``,
    ``knee``, …, shared by both legs) and a line style per side; names without a side get
    colour × style combinations."""
    kinds: dict[str, int] = {}
    styles = []
    for j, name in enumerate(joint_names):
        side, _, kind = name.partition("-")
        if side in SIDE_LINE_STYLES and kind:
            index = kinds.setdefault(kind, len(kinds))
            styles.append({"color": f"C{index % 10}", "ls": SIDE_LINE_STYLES[side]})
        else:
            styles.append({"color": f"C{j % 10}", "ls": ("-", "--", ":", "-.")[(j // 10) % 4]})
    return styles


def output_unit(name: str) -> str:
    """Unit of a virtual-constraint output: m for heights and foot positions, else rad."""
    lengths = ("com_height", "swing_foot_x", "swing_foot_y", "swing_foot_z")
    return "m" if name in lengths else "rad"


def plot_joints(gait: GaitRecord, model: ModelInfo, path: Path) -> Path:
    """Joint positions over the gait (colour: joint kind; solid left, dashed right)."""
    fig = Figure(figsize=(10, 5.5), layout="constrained")
    ax = fig.add_subplot()
    t = np.concatenate([d.t for d in gait.domains])
    for j, (name, style) in enumerate(
        zip(model.joint_names, joint_styles(model.joint_names), strict=True)
    ):
        q = np.concatenate([d.q[:, 7 + j] for d in gait.domains])
        ax.plot(t, q, label=name, lw=1.2, **style)
    _mark_domains(ax, gait)
    ax.set(xlabel="t [s]", ylabel="joint position [rad]", title=_title(gait, "joints"))
    ax.legend(fontsize=7, ncol=2, loc="center left", bbox_to_anchor=(1.0, 0.5))
    return _save(fig, path)


def plot_outputs(gait: GaitRecord, model: ModelInfo, path: Path) -> Path:
    """Bézier outputs with their control points, against the sampled outputs."""
    names = model.output_names
    rows, cols = _grid(len(names))
    fig = Figure(figsize=(4.0 * cols, 2.6 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    s = np.linspace(0.0, 1.0, 101)
    for k, domain in enumerate(gait.domains):
        t0, t1 = float(domain.t[0]), float(domain.t[-1])
        curves = np.atleast_2d(evaluate(domain.alpha, s))
        degree = domain.alpha.shape[1] - 1
        control_t = t0 + (t1 - t0) * np.arange(degree + 1) / degree
        sampled = domain.extras.get("outputs")
        for i, ax in enumerate(axes[: len(names)]):
            color = f"C{k}"
            label = f"domain {k} ({domain.stance.value} stance)"
            ax.plot(t0 + (t1 - t0) * s, curves[i], color=color, lw=1.5, label=label)
            ax.plot(control_t, domain.alpha[i], "o--", color=color, ms=4, lw=0.6, alpha=0.7)
            if sampled is not None and sampled.shape[1] > i:
                ax.plot(domain.t, sampled[:, i], "x", color="k", ms=4)
    for i, ax in enumerate(axes):
        if i >= len(names):
            ax.set_visible(False)
            continue
        ax.set_title(names[i], fontsize=9)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.set_ylabel(f"[{output_unit(names[i])}]", fontsize=8)
        _mark_domains(ax, gait)
    axes[0].legend(fontsize=7)
    fig.suptitle(
        _title(gait, "outputs: Bézier curves (lines), control points at s = i/M (o), "
                     "sampled h(q) (x)"),
        fontsize=9,
    )  # fmt: skip
    return _save(fig, path)


def plot_torques(gait: GaitRecord, model: ModelInfo, path: Path, limits: np.ndarray | None) -> Path:
    """Actuator torques with their limits."""
    names = model.actuator_names
    rows, cols = _grid(len(names))
    fig = Figure(figsize=(3.6 * cols, 2.4 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    t = np.concatenate([d.t for d in gait.domains])
    tau = np.concatenate([d.tau for d in gait.domains])
    for i, ax in enumerate(axes):
        if i >= len(names):
            ax.set_visible(False)
            continue
        ax.plot(t, tau[:, i], lw=1.3)
        if limits is not None:
            for sign in (-1, 1):
                ax.axhline(sign * limits[i], color="r", lw=0.8, ls="--")
        ax.set_title(names[i], fontsize=9)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.set_ylabel("torque [N·m]", fontsize=8)
        _mark_domains(ax, gait)
    what = "torques" + (" (limits dashed)" if limits is not None else " (limits unknown)")
    fig.suptitle(_title(gait, what), fontsize=9)
    return _save(fig, path)


def plot_ground_reaction(gait: GaitRecord, path: Path) -> Path:
    """Contact force with the friction cone: ``|F_t|`` against ``μ F_z``."""
    fig = Figure(figsize=(9, 4.5), layout="constrained")
    ax = fig.add_subplot()
    mu = gait.friction_coefficient
    for k, domain in enumerate(gait.domains):
        fx, fy, fz = domain.wrench[:, 0], domain.wrench[:, 1], domain.wrench[:, 2]
        first = k == 0
        ax.plot(domain.t, fz, color="C0", label="F_z (normal)" if first else None)
        ax.plot(
            domain.t, np.hypot(fx, fy), color="C1", label="|F_t| (tangential)" if first else None
        )
        ax.plot(
            domain.t, mu * fz, color="C3", ls="--", label=f"μ F_z, μ = {mu:g}" if first else None
        )
    _mark_domains(ax, gait)
    ax.set(xlabel="t [s]", ylabel="force in the contact frame [N]")
    ax.set_title(_title(gait, "ground reaction force and friction cone"), fontsize=9)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_stance_ankle(gait: GaitRecord, model: ModelInfo, path: Path) -> Path | None:
    """Stance ankle (toe) torque over the gait; ``None`` if the actuator is not known."""
    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.add_subplot()
    for k, domain in enumerate(gait.domains):
        column = stance_ankle_column(model.actuator_names, domain.stance.value)
        if column is None:
            return None
        label = f"domain {k}: {model.actuator_names[column]}"
        ax.plot(domain.t, domain.tau[:, column], color=f"C{k}", label=label)
    _mark_domains(ax, gait)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set(xlabel="t [s]", ylabel="stance ankle torque [N·m]")
    ax.set_title(_title(gait, "stance ankle torque"), fontsize=9)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_gait(
    gait: GaitRecord, model: ModelInfo, out_dir: Path, limits: np.ndarray | None = None
) -> list[Path]:
    """The five figures of one gait, as ``<out_dir>/<gait id>_<figure>.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = out_dir / gait.gait_id
    paths = [
        plot_joints(gait, model, Path(f"{stem}_joints.png")),
        plot_outputs(gait, model, Path(f"{stem}_outputs.png")),
        plot_torques(gait, model, Path(f"{stem}_torques.png"), limits),
        plot_ground_reaction(gait, Path(f"{stem}_grf.png")),
        plot_stance_ankle(gait, model, Path(f"{stem}_ankle.png")),
    ]
    return [p for p in paths if p is not None]


def plot_library(
    path: Path | str, gait_id: str | None = None, out_dir: Path | str = "plots"
) -> list[Path]:
    """PNG figures of one gait (``gait_id``) or of every gait of a library file.

    Returns:
        The files written, ``<out_dir>/<gait id>_<figure>.png`` with figures from
        :data:`FIGURES` (``ankle`` only when the stance ankle actuator is known).

    Raises:
        LibraryFileError: The file is missing, corrupt or not a library.
        GaitNotFound: ``gait_id`` is not in the library.
    """
    library = GaitLibrary.open(path)
    gaits = [library.gait(gait_id)] if gait_id is not None else list(library)
    limits = torque_limits_Nm(library.model)
    written: list[Path] = []
    for gait in gaits:
        written += plot_gait(gait, library.model, Path(out_dir), limits)
    return written
