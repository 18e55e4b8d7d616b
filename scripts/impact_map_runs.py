"""Decision 0303's runs: the MPC's horizon and impact map, side by side on a few rows.

Runs each row under the three ankle settings (one-step; two-step with the reduced impact
map; two-step with the full-order one) through gaitlib's Monte Carlo machinery (seed 0
nominal, seeds 1… perturbed by ``recipes/experiments/perturbations.toml``), one process, and
prints per row and setting: passed runs, falls, the largest stance-ankle demand before the
clip, the worst share of stance within ±23 N·m, and (from seed 0's ``timeseries.csv``) the
share of foot-down time with the applied toe torque at the ±23 N·m bound and the mean
touchdown peak of that torque.

    PYTHONPATH=. python scripts/impact_map_runs.py --out /tmp/impact_runs \\
        --rows treadmill_flat_2.0mps treadmill_incline_8deg_2.0mps --seeds 2 [--mjcf FILE]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from gaitlib.sim.experiments import (
    CONTROLLER_OPTIONS,
    PAPER_EXPERIMENTS,
    default_perturbations,
    default_scenario_dir,
)
from gaitlib.sim.montecarlo import finished_record, make_jobs, run_jobs
from gaitlib.sim.perturbation import load_perturbation_ranges

LIBRARY = Path(__file__).resolve().parents[1] / "library" / "walking.h5"

SETTINGS = {
    "one_step": {"horizon_steps": 1},
    "two_step_reduced": {"horizon_steps": 2, "impact_map": "reduced"},
    "two_step_full_order": {"horizon_steps": 2, "impact_map": "full_order"},
}
BOUND_NM = 23.0


def at_bound_share(timeseries: Path) -> float:
    """Share of foot-down samples whose stance toe torque is at ±23 N·m (both feet)."""
    with timeseries.open() as f:
        rows = list(csv.DictReader(f))
    down = at = 0
    for row in rows:
        for side in ("left", "right"):
            if float(row[f"{side}_contact"]) > 0.5:
                down += 1
                at += abs(float(row[f"{side}_ankle_torque_Nm"])) >= BOUND_NM - 1e-6
    return at / down if down else float("nan")


def touchdown_peak(timeseries: Path, window_s: float = 0.1) -> float:
    """Mean over touchdowns of the largest |stance toe torque| in the first ``window_s`` of
    the new stance (the spikes the paper's full-order impact map was for) [N·m]."""
    with timeseries.open() as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    peaks = []
    for side in ("left", "right"):
        down = np.array([float(r[f"{side}_contact"]) > 0.5 for r in rows])
        torque = np.abs([float(r[f"{side}_ankle_torque_Nm"]) for r in rows])
        for i in np.flatnonzero(down[1:] & ~down[:-1]) + 1:
            window = (t >= t[i]) & (t < t[i] + window_s) & down
            peaks.append(float(torque[window].max()))
    return float(np.mean(peaks)) if peaks else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--rows", nargs="+", required=True)
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--mjcf", default=None)
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS))
    parser.add_argument("--report-only", action="store_true", help="do not simulate")
    args = parser.parse_args()
    library = LIBRARY
    by_name = {e.scenario: e for e in PAPER_EXPERIMENTS}
    folder = default_scenario_dir()
    ranges = load_perturbation_ranges(default_perturbations()) if args.seeds > 1 else None
    results = {}
    for setting in args.settings:
        rows = []
        for row in args.rows:
            base = by_name.get(row)
            options = dict(CONTROLLER_OPTIONS[base.controller]) if base else {}
            options["ankle"] = {"mpc": SETTINGS[setting]}
            rows.append((row, folder / f"{row}.toml", options))
        jobs = make_jobs(
            rows, args.seeds, ranges, controller="walking", library=library, mjcf=args.mjcf,
            noise_seed=0,
        )  # fmt: skip
        out = args.out / setting
        records: dict[str, list] = {}
        if args.report_only:
            for job in jobs:
                record = finished_record(out, job)
                if record is not None:
                    records.setdefault(job.row, []).append(record)
        else:
            run_jobs(
                out,
                jobs,
                lambda job, rec, _r, seen=records: seen.setdefault(job.row, []).append(rec),
            )
        results[setting] = records
    for row in args.rows:
        for setting in args.settings:
            recs = results[setting].get(row, [])
            metrics = [r.get("metrics") or {} for r in recs]
            ankle = [m.get("criteria", {}).get("ankle_torque", {}) for m in metrics]
            ts = args.out / setting / row / "timeseries.csv"
            share = at_bound_share(ts) if ts.exists() else float("nan")
            peak = touchdown_peak(ts) if ts.exists() else float("nan")
            print(
                json.dumps(
                    {
                        "row": row,
                        "setting": setting,
                        "runs": len(recs),
                        "passed": sum(bool(m.get("passed")) for m in metrics),
                        "falls": [m.get("fall_time_s") for m in metrics if m.get("fell")],
                        "max_demand_Nm": max(
                            (a.get("max_abs_Nm", np.nan) for a in ankle), default=np.nan
                        ),
                        "min_within_band": min(
                            (a.get("fraction_within_band", np.nan) for a in ankle), default=np.nan
                        ),
                        "seed0_at_bound": share,
                        "seed0_touchdown_peak_Nm": peak,
                        "reasons": sorted(
                            {x for m in metrics for x in m.get("failure_reasons", [])}
                        ),
                    }
                )
            )


if __name__ == "__main__":
    main()
