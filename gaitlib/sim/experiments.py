"""The paper's experiments table: every shipped scenario with the walking controller.

:func:`run_experiments` runs each scenario of ``recipes/scenarios/`` (or a chosen subset), writes
one folder of metrics and plots per scenario and a ``summary.md`` / ``summary.json`` with a row
per experiment. A row passes when the robot does not fall for the whole scenario and the stance
ankle torque stays within ±23 N·m, the paper's bound.

With ``pushes=True`` it also runs the push sweep of the robustness group
(:func:`gaitlib.sim.pushes.largest_survived_push` on ``robust_pushes.toml``) into ``pushes/``,
writes ``push_sweep.json`` and adds a table of the largest survived and smallest fallen push per
direction to ``summary.md``.
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from gaitlib.sim.pushes import PushSweep, PushSweepConfig, largest_survived_push
from gaitlib.sim.runner import (
    ANKLE_TORQUE_BAND_NM,
    run_scenario,
    simulate,
    write_text_atomic,
)
from gaitlib.sim.scenario import load_scenario

# (group, scenario file stem) in the order of the paper's experiments.
PAPER_EXPERIMENTS: tuple[tuple[str, str], ...] = (
    ("1 flat treadmill", "treadmill_flat_0.5mps"),
    ("1 flat treadmill", "treadmill_flat_1.0mps"),
    ("1 flat treadmill", "treadmill_flat_1.5mps"),
    ("1 flat treadmill", "treadmill_flat_2.0mps"),
    ("1 flat treadmill", "treadmill_flat_2.2mps"),
    ("2 inclined treadmill", "treadmill_incline_4deg_2.0mps"),
    ("2 inclined treadmill", "treadmill_incline_8deg_2.0mps"),
    ("2 inclined treadmill", "treadmill_incline_15deg_1.5mps"),
    ("2 inclined treadmill", "treadmill_incline_20deg_1.5mps"),
    ("3 continuous incline", "treadmill_incline_0_20_0deg_0.9mps"),
    ("4 ground to treadmill", "ground_to_treadmill_4deg_2.0mps"),
    ("4 ground to treadmill", "ground_to_treadmill_8deg_2.0mps"),
    ("4 ground to treadmill", "ground_to_treadmill_15deg_1.5mps"),
    ("4 ground to treadmill", "ground_to_treadmill_20deg_1.5mps"),
    ("5 moving walkway", "walkway_0.5mps"),
    ("5 moving walkway", "walkway_0.8mps"),
    ("5 moving walkway", "walkway_1.2mps"),
    ("6 robustness", "robust_mass_plus10"),
    ("6 robustness", "robust_mass_minus10"),
    ("6 robustness", "robust_stiffness_plus10"),
    ("6 robustness", "robust_stiffness_minus10"),
    ("6 robustness", "robust_noise"),
)
PUSH_SCENARIO = "robust_pushes"  # the base of the push sweep (group 6), not a table row

# Walking-controller settings per experiment (WalkingConfig fields); the rest use the defaults.
# The inclined treadmills and ground-to-treadmill runs walk on the library's gait for the
# slope (the paper used its 4, 8, 15 and 20° gaits there); the continuous incline keeps the
# paper's three bands (flat gait 0–7°, 8° gait 8–14°, 15° gait 15–20°), as the paper did.
NEAREST_INCLINE = {"nearest_incline": True}
CONTROLLER_OPTIONS: dict[str, dict[str, object]] = {
    name: NEAREST_INCLINE
    for group, name in PAPER_EXPERIMENTS
    if group in ("2 inclined treadmill", "4 ground to treadmill")
}


def default_scenario_dir() -> Path:
    """The shipped scenarios (:mod:`gaitlib.resources`: in the package, else the checkout's)."""
    from gaitlib.resources import Kind, data_dir

    return data_dir(Kind.SCENARIOS)


@dataclass(frozen=True)
class ExperimentRow:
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


def _options(name: str) -> dict[str, object]:
    return dict(CONTROLLER_OPTIONS.get(name, {}))


def _selection(name: str) -> str:
    return "nearest incline" if _options(name).get("nearest_incline") else "paper bands"


def _run_one(job) -> dict:
    """One scenario (a process-pool task): the named controller, with settings if any."""
    path, library, controller, out_dir, seed, options = job
    if options and controller == "walking" and library is not None:
        from gaitlib.control import WalkingConfig, WalkingController

        walking = WalkingController(library, config=WalkingConfig(**options))
        return run_scenario(load_scenario(path), walking, out_dir, seed, library=library)
    return simulate(path, library=library, controller=controller, out_dir=out_dir, seed=seed)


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
    log=print,
) -> list[ExperimentRow]:
    """Run the experiments and write ``summary.md`` and ``summary.json`` into ``out_dir``.

    Args:
        out_dir: Output folder; one sub-folder per scenario.
        library: Gait library for the controller (``None`` for one that needs none).
        names: Scenario stems to run (default: all of :data:`PAPER_EXPERIMENTS`).
        scenario_dir: Where the scenario files are (default ``recipes/scenarios``).
        controller: Controller name.
        seed: Noise seed, the same for every scenario (reproducible).
        pushes: Also run the push sweep on ``robust_pushes.toml`` (21 runs of ~12 s with the
            defaults) and add its table to ``summary.md``.
        push_config: Settings of the push sweep (default
            :class:`~gaitlib.sim.pushes.PushSweepConfig`).
        workers: Scenarios simulated at once, in separate processes (each uses one core).
        log: Progress printer.

    Raises:
        SimulationError: with ``pushes``, the robot falls without a push.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    folder = Path(scenario_dir) if scenario_dir is not None else default_scenario_dir()
    chosen = [(g, n) for g, n in PAPER_EXPERIMENTS if names is None or n in names]
    jobs = [
        (folder / f"{name}.toml", library, controller, out_dir / name, seed, _options(name))
        for _, name in chosen
    ]
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = pool.map(_run_one, jobs)
            all_metrics = []
            for i, ((_, name), metrics) in enumerate(zip(chosen, results, strict=True), 1):
                log(f"[{i}/{len(chosen)}] {name}: simulated")
                all_metrics.append(metrics)
    else:
        all_metrics = (_run_one(job) for job in jobs)
    rows = []
    for i, ((group, name), metrics) in enumerate(zip(chosen, all_metrics, strict=True), 1):
        ankle = float(metrics["max_stance_ankle_torque_Nm"])
        row = ExperimentRow(
            group=group,
            scenario=name,
            passed=not metrics["fell"] and ankle <= ANKLE_TORQUE_BAND_NM + 1e-6,
            fell=bool(metrics["fell"]),
            fall_time_s=metrics["fall_time_s"],
            simulated_s=float(metrics["simulated_s"]),
            duration_s=float(metrics["duration_s"]),
            steps=int(metrics["steps_taken"]),
            max_stance_ankle_torque_Nm=ankle,
            mean_speed_error_mps=metrics["mean_speed_error_mps"],
            real_time_factor=metrics["real_time_factor"],
            gait_selection=_selection(name),
        )
        rows.append(row)
        log(f"[{i}/{len(chosen)}] {name}: {'pass' if row.passed else 'FAIL'}")
    _write_summary(out_dir, rows, library, seed)  # kept if the push sweep fails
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
        _write_summary(out_dir, rows, library, seed, sweep)
    return rows


def _push_lines(sweep: PushSweep) -> list[str]:
    c = sweep.config
    lines = [
        "",
        "## 6 robustness: pelvis pushes",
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
    out_dir: Path, rows: list[ExperimentRow], library, seed: int, sweep: PushSweep | None = None
) -> None:
    lines = [
        "# Experiments: the walking controller on the paper's scenarios",
        "",
        f"Library `{library}`, seed {seed}. Pass: no fall for the whole scenario and stance "
        f"ankle torque within ±{ANKLE_TORQUE_BAND_NM:g} N·m. Regenerate with "
        "`gaitlib experiments` (`--pushes` adds the push sweep).",
        "",
        f"Run with {_versions()}. Contact simulation changes between MuJoCo releases, and a "
        "row near its margin can change with it.",
        "",
        "| group | scenario | gait choice | result | fell at [s] | simulated / duration [s] "
        "| steps | max stance ankle [N·m] | mean speed error [m/s] | ankle torques |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        fell = f"{r.fall_time_s:.1f}" if r.fall_time_s is not None else "—"
        err = f"{r.mean_speed_error_mps:.3f}" if r.mean_speed_error_mps is not None else "—"
        lines.append(
            f"| {r.group} | {r.scenario} | {r.gait_selection} | {'pass' if r.passed else 'FAIL'} "
            f"| {fell} "
            f"| {r.simulated_s:.1f} / {r.duration_s:.0f} | {r.steps} "
            f"| {r.max_stance_ankle_torque_Nm:.1f} | {err} "
            f"| [plot]({r.scenario}/ankle_torque.png) |"
        )
    passed = sum(r.passed for r in rows)
    lines += ["", f"{passed} of {len(rows)} experiments pass."]
    if sweep is not None:
        lines += _push_lines(sweep)
    lines.append("")
    write_text_atomic(out_dir / "summary.md", "\n".join(lines))
    write_text_atomic(out_dir / "summary.json", json.dumps([asdict(r) for r in rows], indent=2))
