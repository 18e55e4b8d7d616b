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
import math
from dataclasses import dataclass, field
from pathlib import Path

from gaitlib.sim.errors import SimulationError
from gaitlib.sim.montecarlo import REQUIRED_SUCCESS_RATE, make_jobs, row_stats, run_jobs
from gaitlib.sim.perturbation import load_perturbation_ranges
from gaitlib.sim.pushes import PushSweepConfig, largest_survived_push
from gaitlib.sim.runner import write_text_atomic
from gaitlib.sim.scenario import load_scenario
from gaitlib.sim.summary import PUSH_SCENARIO
from gaitlib.sim.summary import write_summary as _write_summary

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


def default_scenario_dir() -> Path:
    """The shipped scenarios (:mod:`gaitlib.resources`: in the package, else the checkout's)."""
    from gaitlib.resources import Kind, data_dir

    return data_dir(Kind.SCENARIOS)


def default_perturbations() -> Path:
    """The shipped Monte Carlo ranges, ``recipes/experiments/perturbations.toml`` (a folder of
    its own: not a build recipe, so ``gaitlib list recipes`` does not show it)."""
    from gaitlib.resources import Kind, data_dir

    return data_dir(Kind.RECIPES) / "experiments" / "perturbations.toml"


@dataclass(frozen=True)
class ExperimentRow:
    """One row of the summary.

    Attributes:
        passed: Every criterion holds.
        reasons: Failure codes (``left_surface``, ``speed_tracking``, …), empty on a pass.
        criteria: Per criterion ``"pass"``, ``"FAIL"``, or ``"… (not measured)"``.
        ankle_within_band: Fraction of stance time the stance-ankle demand is within the band
            (``None``: no stance time).
        max_stance_ankle_demand_Nm: Peak stance-ankle demand before any clip [N·m].
        stance_ankle_saturated_fraction: Fraction of stance time the demand is at or beyond
            the band, where the clipped command sits on the bound.
        worst_speed_window: The steady window with the largest RMS speed error over its
            limit: ``"rms/limit m/s at v m/s"`` (``None``: no window evaluated).
        seeds: Runs made (seed 0 the nominal run the columns above describe, then the draws).
        successes: Runs that passed.
        success_rate: ``successes / seeds``.
        success_interval_95: Its 95 % Wilson interval ``[low, high]``.
        failure_reasons_histogram: Runs failing with each reason.
        meets_required_rate: ``success_rate`` ≥ 95 % (the issue's goal for a paper row).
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
    max_stance_ankle_demand_Nm: float | None = None
    stance_ankle_saturated_fraction: float | None = None
    worst_speed_window: str | None = None
    seeds: int = 1
    successes: int = 0
    success_rate: float = 0.0
    success_interval_95: list[float] = field(default_factory=lambda: [0.0, 1.0])
    failure_reasons_histogram: dict[str, int] = field(default_factory=dict)
    meets_required_rate: bool = False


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


def _row(e: Experiment, metrics: dict, records: list[dict]) -> ExperimentRow:
    """The summary row of ``e``: the nominal run's columns, the statistics of all its runs."""
    cells, ankle, worst = _criteria_cells(metrics)
    stats = row_stats(records)
    return ExperimentRow(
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
        max_stance_ankle_demand_Nm=metrics.get("max_stance_ankle_demand_Nm"),
        stance_ankle_saturated_fraction=metrics.get("stance_ankle_saturated_fraction"),
        worst_speed_window=worst,
        seeds=stats.seeds,
        successes=stats.successes,
        success_rate=stats.success_rate,
        success_interval_95=list(stats.interval_95),
        failure_reasons_histogram=stats.failure_reasons,
        meets_required_rate=stats.meets_required_rate,
    )


def _run_summary(record: dict) -> dict:
    """One line of ``runs.json``: a run's verdict and its draw."""
    draw = record["settings"]["perturbation"]
    # Pushes that started before the run ended (one drawn after a fall never happened).
    pushes = [p for p in (draw["pushes"] if draw else []) if p[0] < record["simulated_s"]]
    return {
        "row": record["row"],
        "seed": record["seed"],
        "key": record["key"],
        "passed": record["passed"],
        "failure_reasons": record["failure_reasons"],
        "error": record["error"],
        "simulated_s": record["simulated_s"],
        "wall_time_s": record["wall_time_s"],
        "largest_push_N": max((math.hypot(p[2], p[3]) for p in pushes), default=0.0),
        "perturbation": draw,
    }


