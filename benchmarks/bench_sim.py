"""Real-time factor of the MuJoCo Cassie: physics alone, and the standing simulation end to end.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_sim.py [--seconds 10]

Prints a table, then one JSON object on the last line (units in the keys). The real-time factor
is simulated time / wall time (> 1 is faster than real time); 0.5 ms steps, one control tick each.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time

import mujoco

from gaitlib.sim.model import load_mujoco_model
from gaitlib.sim.runner import run_scenario
from gaitlib.sim.scenario import scenario_from_dict
from gaitlib.sim.world import World


def _scenario(seconds: float, belt: bool):
    surface = {"name": "ground", "kind": "ground", "start_x_m": -2.0, "length_m": 4.0}
    if belt:
        surface = {
            "name": "belt",
            "kind": "treadmill",
            "start_x_m": -2.0,
            "length_m": 4.0,
            "pivot": "center",
        }
    return scenario_from_dict(
        {"schema_version": 1, "name": "bench", "duration_s": seconds, "surfaces": [surface]}
    )


def physics_rtf(seconds: float) -> float:
    """mj_step only (zero torque from the standing keyframe, robot left to sag on the ground)."""
    cassie = load_mujoco_model()
    world = World(cassie, _scenario(seconds, belt=False))
    world.place_robot(cassie.standing_qpos)
    m, d = world.model, world.data
    n = int(seconds / m.opt.timestep)
    start = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return seconds / (time.perf_counter() - start)


def standing_rtf(seconds: float, belt: bool) -> float:
    """The runner with the standing controller (sensing, control, surfaces, bookkeeping)."""
    with tempfile.TemporaryDirectory() as out:
        metrics = run_scenario(_scenario(seconds, belt), "standing", out, plots=False)
    assert not metrics["fell"], metrics["fall_reason"]
    return float(metrics["real_time_factor"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per case")
    args = parser.parse_args()
    rows = {
        "physics_only_rtf": physics_rtf(args.seconds),
        "standing_flat_rtf": standing_rtf(args.seconds, belt=False),
        "standing_treadmill_rtf": standing_rtf(args.seconds, belt=True),
    }
    print(f"MuJoCo {mujoco.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(f"{'case':<28}{'real-time factor':>18}")
    labels = {
        "physics_only_rtf": "physics only (mj_step)",
        "standing_flat_rtf": "standing, flat ground",
        "standing_treadmill_rtf": "standing, treadmill world",
    }
    for key, value in rows.items():
        print(f"{labels[key]:<28}{value:>18.2f}")
    result = {
        "simulated_s_per_case": args.seconds,
        "timestep_s": 0.0005,
        "mujoco_version": mujoco.__version__,
    }
    result.update({key: round(value, 3) for key, value in rows.items()})
    print(json.dumps(result))


if __name__ == "__main__":
    main()
