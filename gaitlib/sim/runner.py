"""Run a scenario with a controller and write its metrics, time series and plots.

:func:`run_scenario` is the library entry point; :func:`simulate` is what the command line
calls (scenario file in, output folder out). Each control tick is one 0.5 ms MuJoCo step: the
controller reads a :class:`~gaitlib.control.interface.RobotState` (with the scenario's sensor
noise) and returns motor torques, the moving surfaces are driven, pushes are applied and the
world steps.

A fall ends the run: the pelvis lower than 0.55 m above the surface under it, tilted more than
40° from the vertical, or any contact between a surface and a robot body other than the two
feet (the thresholds of :class:`gaitlib.sim.criteria.Thresholds`). What the pass criteria need
is recorded along the way (:mod:`gaitlib.sim.recording`) and their verdict goes into the
metrics.

Outputs in ``out_dir``: ``metrics.json`` (schema ``gaitlib.sim.metrics`` version 1, keys with
units; see ``docs/simulation.md``), ``timeseries.csv`` (100 Hz), ``pelvis.png``,
``ankle_torque.png``, ``surfaces.png`` and, when asked and possible, ``video.mp4``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from gaitlib.cache import write_atomic
from gaitlib.control.interface import Controller
from gaitlib.sim.actuation import ActuationDelay
from gaitlib.sim.criteria import Thresholds, evaluate
from gaitlib.sim.errors import SimulationError
from gaitlib.sim.model import MujocoCassie, load_mujoco_model
from gaitlib.sim.names import SIDES, TOE_MOTORS
from gaitlib.sim.pose import connect_errors
from gaitlib.sim.recording import (
    CriteriaRecorder,
    pelvis_tilt_rad,
    speed_along_heading,
    stance_ankle_demand,
)
from gaitlib.sim.robot_io import RobotIO
from gaitlib.sim.scenario import Scenario, load_scenario
from gaitlib.sim.video import OffscreenVideo
from gaitlib.sim.world import SurfaceProbe, World

METRICS_SCHEMA = "gaitlib.sim.metrics"
METRICS_VERSION = 1  # "passed", "failure_reasons", "criteria" added; no key changed meaning
THRESHOLDS = Thresholds()
FALL_HEIGHT_M = THRESHOLDS.min_pelvis_height_m
FALL_TILT_RAD = math.radians(THRESHOLDS.max_pelvis_tilt_deg)
ANKLE_TORQUE_BAND_NM = THRESHOLDS.ankle_band_Nm  # the paper's MPC bound on the stance ankle
LOG_HZ = 100.0
SPEED_WINDOW_S = 1.0  # averaging window of the speed error


# --- controllers by name ----------------------------------------------------------------------
def _standing(cassie: MujocoCassie, library: Path | None) -> Controller:
    from gaitlib.sim.standing import StandingController

    if library is not None:
        raise SimulationError("controller 'standing' takes no gait library; leave --library out")
    return StandingController(cassie)


def _walking(cassie: MujocoCassie, library: Path | None) -> Controller:
    from gaitlib.control.walking import WalkingController

    if library is None:
        raise SimulationError("controller 'walking' needs a gait library; pass --library FILE")
    return WalkingController(library)


CONTROLLERS: dict[str, Callable[[MujocoCassie, Path | None], Controller]] = {
    "standing": _standing,
    "walking": _walking,
}


def make_controller(
    name: str, cassie: MujocoCassie, library: Path | str | None = None
) -> Controller:
    """A controller by name (see :data:`CONTROLLERS`) for ``cassie``.

    Raises:
        SimulationError: the name is unknown (the message lists the known ones).
    """
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise SimulationError(
            f"unknown controller {name!r}; available: {', '.join(sorted(CONTROLLERS))}"
        ) from None
    return factory(cassie, Path(library) if library is not None else None)


# --- sensing: the robot interface (gaitlib.sim.robot_io) -----------------------------------
# --- bookkeeping --------------------------------------------------------------------------------
@dataclass
class _Log:
    """Time series at :data:`LOG_HZ` and running maxima."""

    rows: list[list[float]] = field(default_factory=list)
    max_joint_torque: dict[str, float] = field(default_factory=dict)
    max_stance_ankle: dict[str, float] = field(default_factory=lambda: dict.fromkeys(SIDES, 0.0))
    distance: dict[str, float] = field(default_factory=dict)
    time_on: dict[str, float] = field(default_factory=dict)
    touchdowns: dict[str, int] = field(default_factory=dict)  # by side, from the recorder
    max_connect_error_m: float = 0.0


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` with :func:`gaitlib.cache.write_atomic` (no
    half-written file on failure)."""
    write_atomic(path, lambda f: f.write(text.encode("utf-8")))