def run_experiments(
    out_dir: Path | str,
    library: Path | str | None,
    *,
    names: tuple[str, ...] | None = None,
    scenario_dir: Path | str | None = None,
    controller: str = "walking",
    seed: int = 0,
    seeds: int = 1,
    perturbations: Path | str | None = None,
    pushes: bool = False,
    push_config: PushSweepConfig | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    mjcf: Path | str | None = None,
    log=print,
) -> list[ExperimentRow]:
    """Run the experiments and write ``summary.md`` and ``summary.json`` into ``out_dir``.

    Each row runs ``seeds`` times (:mod:`gaitlib.sim.montecarlo`: seed 0 nominal, the others
    perturbed); finished runs in ``out_dir`` with the same settings are kept, not re-run.

    Args:
        out_dir: Output folder; one sub-folder per row (``paper/…`` for the paper's), the Monte
            Carlo records in ``runs/``.
        library: Gait library for the controller (``None`` for one that needs none).
        names: Row names to run (default: all of :data:`PAPER_EXPERIMENTS`).
        scenario_dir: Where the scenario files are (default ``recipes/scenarios``).
        controller: Controller name; the rows' settings apply to ``"walking"`` only.
        seed: Noise seed of every nominal run (seed 0; reproducible).
        seeds: Runs per row (≥ 1).
        perturbations: Ranges of the draws (default: the shipped ``perturbations.toml``).
        pushes: Also run the push sweep on ``robust_pushes.toml`` (21 runs of ~12 s with the
            defaults) and add its table to ``summary.md``.
        push_config: Settings of the push sweep (default
            :class:`~gaitlib.sim.pushes.PushSweepConfig`).
        workers: Runs simulated at once: 1 in this process, more on a local Dask cluster.
        scheduler: A running Dask scheduler's address instead of a local cluster.
        mjcf: A user's Agility-style MJCF instead of gaitlib's generated Cassie.
        log: Progress printer: one line per run, ``[i/n] <row> seed <s>: pass|FAIL …``.

    Raises:
        SimulationError: a run did not finish (a lost Dask worker; the finished runs are kept,
            run again to resume), or with ``pushes``, the robot falls without a push.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    folder = Path(scenario_dir) if scenario_dir is not None else default_scenario_dir()
    chosen = [e for e in PAPER_EXPERIMENTS if names is None or e.name in names]
    ranges_path = Path(perturbations) if perturbations is not None else default_perturbations()
    ranges = load_perturbation_ranges(ranges_path) if seeds > 1 else None
    rows_in = [
        (e.name, folder / f"{e.scenario}.toml", dict(CONTROLLER_OPTIONS[e.controller]))
        for e in chosen
    ]
    jobs = make_jobs(
        rows_in, seeds, ranges, controller=controller, library=library, mjcf=mjcf, noise_seed=seed
    )
    records: dict[tuple[str, int], dict] = {}
    errors: list[str] = []

    def on_record(job, record, resumed) -> None:
        records[job.row, job.seed] = record
        verdict = "pass" if record["passed"] else "FAIL " + ", ".join(record["failure_reasons"])
        kept = " (finished before, kept)" if resumed else ""
        log(
            f"[{len(records) + len(errors)}/{len(jobs)}] {job.row} seed {job.seed}: {verdict}{kept}"
        )

    def on_error(job, message) -> None:
        errors.append(f"{job.row} seed {job.seed}: {message}")
        log(f"[{len(records) + len(errors)}/{len(jobs)}] {job.row} seed {job.seed}: {message}")

    run_jobs(out_dir, jobs, on_record, workers=workers, scheduler=scheduler, on_error=on_error)
    if errors:
        raise SimulationError(
            f"{len(errors)} of {len(jobs)} runs did not finish ({errors[0]}); the finished runs "
            f"are kept in {out_dir}/runs: run the same command again to resume"
        )
    rows = []
    for e in chosen:
        mine = [records[e.name, s] for s in range(seeds)]
        if mine[0]["metrics"] is None:
            raise SimulationError(f"{e.name}: the nominal run failed: {mine[0]['error']}")
        rows.append(_row(e, mine[0]["metrics"], mine))
    runs = [_run_summary(records[job.row, job.seed]) for job in jobs]
    shown = ranges_path.name if seeds > 1 else None
    summary = dict(seeds=seeds, perturbations=shown, runs=runs if seeds > 1 else None)
    _write_summary(out_dir, rows, library, seed, mjcf=mjcf, **summary)  # kept if pushes fail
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
        _write_summary(out_dir, rows, library, seed, sweep, mjcf=mjcf, **summary)
    return rows


__all__ = [
    "CONTROLLER_OPTIONS",
    "PAPER_EXPERIMENTS",
    "PUSH_SCENARIO",
    "REQUIRED_SUCCESS_RATE",
    "Experiment",
    "ExperimentRow",
    "default_perturbations",
    "default_scenario_dir",
    "run_experiments",
]
