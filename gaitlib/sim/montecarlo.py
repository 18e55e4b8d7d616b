"""Monte Carlo runs of the experiments table: N seeded runs per row, resumable, on Dask.

Seeds: seed 0 of a row is its **nominal** run, the scenario as written with the table's noise
seed (what ``gaitlib experiments`` without ``--seeds`` runs); seed ``s ≥ 1`` is the scenario
perturbed by :func:`gaitlib.sim.perturbation.sample_perturbation` for ``(row, s)`` (derivation
in :mod:`gaitlib.sim.perturbation`), its actuation delay applied by the runner. ``--seeds N``
runs seeds ``0 … N-1``, so a row's success rate counts its nominal run and ``N - 1`` draws.

Storage under the results folder: ``runs/<row>/seed_<s>.json`` is the run's **record** (schema
``gaitlib.sim.montecarlo_run`` version 1: the run key, the settings it hashes, the drawn
perturbation, the verdict and the run's metrics). It is written last and atomically
(:func:`gaitlib.cache.write_atomic`), so a record means a finished run. The run's own files go to
``<row>/`` for seed 0 (metrics, time series and plots, as without ``--seeds``) and to
``runs/<row>/seed_<s>/`` for the draws (``metrics.json``; ``timeseries.csv`` only when the run
failed, to keep a 20-seed table small).

Resume: the run key is the SHA-256 (:func:`gaitlib.cache.digest`) of the run's settings: row,
seed, the scenario file's SHA-256, the drawn perturbation, the noise seed, the controller and its
options, the robot model file's SHA-256 and the gait library's. A run whose record holds the same
key is not run again; change any of them and the run is redone. A change of gaitlib's own code is
not in the key: start a new results folder (or delete ``runs/``) after one.

Execution: :func:`run_jobs` runs in this process for one worker, else on Dask
(:func:`gaitlib.dask_cluster.dask_client`: a local cluster of ``workers`` processes, or a running
scheduler, the same code). A worker simulates into a temporary folder and returns the files'
bytes; this process writes them, so workers never write into the results folder (the gait
library and a ``--mjcf`` file must be readable at the same paths on the workers).
"""

from __future__ import annotations

import hashlib
import json
import secrets
import tempfile
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from gaitlib.cache import digest, write_atomic
from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.sim.perturbation import Perturbation, PerturbationRanges, sample_perturbation
from gaitlib.sim.proportion import wilson_interval
from gaitlib.sim.scenario import Scenario, load_scenario

__all__ = [
    "RECORD_SCHEMA",
    "RowStats",
    "RunJob",
    "make_jobs",
    "row_stats",
    "run_jobs",
]

RECORD_SCHEMA = "gaitlib.sim.montecarlo_run"
RECORD_VERSION = 1
REQUIRED_SUCCESS_RATE = 0.95  # issue 18: every paper row's success rate ≥ 95 %
RUN_ERROR = "run_error"  # failure reason of a run the simulation refused (message in the record)


@dataclass(frozen=True)
class RunJob:
    """One run: a row's scenario at one seed, ready for a worker.

    Attributes:
        row: Row name.
        seed: Monte Carlo seed (0: nominal).
        scenario: The scenario to run (perturbed for ``seed ≥ 1``).
        perturbation: The draw (``None`` for seed 0).
        noise_seed: Seed of the run's sensor noise.
        controller: Controller name; ``options`` apply to ``"walking"``.
        options: WalkingConfig sections (``gaitlib.sim.experiments.CONTROLLER_OPTIONS``).
        library: Gait library file.
        mjcf: The robot's MJCF (``None``: gaitlib's generated Cassie).
        settings: What the key hashes.
        key: The run key (hex SHA-256 of ``settings``).
    """

    row: str
    seed: int
    scenario: Scenario
    perturbation: Perturbation | None
    noise_seed: int
    controller: str
    options: dict
    library: Path | None
    mjcf: Path | None
    settings: dict
    key: str

    @property
    def folder(self) -> str:
        """The run's files, relative to the results folder."""
        return self.row if self.seed == 0 else f"runs/{self.row}/seed_{self.seed}"

    @property
    def record_path(self) -> str:
        return f"runs/{self.row}/seed_{self.seed}.json"

    @property
    def actuation_delay_s(self) -> float:
        return self.perturbation.actuation_delay_s if self.perturbation else 0.0


