"""``summary.md``, ``summary.json``, ``runs.json`` and the success plots of an experiments run.

Written by :func:`gaitlib.sim.experiments.run_experiments` (the row type is
:class:`gaitlib.sim.experiments.ExperimentRow`; the columns are described in
``docs/results/README.md``).
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from gaitlib.sim.montecarlo import REQUIRED_SUCCESS_RATE, file_sha256
from gaitlib.sim.pushes import PushSweep
from gaitlib.sim.runner import ANKLE_TORQUE_BAND_NM, _shown, write_text_atomic

PUSH_SCENARIO = "robust_pushes"  # the base of the push sweep (ours, group 6), not a table row


def _figure(value: float | None, percent: bool = False) -> str:
    """A table cell to 0.1: ``—`` for no value; a fraction in per cent (without the sign)."""
    if value is None:
        return "—"
    return f"{100 * value:.1f}" if percent else f"{value:.1f}"


def versions() -> str:
    """gaitlib, MuJoCo, Pinocchio and Python versions of this run, as one phrase."""
    import platform

    import mujoco
    import pinocchio

    from gaitlib import __version__

    return (
        f"gaitlib {__version__}, MuJoCo {mujoco.__version__}, Pinocchio {pinocchio.__version__}, "
        f"Python {platform.python_version()}"
    )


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


def _histogram(reasons: dict[str, int]) -> str:
    return ", ".join(f"{k} ×{v}" for k, v in reasons.items()) or "—"


def _rate(r) -> str:
    low, high = r.success_interval_95
    return f"{100 * r.success_rate:.0f} [{100 * low:.0f}, {100 * high:.0f}]"


def _montecarlo_lines(rows, seeds: int, perturbations: str | None, plots: list[str]) -> list[str]:
    if seeds <= 1:
        return []
    short = [r for r in rows if not r.meets_required_rate]
    lines = [
        "",
        "## Monte Carlo",
        "",
        f"{seeds} seeds per row: seed 0 the nominal run above, seeds 1–{seeds - 1} perturbed "
        f"by draws from `{perturbations}` (mass and springs, friction, start pose, sensor noise, "
        "actuation delay, pelvis pushes; each run's draw in `runs.json` and "
        "`runs/<row>/seed_<s>.json`). Success rate with its 95 % Wilson interval; a row reaches "
        f"the goal at a success rate ≥ {100 * REQUIRED_SUCCESS_RATE:.0f} %. "
        f"{len(rows) - len(short)} of {len(rows)} rows reach it.",
        "",
    ]
    if short:
        lines += ["Rows below it:", ""]
        lines += [
            f"- {r.scenario}: {r.successes} of {r.seeds} ({_rate(r)} %); "
            f"{_histogram(r.failure_reasons_histogram)}"
            for r in short
        ]
        lines.append("")
    lines += [f"![{name}]({name})" for name in plots]
    return lines


def write_summary(
    out_dir: Path,
    rows: list,
    library,
    seed: int,
    sweep: PushSweep | None = None,
    mjcf: Path | str | None = None,
    *,
    seeds: int = 1,
    perturbations: str | None = None,
    runs: list[dict] | None = None,
) -> None:
    """Write ``summary.md`` and ``summary.json`` (and with ``runs``: ``runs.json`` and the
    success plots of the perturbed runs)."""
    plots: list[str] = []
    if runs is not None:
        write_text_atomic(out_dir / "runs.json", json.dumps(runs, indent=1) + "\n")
        drawn = [r for r in runs if r["perturbation"] is not None]
        if drawn:
            from gaitlib.sim.plots import write_success_plots

            plots = write_success_plots(out_dir, drawn)
    robot = (
        "gaitlib's generated Cassie"
        if mjcf is None
        else f"the MJCF `{Path(mjcf).name}` (sha256 `{file_sha256(mjcf)}`, read from `{mjcf}`)"
    )
    shown_library = _shown(library) if library is not None else None
    runs_text = "one run per row" if seeds <= 1 else f"{seeds} runs per row (Monte Carlo below)"
    lines = [
        "# Experiments: the walking controller on the paper's protocols and on ours",
        "",
        f"Robot model: {robot}. "
        f"Library `{shown_library}`, seed {seed}, {runs_text}. Pass: every criterion of "
        "`gaitlib.sim.criteria` holds: no fall (pelvis ≥ 0.55 m above the surface, tilt ≤ 40°, "
        "only the feet touch), on the course (never off the belt or walkway, never back), per-step "
        "speed RMS ≤ 0.1 m/s + 10 % of the command in every steady window, stance-ankle demand "
        f"before any clip within ±{ANKLE_TORQUE_BAND_NM:g} N·m for ≥ 95 % of stance, no motor "
        "saturated > 5 % of the run. Groups `paper …` follow the paper's protocols "
        "(`recipes/scenarios/paper/`); `ours …` are our own, softer scenarios. Regenerate with "
        "`gaitlib experiments` (`--pushes` adds the push sweep, `--seeds N` the Monte Carlo "
        "runs). Result, reasons and the columns after `success` are the nominal run (seed 0).",
        "",
        f"Run with {versions()}. Contact simulation changes between MuJoCo releases, and a "
        "row near its margin can change with it.",
        "",
        "| group | row | gait choice | result | reasons | runs | success [%] (95 % interval) "
        "| failure reasons over runs | fell at [s] | simulated / duration [s] | steps "
        "| ankle within band [%] | max ankle demand [N·m] | at the bound [% of stance] "
        "| worst speed window RMS/limit [m/s] | ankle torques |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
        "| --- | --- |",
    ]
    for r in rows:
        fell = f"{r.fall_time_s:.1f}" if r.fall_time_s is not None else "—"
        ankle = "—" if r.ankle_within_band is None else f"{100 * r.ankle_within_band:.1f}"
        if "not measured" in r.criteria.get("ankle_torque", ""):
            ankle += " (clipped, not measured)"
        lines.append(
            f"| {r.group} | {r.scenario} | {r.gait_selection} | {'pass' if r.passed else 'FAIL'} "
            f"| {', '.join(r.reasons) or '—'} | {r.seeds} | {_rate(r)} "
            f"| {_histogram(r.failure_reasons_histogram)} | {fell} "
            f"| {r.simulated_s:.1f} / {r.duration_s:.0f} | {r.steps} "
            f"| {ankle} | {_figure(r.max_stance_ankle_demand_Nm)} "
            f"| {_figure(r.stance_ankle_saturated_fraction, percent=True)} "
            f"| {r.worst_speed_window or '—'} "
            f"| [plot]({r.scenario}/ankle_torque.png) |"
        )
    passed = sum(r.passed for r in rows)
    lines += ["", f"{passed} of {len(rows)} experiments pass."]
    lines += _montecarlo_lines(rows, seeds, perturbations, plots)
    if sweep is not None:
        lines += _push_lines(sweep)
    lines.append("")
    write_text_atomic(out_dir / "summary.md", "\n".join(lines))
    write_text_atomic(out_dir / "summary.json", json.dumps([asdict(r) for r in rows], indent=2))