def _write_json(path: Path, payload: dict) -> None:
    write_text_atomic(path, json.dumps(payload, indent=2, sort_keys=False) + "\n")


# --- the run --------------------------------------------------------------------------------
_COLUMNS = [
    "t_s",
    "pelvis_x_m",
    "pelvis_y_m",
    "pelvis_height_above_surface_m",
    "pelvis_speed_x_mps",
    "pelvis_speed_rel_surface_mps",
    "commanded_speed_mps",
    "left_ankle_torque_Nm",
    "right_ankle_torque_Nm",
    "left_contact",
    "right_contact",
    "max_connect_error_m",
]


def run_scenario(
    scenario: Scenario,
    controller: Controller | str,
    out_dir: Path | str,
    seed: int | None = None,
    *,
    cassie: MujocoCassie | None = None,
    library: Path | str | None = None,
    render: bool = False,
    plots: bool = True,
    extra_bodies: Callable[[mujoco.MjSpec], None] | None = None,
    actuation_delay_s: float = 0.0,
) -> dict:
    """Simulate ``scenario`` with ``controller`` and write the outputs into ``out_dir``.

    Args:
        scenario: A validated scenario.
        controller: A :class:`~gaitlib.control.interface.Controller` or a name from
            :data:`CONTROLLERS` (built for ``cassie`` with ``library``).
        out_dir: Output folder (created).
        seed: Seed of the sensor noise; ``None`` uses the scenario's.
        cassie: The robot (default: gaitlib's generated model).
        library: Gait library for a named controller that needs one.
        render: Also write ``video.mp4`` if an offscreen GL context and an encoder exist.
        plots: Write the PNG plots.
        extra_bodies: Called with the world spec before compiling (tests add objects).
        actuation_delay_s: The motor commands reach the motors this late [s]
            (:class:`~gaitlib.sim.actuation.ActuationDelay`, a sub-step delay).

    Returns:
        The metrics, as written to ``metrics.json``.

    Raises:
        SimulationError: bad controller output or an unknown controller name.
    """
    cassie = cassie or load_mujoco_model()
    if isinstance(controller, str):
        controller_name = controller
        controller = make_controller(controller, cassie, library)
    else:
        controller_name = type(controller).__name__
    seed = scenario.seed if seed is None else int(seed)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    world = World(cassie, scenario, extra_bodies)
    m, d = world.model, world.data
    world.place_robot(cassie.standing_qpos)
    rng = np.random.default_rng(seed)
    sensors = RobotIO(world, cassie, scenario.noise, rng)  # Agility's conventions
    delay = ActuationDelay(actuation_delay_s, float(m.opt.timestep), m.nu)
    actuators = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i): i for i in range(m.nu)}
    low = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 0], -np.inf)
    high = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 1], np.inf)
    recorder = CriteriaRecorder(world, scenario, list(actuators), np.maximum(-low, high))
    heading_rad = math.radians(scenario.robot.start_heading_deg)
    gantry = scenario.gantry
    gear = m.actuator_gear[:, 0].copy()
    toe = {side: actuators[name] for side, name in zip(SIDES, TOE_MOTORS, strict=True)}
    set_command = getattr(controller, "set_command", None)

    dt = float(m.opt.timestep)
    n_steps = round(scenario.duration_s / dt)
    log_every = max(1, round(1.0 / (LOG_HZ * dt)))
    log = _Log()
    fall: dict | None = None
    video = OffscreenVideo(world, out_dir / "video.mp4") if render else None

    forced = bool(scenario.pushes) or gantry is not None  # else nothing sets xfrc_applied
    under = SurfaceProbe(world)
    max_joint_torque = np.zeros(m.nu)  # running max of |gear · actuator_force|
    qpos, qvel, force = d.qpos, d.qvel, d.actuator_force  # views: MjData makes one per access
    controller.reset(sensors.read())
    wall0 = time.perf_counter()
    step = 0
    for step in range(n_steps):
        t = d.time
        if set_command is not None:
            set_command(scenario.robot.speed_profile_mps.value(t))
        torques = controller.step(sensors.read(), t)
        sensors.apply(torques)
        delay.apply(d.ctrl)
        if forced:
            d.xfrc_applied[world.pelvis, :3] = 0.0
            for push in scenario.pushes:
                if push.active(t):
                    d.xfrc_applied[world.pelvis, :3] += push.force_N
            if gantry is not None:
                d.xfrc_applied[world.pelvis, 0] += gantry.force_x_N(float(d.qpos[0]))
        world.drive(t)
        mujoco.mj_step(m, d)

        # --- bookkeeping after the step ---
        t = d.time
        x, y, z = qpos[0:3].tolist()
        height, surface, slope, v_surface = under.at(x, t)
        v_rel = speed_along_heading(qvel[0:3], v_surface, slope, heading_rad)  # as commanded
        log.distance[surface.name] = log.distance.get(surface.name, 0.0) + v_rel * dt
        log.time_on[surface.name] = log.time_on.get(surface.name, 0.0) + dt
        joint_torque = gear * force
        np.fmax(max_joint_torque, np.abs(joint_torque), out=max_joint_torque)  # NaN: kept
        feet, bad = recorder.contacts(d, t)
        for side in SIDES:
            if feet[side]:
                log.max_stance_ankle[side] = max(
                    log.max_stance_ankle[side], abs(float(joint_torque[toe[side]]))
                )
        pelvis_height = z - height
        # Sampled at the log rate, and at the step that ends the run (a pelvis drop is seen).
        tilt = 0.0
        if step % log_every == 0 or pelvis_height < FALL_HEIGHT_M:
            tilt = pelvis_tilt_rad(d.qpos[3:7])
            recorder.sample(
                t,
                height_m=pelvis_height,
                quat_wxyz=d.qpos[3:7],
                lateral_m=abs(y) - 0.5 * surface.width_m,
                speed_rel_mps=v_rel,
                command_mps=scenario.robot.speed_profile_mps.value(t),
                feet=feet,
                toe_torque_Nm={side: float(joint_torque[toe[side]]) for side in SIDES},
                demand=stance_ankle_demand(controller),
                requested=torques,
            )
        if step % log_every == 0:
            connect = float(connect_errors(m, d).max()) if m.neq else 0.0
            log.max_connect_error_m = max(log.max_connect_error_m, connect)
            log.rows.append(
                [
                    t,
                    x,
                    y,
                    pelvis_height,
                    float(d.qvel[0]),
                    v_rel,
                    scenario.robot.speed_profile_mps.value(t),
                    float(joint_torque[toe["left"]]),
                    float(joint_torque[toe["right"]]),
                    float(feet["left"]),
                    float(feet["right"]),
                    connect,
                ]
            )
        if video is not None:
            video.maybe_capture(t)
        if pelvis_height < FALL_HEIGHT_M:
            fall = {
                "time_s": t,
                "reason": f"pelvis {pelvis_height:.3f} m above {surface.name} "
                f"(< {FALL_HEIGHT_M} m)",
            }
        elif bad is not None:
            fall = {"time_s": t, "reason": f"{bad} touched the ground"}
        elif tilt > FALL_TILT_RAD:
            fall = {
                "time_s": t,
                "reason": f"pelvis tilted {math.degrees(tilt):.0f}° "
                f"(> {THRESHOLDS.max_pelvis_tilt_deg:g}°)",
            }
        if fall is not None:
            break
    wall = time.perf_counter() - wall0
    simulated = (step + 1) * dt
    if n_steps:
        log.max_joint_torque = dict(zip(actuators, max_joint_torque.tolist(), strict=True))

    log.touchdowns = recorder.touchdowns_by_side()
    metrics = _metrics(scenario, cassie, controller_name, seed, log, fall, simulated, wall, dt)
    verdict = evaluate(recorder.run_log(scenario, simulated), THRESHOLDS)
    metrics["passed"] = verdict.passed
    metrics["failure_reasons"] = verdict.reasons
    metrics["criteria"] = verdict.to_dict()["criteria"]
    metrics.update(_ankle_demand_metrics(metrics["criteria"].get("ankle_torque", {})))
    metrics["actuation_delay_s"] = delay.delay_s
    metrics["video"] = (
        video.finish() if video is not None else {"written": False, "reason": "not requested"}
    )
    _write_csv(out_dir / "timeseries.csv", log.rows)
    if plots:
        from gaitlib.sim.plots import write_plots

        metrics["plots"] = write_plots(
            out_dir, np.array(log.rows), _COLUMNS, scenario, ANKLE_TORQUE_BAND_NM
        )
    _write_json(out_dir / "metrics.json", metrics)
    return metrics