def file_sha256(path: Path | str) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_key(settings: dict) -> str:
    """The run key: :func:`gaitlib.cache.digest` of the settings as sorted-key JSON."""
    return digest(json.dumps(settings, sort_keys=True, allow_nan=False))


def make_jobs(
    rows: Sequence[tuple[str, Path, dict]],
    seeds: int,
    ranges: PerturbationRanges | None,
    *,
    controller: str,
    library: Path | str | None,
    mjcf: Path | str | None,
    noise_seed: int,
) -> list[RunJob]:
    """The runs of ``rows`` (name, scenario file, controller options) at seeds ``0 … seeds-1``.

    Raises:
        ConfigError: ``seeds < 1``, no ranges for ``seeds > 1``, or a draw the scenario refuses
            (the message names the row and seed).
        ScenarioError: a scenario file that does not load.
    """
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ConfigError("seeds", seeds, "an integer >= 1")
    if seeds > 1 and ranges is None:
        raise ConfigError("perturbations", None, "perturbation ranges for seeds > 1")
    if not rows:
        return []
    from gaitlib.sim.model import load_mujoco_model

    model_sha = load_mujoco_model(mjcf).sha256
    library_sha = file_sha256(library) if library is not None else None
    jobs = []
    for name, path, options in rows:
        base = load_scenario(path)
        scenario_sha = file_sha256(path)
        for seed in range(seeds):
            draw, scenario, noise = None, base, noise_seed
            if seed > 0:
                draw = sample_perturbation(ranges, name, seed, base.duration_s)
                try:
                    scenario = draw.apply(base)
                except ConfigError as err:
                    raise ConfigError(
                        f"perturbation of {name} seed {seed}: {err.field}",
                        err.value,
                        err.allowed,
                    ) from err
                noise = scenario.seed
            settings = {
                "row": name,
                "seed": seed,
                "scenario_sha256": scenario_sha,
                "perturbation": draw.to_dict() if draw else None,
                "noise_seed": noise,
                "controller": controller,
                "controller_options": options,
                "model_sha256": model_sha,
                "library_sha256": library_sha,
            }
            jobs.append(
                RunJob(
                    name,
                    seed,
                    scenario,
                    draw,
                    noise,
                    controller,
                    dict(options),
                    Path(library) if library is not None else None,
                    Path(mjcf) if mjcf is not None else None,
                    settings,
                    run_key(settings),
                )
            )
    return jobs


# --- on a worker ------------------------------------------------------------------------------
def execute(job: RunJob) -> dict:
    """Simulate ``job`` in a temporary folder; returns its metrics and files (name → bytes), or
    the message of an error the simulation raised (a :class:`GaitlibError`)."""
    from gaitlib.sim.model import load_mujoco_model
    from gaitlib.sim.runner import run_scenario

    with tempfile.TemporaryDirectory(prefix="gaitlib-run-") as tmp:
        try:
            cassie = load_mujoco_model(job.mjcf)
            controller = job.controller
            if job.options and controller == "walking" and job.library is not None:
                from gaitlib.control import WalkingConfig, WalkingController

                config = WalkingConfig.from_mapping(job.options)
                controller = WalkingController(job.library, config=config)
            metrics = run_scenario(
                job.scenario,
                controller,
                tmp,
                job.noise_seed,
                cassie=cassie,
                library=job.library,
                plots=job.seed == 0,
                actuation_delay_s=job.actuation_delay_s,
            )
        except GaitlibError as err:
            return {"metrics": None, "files": {}, "error": f"{type(err).__name__}: {err}"}
        keep = job.seed == 0 or not metrics.get("passed", False)
        files = {
            p.name: p.read_bytes()
            for p in sorted(Path(tmp).iterdir())
            if p.is_file() and (keep or p.name == "metrics.json")
        }
    return {"metrics": metrics, "files": files, "error": None}


# --- in this process --------------------------------------------------------------------------
def _write_bytes(path: Path, data: bytes) -> None:
    write_atomic(path, lambda f: f.write(data))


