"""Wall time of one walking-controller tick over a simulated walk, and the real-time factor.

Runs the MuJoCo Cassie on flat ground with ``WalkingController`` (gaitlib.control) for a few
simulated seconds (or until it falls), times every ``step`` call with ``time.perf_counter`` and
reports the median and p99 tick time, split into launch (double-support weight shift) and
walking ticks, plus the real-time factor of simulation + control. The paper's budget is the
robot's 2 kHz loop: 500 µs per tick for everything.

Each tick is also timed in thread CPU time (``time.thread_time``): on a shared machine the wall
time's p99 is set by the scheduler (a tick preempted for a time slice takes ~4 ms), the CPU
time's by the code. ``--parts`` also times the tick's parts (state map, output dynamics, torque
solve, MPC, ...) and the simulator's side of a step (``mj_step``, reading the state, applying
the torques, the criteria recorder) in thread CPU time by wrapping them, which adds ~1 µs
per wrapped call. The CPU time of the whole run per simulated step is printed too (the
real-time factor's counterpart that a loaded machine does not change much).

Usage::

    python benchmarks/bench_controller.py [LIBRARY.h5] [--seconds 4] [--parts]

The library defaults to ``library/walking.h5`` (else the first ``library/*.h5``). The last
line printed is one JSON object (units in the keys).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np

from gaitlib.alip.mpc import AnkleTorqueMPC
from gaitlib.control.gaits import ControlDomain
from gaitlib.control.walking import WalkingController
from gaitlib.sim.recording import CriteriaRecorder
from gaitlib.sim.robot_io import RobotIO
from gaitlib.sim.runner import run_scenario
from gaitlib.sim.scenario import flat_ground
from gaitlib.sim.world import World

try:
    from gaitlib.sim.world import SurfaceProbe
except ImportError:  # before the runner's step loop was sped up (to time the old code)
    SurfaceProbe = None

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("library", nargs="?", type=Path, default=None)
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--parts", action="store_true", help="also time the tick's parts")
    args = parser.parse_args()
    library = args.library
    if library is None:
        shipped = ROOT / "library" / "walking.h5"
        files = [shipped] if shipped.is_file() else sorted((ROOT / "library").glob("*.h5"))
        if not files:
            raise SystemExit("no library given and none in library/; pass a library file")
        library = files[0]

    t0 = time.perf_counter()
    controller = WalkingController(library)
    load_s = time.perf_counter() - t0
    speed = next(iter(controller.gaits.values())).speed_mps
    launch, walking = ([], []), ([], [])  # (wall, CPU) times per tick
    step = controller.step

    def timed(state, t):
        start, start_cpu = time.perf_counter(), time.thread_time()
        torques = step(state, t)
        elapsed, elapsed_cpu = time.perf_counter() - start, time.thread_time() - start_cpu
        kind = launch if controller.status.mpc_status == "launch" else walking
        kind[0].append(elapsed)
        kind[1].append(elapsed_cpu)
        return torques

    controller.step = timed
    parts = time_parts(controller) if args.parts else None
    try:
        with tempfile.TemporaryDirectory() as tmp:
            scenario = flat_ground(args.seconds, speed, name="bench-controller-flat")
            cpu0 = time.process_time()
            metrics = run_scenario(scenario, controller, Path(tmp) / "out", plots=False)
            cpu_s = time.process_time() - cpu0
    finally:
        if parts is not None:
            parts.restore()

    def stats(samples: list[float]) -> tuple[float, float]:
        if not samples:
            return float("nan"), float("nan")
        us = np.array(samples) * 1e6
        return float(np.median(us)), float(np.percentile(us, 99))

    every = (launch[0] + walking[0], launch[1] + walking[1])
    launch_med, _ = stats(launch[0])
    walk_med, walk_p99 = stats(walking[0])
    all_med, all_p99 = stats(every[0])
    walk_cpu_med, walk_cpu_p99 = stats(walking[1])
    cpu_med, cpu_p99 = stats(every[1])
    print(f"library: {library}  (controller built in {load_s:.2f} s)")
    print(
        f"simulated {metrics['simulated_s']:.2f} s of {args.seconds:.2f} s; "
        f"fell: {metrics['fell']} {metrics['fall_reason'] or ''}; "
        f"steps: {controller.status.steps}; fallbacks: {controller.status.fallbacks}"
    )
    print()
    print(f"{'':<22}{'':>8}{'wall time':^26}{'CPU time':^26}")
    header = f"{'ticks':<22}{'count':>8}" + f"{'median [µs]':>14}{'p99 [µs]':>12}" * 2
    print(header)
    for name, (wall, cpu) in (
        ("launch (double sup.)", launch),
        ("walking", walking),
        ("all", every),
    ):
        row = f"{name:<22}{len(wall):>8}"
        for samples in (wall, cpu):
            med, p99 = stats(samples)
            row += f"{med:>14.1f}{p99:>12.1f}"
        print(row)
    if parts is not None:
        parts.report(len(every[0]))
    steps = max(len(every[0]), 1)
    print(
        f"\nper simulated step (everything): wall {1e6 * metrics['wall_time_s'] / steps:.1f} µs, "
        f"CPU {1e6 * cpu_s / steps:.1f} µs (the run's CPU, output files included)"
    )
    print(f"real-time factor (simulation + control): {metrics['real_time_factor']:.2f}")
    print(
        "budget: 500 µs per tick (2 kHz); targets (issue 16): median ≤ 100 µs (aim 50), "
        "p99 ≤ 250 µs, RTF ≥ 3, build ≤ 5 s"
    )
    print(
        json.dumps(
            {
                "library": str(library),
                "simulated_s": metrics["simulated_s"],
                "fell": metrics["fell"],
                "ticks": len(every[0]),
                "tick_median_us": all_med,
                "tick_p99_us": all_p99,
                "tick_cpu_median_us": cpu_med,
                "tick_cpu_p99_us": cpu_p99,
                "walking_tick_median_us": walk_med,
                "walking_tick_p99_us": walk_p99,
                "walking_tick_cpu_median_us": walk_cpu_med,
                "walking_tick_cpu_p99_us": walk_cpu_p99,
                "launch_tick_median_us": launch_med,
                "real_time_factor": metrics["real_time_factor"],
                "controller_build_s": load_s,
            }
        )
    )


class time_parts:  # noqa: N801 (used like a function; restore() undoes it)
    """Wrap the tick's parts with wall-clock timers (on the controller and its classes)."""

    def __init__(self, controller: WalkingController) -> None:
        self.samples: dict[str, list[float]] = defaultdict(list)
        self._undo = []
        self._wrap(controller.state_map, "design_state", "state map")
        self._wrap(controller.dynamics, "evaluate", "output dynamics (evaluate)")
        self._wrap(controller.dynamics, "solve_inputs", "torques (solve_inputs)")
        self._wrap(controller, "_alip", "ALIP state (_alip)")
        self._wrap(ControlDomain, "nominal", "gait nominal")
        self._wrap(controller.footholds, "apply", "footholds")
        self._wrap(controller.tracker, "torques", "output tracking (torques)")
        self._wrap(controller.heading, "correct", "heading")
        self._wrap(controller._curves.__class__, "at", "step targets (at)")
        tick_math = getattr(controller, "tick_math", None)  # since decision 0103
        if tick_math is not None:
            self._wrap(controller.footholds, "update", "footholds (update)")
            self._wrap(tick_math, "front", "targets, heading, ALIP (front)")
            self._wrap(tick_math, "torques", "footholds + tracking (torques)")
        self._wrap(AnkleTorqueMPC, "solve", "MPC solve")
        self._wrap(controller.double_support, "evaluate", "double-support dynamics")
        # The simulator's side of each 0.5 ms step (per step, not per tick of the controller).
        self._wrap(mujoco, "mj_step", "sim: mj_step")
        self._wrap(RobotIO, "read", "sim: RobotIO.read")
        self._wrap(RobotIO, "apply", "sim: RobotIO.apply")
        self._wrap(CriteriaRecorder, "contacts", "sim: recorder contacts")
        self._wrap(CriteriaRecorder, "sample", "sim: recorder sample")
        self._wrap(World, "surface_height_under", "sim: surface under the robot")
        if SurfaceProbe is not None:
            self._wrap(SurfaceProbe, "at", "sim: surface under the robot")
        self._wrap(World, "drive", "sim: drive the surfaces")

    def _wrap(self, owner, name: str, label: str, static: bool = False) -> None:
        original = owner.__dict__.get(name) if isinstance(owner, type | ModuleType) else None
        function = getattr(owner, name)
        record, clock = self.samples[label], time.thread_time

        def timed(*args, **kwargs):
            start = clock()
            result = function(*args, **kwargs)
            record.append(clock() - start)
            return result

        setattr(owner, name, staticmethod(timed) if static else timed)
        if isinstance(owner, type | ModuleType):
            self._undo.append(lambda: setattr(owner, name, original))
        else:
            self._undo.append(lambda: delattr(owner, name))

    def restore(self) -> None:
        for undo in reversed(self._undo):
            undo()
        self._undo.clear()

    def report(self, ticks: int) -> None:
        head = f"{'part, CPU time':<30}{'calls':>8}{'median [µs]':>14}{'p99 [µs]':>12}"
        print(f"\n{head}{'per tick':>10}")
        for label, samples in self.samples.items():
            if not samples:
                continue
            us = np.array(samples) * 1e6
            print(
                f"{label:<30}{len(us):>8}{np.median(us):>14.1f}{np.percentile(us, 99):>12.1f}"
                f"{us.sum() / ticks:>10.1f}"
            )


if __name__ == "__main__":
    main()
