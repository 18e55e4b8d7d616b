"""The experiments table: the paper's protocols and our own scenarios, walking controller.

:func:`run_experiments` runs each row of :data:`PAPER_EXPERIMENTS` (or a chosen subset) on its
scenario file, writes one folder of metrics and plots per row and a ``summary.md`` /
``summary.json`` with a row per experiment. A row passes when every pass criterion of
:mod:`gaitlib.sim.criteria` holds (no fall, on the course, speed tracking in every steady
window, stance-ankle demand within ±23 N·m for ≥ 95 % of stance, no motor saturated); the
reasons of a failure are in the row.

Rows of group ``paper …`` run the files of ``recipes/scenarios/paper/``, which follow the
paper's protocols (each cites its sentence); the other groups are our own, softer scenarios.

With ``pushes=True`` it also runs the push sweep of the robustness group
(:func:`gaitlib.sim.pushes.largest_survived_push` on ``robust_pushes.toml``) into ``pushes/``,
writes ``push_sweep.json`` and adds a table of the largest survived and smallest fallen push per
direction to ``summary.md``.
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from gaitlib.sim.pushes import PushSweep, PushSweepConfig, largest_survived_push
from gaitlib.sim.runner import (
    ANKLE_TORQUE_BAND_NM,
    run_scenario,
    simulate,
    write_text_atomic,
)
from gaitlib.sim.scenario import load_scenario

# Walking-controller settings by name: WalkingConfig sections (WalkingConfig.from_mapping), the
# one place that names WalkingConfig fields here (a renamed field is changed in this table only).
CONTROLLER_OPTIONS: dict[str, dict[str, object]] = {
    # The paper's three bands (flat gait 0–7°, 8° gait 8–14°, 15° gait 15–20°), each band's
    # gaits chosen by speed along the speed ladder (interpolated gaits every 0.1 m/s).
    "paper bands": {},
    # The library's gait for the slope (the paper's 4, 8, 15 and 20° gaits on those slopes).
    "nearest incline": {"gait_selection": {"nearest_incline": True}},
    # Only the paper's three 0.5 m/s gaits in its three bands: no choice by speed, no ladder
    # (its continuous-incline run walked them on a 0.9 m/s belt).
    "paper 0.5 m/s gaits": {
        "gait_selection": {
            "select_by_speed": False,
            "start_speed_mps": 0.5,
            "speed_ladder_step_mps": 0.0,
        }
    },
}


@dataclass(frozen=True)
class Experiment:
    """One row of the table.

    Attributes:
        group: Group label (``paper …`` for the paper's protocols, ``ours …`` otherwise).
        name: Row name, unique; its output folder under the results folder.
        scenario: Scenario file stem, relative to the scenario folder (``paper/walkway_0.8mps``).
        controller: Key of :data:`CONTROLLER_OPTIONS`.
    """

    group: str
    name: str
    scenario: str
    controller: str = "paper bands"


def _paper_rows() -> tuple[Experiment, ...]:
    """The paper's protocols (``recipes/scenarios/paper/``), at sole friction 1.0 and 0.6."""
    ground_to_treadmill = ("4deg_2.0mps", "8deg_2.0mps", "15deg_1.5mps", "20deg_1.5mps")
    rows = []
    for suffix, mu in (("", "1.0"), ("_mu0.6", "0.6")):

        def row(group, stem, setting="paper bands", name_suffix="", suffix=suffix, mu=mu):
            path = f"paper/{stem}{suffix}"
            return Experiment(f"paper {group} (μ {mu})", path + name_suffix, path, setting)

        rows.append(row("1 flat treadmill", "treadmill_flat_2.2mps"))
        rows += [
            row("2 ground to inclined treadmill", f"ground_to_treadmill_{s}", "nearest incline")
            for s in ground_to_treadmill
        ]
        incline = "treadmill_incline_0_20_0deg_0.9mps"
        rows.append(row("3 continuous incline", incline, "paper 0.5 m/s gaits"))
        rows.append(row("3 continuous incline", incline, "paper bands", "_ladder"))
        rows += [row("4 moving walkway", f"walkway_{v}mps") for v in ("0.5", "0.8", "1.2")]
    return tuple(rows)


def _our_rows() -> tuple[Experiment, ...]:
    nearest, bands = "nearest incline", "paper bands"
    table = (
        (
            "ours 1 flat treadmill",
            "treadmill_flat_{}mps",
            bands,
            ("0.5", "1.0", "1.5", "2.0", "2.2"),
        ),
        (
            "ours 2 inclined treadmill",
            "treadmill_incline_{}",
            nearest,
            ("4deg_2.0mps", "8deg_2.0mps", "15deg_1.5mps", "20deg_1.5mps"),
        ),
        ("ours 3 continuous incline", "treadmill_incline_{}", bands, ("0_20_0deg_0.9mps",)),
        (
            "ours 4 ground to treadmill",
            "ground_to_treadmill_{}",
            nearest,
            ("4deg_2.0mps", "8deg_2.0mps", "15deg_1.5mps", "20deg_1.5mps"),
        ),
        ("ours 5 moving walkway", "walkway_{}mps", bands, ("0.5", "0.8", "1.2")),
        (
            "ours 6 robustness",
            "robust_{}",
            bands,
            ("mass_plus10", "mass_minus10", "stiffness_plus10", "stiffness_minus10", "noise"),
        ),
    )
    return tuple(
        Experiment(group, pattern.format(i), pattern.format(i), setting)
        for group, pattern, setting, items in table
        for i in items
    )


# The paper's protocols first, then our own scenarios.
PAPER_EXPERIMENTS: tuple[Experiment, ...] = _paper_rows() + _our_rows()
PUSH_SCENARIO = "robust_pushes"  # the base of the push sweep (ours, group 6), not a table row


def default_scenario_dir() -> Path:
    """The shipped scenarios (:mod:`gaitlib.resources`: in the package, else the checkout's)."""
    from gaitlib.resources import Kind, data_dir

    return data_dir(Kind.SCENARIOS)


@dataclass(frozen=True)
class ExperimentRow:
    """One row of the summary.

    Attributes:
        passed: Every criterion holds.
        reasons: Failure codes (``left_surface``, ``speed_tracking``, …), empty on a pass.
        criteria: Per criterion ``"pass"``, ``"FAIL"``, or ``"… (not measured)"``.
        ankle_within_band: Fraction of stance time the stance-ankle demand is within the band
            (``None``: no stance time).
        worst_speed_window: The steady window with the largest RMS speed error over its
            limit: ``"rms/limit m/s at v m/s"`` (``None``: no window evaluated).
    """

    group: str
    scenario: str
    passed: bool
    fell: bool
    fall_time_s: float | None
    simulated_s: float
    duration_s: float
    steps: int
    max_stance_ankle_torque_Nm: float
    mean_speed_error_mps: float | None
    real_time_factor: float | None
    gait_selection: str = "paper bands"
    scenario_file: str = ""
    reasons: list[str] = field(default_factory=list)
    criteria: dict[str, str] = field(default_factory=dict)
    ankle_within_band: float | None = None
    worst_speed_window: str | None = None


def _run_one(job) -> dict:
    """One scenario (a process-pool task): the named controller, with settings if any."""
    path, library, controller, out_dir, seed, options, mjcf = job
    if options and controller == "walking" and library is not None:
        from gaitlib.control import WalkingConfig, WalkingController
        from gaitlib.sim.model import load_mujoco_model

        walking = WalkingController(library, config=WalkingConfig.from_mapping(options))
        return run_scenario(
            load_scenario(path), walking, out_dir, seed, cassie=load_mujoco_model(mjcf)
        )
    return simulate(
        path, library=library, mjcf=mjcf, controller=controller, out_dir=out_dir, seed=seed
    )


def _criteria_cells(metrics: dict) -> tuple[dict[str, str], float | None, str | None]:
    """Per-criterion verdict words, the ankle fraction and the worst speed window."""
    criteria = metrics.get("criteria", {})
    cells = {}
    for name, c in criteria.items():
        word = "pass" if c["passed"] else "FAIL"
        cells[name] = word if c.get("measured", True) else f"{word} (not measured)"
    ankle = criteria.get("ankle_torque", {}).get("fraction_within_band")
    windows = criteria.get("speed_tracking", {}).get("windows", [])
    worst = max(windows, key=lambda w: w["rms_error_mps"] / w["limit_mps"], default=None)
    text = (
        f"{worst['rms_error_mps']:.3f}/{worst['limit_mps']:.2f} at {worst['command_mps']:g}"
        if worst
        else None
    )
    return cells, ankle, text


def run_experiments(
    out_dir: Path | str,
    library: Path | str | None,
    *,
    names: tuple[str, ...] | None = None,
    scenario_dir: Path | str | None = None,
    controller: str = "walking",
    seed: int = 0,
    pushes: bool = False,
    push_config: PushSweepConfig | None = None,
    workers: int = 1,
    mjcf: Path | str | None = None,
    log=print,
) -> list[ExperimentRow]:
    """Run the experiments and write ``summary.md`` and ``summary.json`` into ``out_dir``.

    Args:
        out_dir: Output folder; one sub-folder per row (``paper/…`` for the paper's).
        library: Gait library for the controller (``None`` for one that needs none).
        names: Row names to run (default: all of :data:`PAPER_EXPERIMENTS`).
        scenario_dir: Where the scenario files are (default ``recipes/scenarios``).
        controller: Controller name; the rows' settings apply to ``"walking"`` only.
        seed: Noise seed, the same for every scenario (reproducible).
        pushes: Also run the push sweep on ``robust_pushes.toml`` (21 runs of ~12 s with the
            defaults) and add its table to ``summary.md``.
        push_config: Settings of the push sweep (default
            :class:`~gaitlib.sim.pushes.PushSweepConfig`).
        workers: Scenarios simulated at once, in separate processes (each uses one core).
        mjcf: A user's Agility-style MJCF instead of gaitlib's generated Cassie.
        log: Progress printer.

    Raises:
        SimulationError: with ``pushes``, the robot falls without a push.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    folder = Path(scenario_dir) if scenario_dir is not None else default_scenario_dir()
    chosen = [e for e in PAPER_EXPERIMENTS if names is None or e.name in names]
    jobs = [
        (
            folder / f"{e.scenario}.toml",
            library,
            controller,
            out_dir / e.name,
            seed,
            dict(CONTROLLER_OPTIONS[e.controller]),
            mjcf,
        )
        for e in chosen
    ]
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = pool.map(_run_one, jobs)
            all_metrics = []
            for i, (e, metrics) in enumerate(zip(chosen, results, strict=True), 1):
                log(f"[{i}/{len(chosen)}] {e.name}: simulated")
                all_metrics.append(metrics)
    else:
        all_metrics = (_run_one(job) for job in jobs)
    rows = []
    for i, (e, metrics) in enumerate(zip(chosen, all_metrics, strict=True), 1):
        cells, ankle, worst = _criteria_cells(metrics)
        row = ExperimentRow(
            group=e.group,
            scenario=e.name,
            passed=bool(metrics.get("passed", False)),
            fell=bool(metrics["fell"]),
            fall_time_s=metrics["fall_time_s"],
            simulated_s=float(metrics["simulated_s"]),
            duration_s=float(metrics["duration_s"]),
            steps=int(metrics["steps_taken"]),
            max_stance_ankle_torque_Nm=float(metrics["max_stance_ankle_torque_Nm"]),
            mean_speed_error_mps=metrics["mean_speed_error_mps"],
            real_time_factor=metrics["real_time_factor"],
            gait_selection=e.controller,
            scenario_file=f"{e.scenario}.toml",
            reasons=list(metrics.get("failure_reasons", ["no verdict"])),
            criteria=cells,
            ankle_within_band=ankle,
            worst_speed_window=worst,
        )
        rows.append(row)
        verdict = "pass" if row.passed else "FAIL " + ", ".join(row.reasons)
        log(f"[{i}/{len(chosen)}] {e.name}: {verdict}")
    _write_summary(out_dir, rows, library, seed, mjcf=mjcf)  # kept if the push sweep fails
    if pushes:
        sweep = largest_survived_push(
            load_scenario(folder / f"{PUSH_SCENARIO}.toml"),
            controller,
            out_dir / "pushes",
            library=library,
            seed=seed,
            config=push_config,
            log=log,
        )
        write_text_atomic(out_dir / "push_sweep.json", json.dumps(sweep.to_dict(), indent=2))
        _write_summary(out_dir, rows, library, seed, sweep, mjcf=mjcf)
    return rows


def _push_lines(sweep: PushSweep) -> list[str]:
    c = sweep.config
    lines = [
        "",
        "## ours 6 robustness: pelvis pushes",
        "",
        f"Scenario `{PUSH_SCENARIO}` ({sweep.scenario}): one {c.push_duration_s:g} s push on the "
        f"pelvis at t = {sweep.push_time_s:g} s"
        + (" (mid-stance)" if c.align_to_mid_stance else "")
        + f", the run ends {c.recover_s:g} s after it; survived = no fall. Bisection over "
        f"0–{c.max_force_N:g} N to {c.resolution_N:g} N, {sweep.runs} runs (baseline included). "
        "The limit lies between the two forces; trials in `push_sweep.json`.",
        "",
        "| direction | largest survived [N] | smallest fallen [N] | impulse [N·s] |",
        "| --- | --- | --- | --- |",
    ]
    for r in sweep.results:
        fallen = (
            f"{r.smallest_fallen_N:g}"
            if r.smallest_fallen_N is not None
            else f"none ≤ {c.max_force_N:g}"
        )
        lines.append(
            f"| {r.direction.value} ({r.direction.axis_label}) | {r.largest_survived_N:g} "
            f"| {fallen} | {r.largest_survived_impulse_Ns:g} |"
        )
    return lines


def _versions() -> str:
    """gaitlib, MuJoCo, Pinocchio and Python versions of this run, as one phrase."""
    import platform

    import mujoco
    import pinocchio

    from gaitlib import __version__

    return (
        f"gaitlib {__version__}, MuJoCo {mujoco.__version__}, Pinocchio {pinocchio.__version__}, "
        f"Python {platform.python_version()}"
    )


def _write_summary(
    out_dir: Path,
    rows: list[ExperimentRow],
    library,
    seed: int,
    sweep: PushSweep | None = None,
    mjcf: Path | str | None = None,
) -> None:
    robot = "gaitlib's generated Cassie" if mjcf is None else f"the MJCF `{mjcf}`"
    lines = [
        "# Experiments: the walking controller on the paper's protocols and on ours",
        "",
        f"Robot model: {robot}. "
        f"Library `{library}`, seed {seed}, one run per row. Pass: every criterion of "
        "`gaitlib.sim.criteria` holds: no fall (pelvis ≥ 0.55 m above the surface, tilt ≤ 40°, "
        "only the feet touch), on the course (never off the belt or walkway, never back), per-step "
        "speed RMS ≤ 0.1 m/s + 10 % of the command in every steady window, stance-ankle demand "
        f"before any clip within ±{ANKLE_TORQUE_BAND_NM:g} N·m for ≥ 95 % of stance, no motor "
        "saturated > 5 % of the run. Groups `paper …` follow the paper's protocols "
        "(`recipes/scenarios/paper/`); `ours …` are our own, softer scenarios. Regenerate with "
        "`gaitlib experiments` (`--pushes` adds the push sweep).",
        "",
        f"Run with {_versions()}. Contact simulation changes between MuJoCo releases, and a "
        "row near its margin can change with it.",
        "",
        "| group | row | gait choice | result | reasons | fell at [s] | simulated / duration [s] "
        "| steps | ankle within band [%] | worst speed window RMS/limit [m/s] | ankle torques |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        fell = f"{r.fall_time_s:.1f}" if r.fall_time_s is not None else "—"
        ankle = "—" if r.ankle_within_band is None else f"{100 * r.ankle_within_band:.1f}"
        if "not measured" in r.criteria.get("ankle_torque", ""):
            ankle += " (clipped, not measured)"
        lines.append(
            f"| {r.group} | {r.scenario} | {r.gait_selection} | {'pass' if r.passed else 'FAIL'} "
            f"| {', '.join(r.reasons) or '—'} | {fell} "
            f"| {r.simulated_s:.1f} / {r.duration_s:.0f} | {r.steps} "
            f"| {ankle} | {r.worst_speed_window or '—'} "
            f"| [plot]({r.scenario}/ankle_torque.png) |"
        )
    passed = sum(r.passed for r in rows)
    lines += ["", f"{passed} of {len(rows)} experiments pass."]
    if sweep is not None:
        lines += _push_lines(sweep)
    lines.append("")
    write_text_atomic(out_dir / "summary.md", "\n".join(lines))
    write_text_atomic(out_dir / "summary.json", json.dumps([asdict(r) for r in rows], indent=2))