def store(out_dir: Path, job: RunJob, result: dict) -> dict:
    """Write a run's files, then its record (last, atomically); returns the record."""
    folder = out_dir / job.folder
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in result["files"].items():
        _write_bytes(folder / name, data)
    metrics = result["metrics"]
    error = result["error"]
    record = {
        "schema": RECORD_SCHEMA,
        "schema_version": RECORD_VERSION,
        "key": job.key,
        "row": job.row,
        "seed": job.seed,
        "settings": job.settings,
        "passed": bool(metrics and metrics.get("passed", False)),
        "failure_reasons": [RUN_ERROR] if error else list(metrics.get("failure_reasons", [])),
        "error": error,
        "simulated_s": float(metrics["simulated_s"]) if metrics else 0.0,
        "wall_time_s": float(metrics["wall_time_s"]) if metrics else 0.0,
        "metrics": metrics,
    }
    path = out_dir / job.record_path
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_bytes(path, (json.dumps(record, indent=1) + "\n").encode("utf-8"))
    return record


def finished_record(out_dir: Path, job: RunJob) -> dict | None:
    """The stored record of ``job`` when it holds the same key, else ``None``."""
    path = out_dir / job.record_path
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    same = (
        isinstance(record, dict)
        and record.get("schema") == RECORD_SCHEMA
        and record.get("schema_version") == RECORD_VERSION
        and record.get("key") == job.key
    )
    return record if same else None


OnRecord = Callable[[RunJob, dict, bool], None]


def run_jobs(
    out_dir: Path | str,
    jobs: Iterable[RunJob],
    on_record: OnRecord,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    on_error: Callable[[RunJob, str], None] | None = None,
) -> None:
    """Run every job not already finished; ``on_record(job, record, resumed)`` for each.

    Finished runs (a record with the job's key) are handed over first with ``resumed=True``.
    The rest run here (one worker or one run left, no scheduler) or on Dask, longest scenario
    first (a local cluster of at most one worker per run left); each record is written as its
    run arrives, so an interrupt keeps every finished run. A Dask task that dies (a lost
    worker) is passed to ``on_error`` and leaves no record.
    """
    out_dir = Path(out_dir)
    pending = []
    for job in jobs:
        record = finished_record(out_dir, job)
        if record is not None:
            on_record(job, record, True)
        else:
            pending.append(job)
    if not pending:
        return
    workers = min(workers, len(pending))  # no idle local workers
    if workers == 1 and scheduler is None:
        for job in pending:
            on_record(job, store(out_dir, job, execute(job)), False)
        return

    from distributed import as_completed

    from gaitlib.dask_cluster import dask_client

    token = secrets.token_hex(4)
    with dask_client(workers, scheduler) as client:
        futures = {}
        for job in pending:
            future = client.submit(
                execute,
                job,
                key=f"run-{job.key[:16]}-{token}",
                priority=round(job.scenario.duration_s * 1000),  # longest first
                pure=False,
            )
            futures[future] = job
        for future in as_completed(futures):
            job = futures[future]
            try:
                result = future.result()
            except Exception as err:  # the worker died or the task could not run
                if on_error is not None:
                    on_error(job, f"worker error: {type(err).__name__}: {err}")
                continue
            finally:
                future.release()
            on_record(job, store(out_dir, job, result), False)


# --- a row's statistics -----------------------------------------------------------------------
@dataclass(frozen=True)
class RowStats:
    """A row's runs.

    Attributes:
        seeds: Runs made.
        successes: Runs that passed.
        success_rate: ``successes / seeds``.
        interval_95: The 95 % Wilson interval of the success rate.
        failure_reasons: Runs failing with each reason (a run can have several).
    """

    seeds: int
    successes: int
    success_rate: float
    interval_95: tuple[float, float]
    failure_reasons: dict[str, int] = field(default_factory=dict)

    @property
    def meets_required_rate(self) -> bool:
        return self.success_rate >= REQUIRED_SUCCESS_RATE


def row_stats(records: Sequence[dict]) -> RowStats:
    """Success rate, its Wilson interval and the failure histogram of a row's records."""
    if not records:
        raise ConfigError("records", [], "at least one run")
    successes = sum(bool(r["passed"]) for r in records)
    reasons = Counter(reason for r in records for reason in r["failure_reasons"])
    return RowStats(
        seeds=len(records),
        successes=successes,
        success_rate=successes / len(records),
        interval_95=wilson_interval(successes, len(records)),
        failure_reasons=dict(sorted(reasons.items(), key=lambda kv: (-kv[1], kv[0]))),
    )