def _speed_error(rows: np.ndarray, dt_log: float) -> float:
    """Mean |window-averaged speed relative to the surface − command| [m/s]."""
    if rows.size == 0:
        return 0.0
    v_rel, cmd = (
        rows[:, _COLUMNS.index("pelvis_speed_rel_surface_mps")],
        rows[:, _COLUMNS.index("commanded_speed_mps")],
    )
    n = max(1, min(round(SPEED_WINDOW_S / dt_log), len(v_rel)))
    kernel = np.ones(n)
    # Centred moving average; near the ends it averages the samples that exist.
    averaged = np.convolve(v_rel, kernel, mode="same") / np.convolve(
        np.ones_like(v_rel), kernel, mode="same"
    )
    return float(np.mean(np.abs(averaged - cmd)))


_CHECKOUT = Path(__file__).resolve().parents[2]


def _shown(path) -> str:
    """A path as the metrics record it: relative to the source checkout when inside it (so
    that results committed under docs/ do not name the machine that ran them), else as is."""
    try:
        return Path(path).resolve().relative_to(_CHECKOUT).as_posix()
    except ValueError:
        return str(path)


def _metrics(scenario, cassie, controller_name, seed, log, fall, simulated, wall, dt) -> dict:
    rows = np.array(log.rows) if log.rows else np.zeros((0, len(_COLUMNS)))
    return {
        "schema": METRICS_SCHEMA,
        "schema_version": METRICS_VERSION,
        "scenario": scenario.name,
        "scenario_file": _shown(scenario.path) if scenario.path else None,
        "controller": controller_name,
        "seed": seed,
        "model": {
            "source": _shown(cassie.source),
            "generated": cassie.generated,
            "sha256": cassie.sha256,
            "timestep_s": dt,
            "mass_scale": scenario.model.mass_scale,
            "spring_stiffness_scale": scenario.model.spring_stiffness_scale,
        },
        "duration_s": scenario.duration_s,
        "simulated_s": simulated,
        "fell": fall is not None,
        "fall_time_s": fall["time_s"] if fall else None,
        "fall_reason": fall["reason"] if fall else None,
        "distance_rel_surface_m": {k: round(v, 6) for k, v in log.distance.items()},
        "time_on_surface_s": {k: round(v, 6) for k, v in log.time_on.items()},
        "mean_speed_error_mps": _speed_error(rows, 1.0 / LOG_HZ),
        "steps_taken": int(sum(log.touchdowns.values())),
        "steps_taken_by_side": dict(log.touchdowns),
        "max_stance_ankle_torque_Nm": max(log.max_stance_ankle.values()),
        "max_stance_ankle_torque_by_side_Nm": dict(log.max_stance_ankle),
        "ankle_torque_band_Nm": ANKLE_TORQUE_BAND_NM,
        "max_joint_torque_Nm": dict(log.max_joint_torque),
        "max_connect_error_m": log.max_connect_error_m,
        "real_time_factor": simulated / wall if wall > 0 else None,
        "wall_time_s": wall,
    }


def _ankle_demand_metrics(ankle: dict) -> dict[str, object]:
    """The stance-ankle demand before any clip, overall and per side, as top-level metrics
    (the ankle criterion's figures; ``None`` where a side never stood)."""
    by_side = {side: figures or {} for side, figures in ankle.get("by_side", {}).items()}
    peak, saturated = "max_stance_ankle_demand_Nm", "stance_ankle_saturated_fraction"
    return {
        peak: ankle.get(peak),
        "max_stance_ankle_demand_by_side_Nm": {k: f.get(peak) for k, f in by_side.items()},
        saturated: ankle.get(saturated),
        "stance_ankle_saturated_fraction_by_side": {
            k: f.get(saturated) for k, f in by_side.items()
        },
    }


def _write_csv(path: Path, rows: list[list[float]]) -> None:
    text = io.StringIO(newline="")
    writer = csv.writer(text)
    writer.writerow(_COLUMNS)
    writer.writerows([f"{v:.6g}" for v in row] for row in rows)
    write_text_atomic(path, text.getvalue())


def simulate(
    scenario_path: Path | str,
    library: Path | str | None = None,
    mjcf: Path | str | None = None,
    controller: str = "standing",
    out_dir: Path | str = "sim_out",
    seed: int | None = None,
    render: bool = False,
) -> dict:
    """Run one scenario file: the function behind ``gaitlib simulate``.

    Args:
        scenario_path: Scenario TOML file.
        library: Gait library for the walking controller (not used by ``standing``).
        mjcf: A user's Agility-style MJCF instead of gaitlib's generated Cassie.
        controller: Controller name (:data:`CONTROLLERS`).
        out_dir: Output folder.
        seed: Noise seed; ``None`` uses the scenario's.
        render: Also try to write ``video.mp4``.

    Returns:
        The metrics written to ``out_dir/metrics.json``.

    Raises:
        ScenarioError, ModelError, SimulationError: bad scenario, model or controller.
    """
    scenario = load_scenario(scenario_path)
    cassie = load_mujoco_model(mjcf)
    return run_scenario(
        scenario, controller, out_dir, seed, cassie=cassie, library=library, render=render
    )
