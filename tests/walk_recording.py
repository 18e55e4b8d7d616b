"""A recorded walk of the controller: every state it was handed and every torque it returned.

``tests/control/data/flat_walk.npz`` holds 2 s of the walking controller (default settings,
``library/walking.h5``) on the flat ground of ``benchmarks/bench_controller.py`` at the
gait's speed: the launch, then three steps. The states are stored in single precision (the
file is ~1 MB; the motor readings, which the controller does not read, are left out)
and the torques are those the controller returned for the stored states, in double precision.
``tests/control/test_walk_recorded.py`` hands the same states to today's controller and
requires the same torques, tick by tick: a speed-up of the tick must not change what the
controller does. When a change of behaviour is intended, re-record (and say so in the
commit)::

    PYTHONPATH=. python tests/walk_recording.py
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

import numpy as np

from gaitlib.control.interface import RobotState

HERE = Path(__file__).resolve().parent
RECORDING = HERE / "control" / "data" / "flat_walk.npz"
LIBRARY = HERE.parent / "library" / "walking.h5"
DURATION_S = 2.0


def library_digest(path: Path = LIBRARY) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class _Tap:
    """Passes everything to ``controller`` and keeps the states, commands and torques."""

    def __init__(self, controller) -> None:
        self.controller = controller
        self.first: RobotState | None = None
        self.command = float("nan")
        self.ticks: list[tuple[RobotState, float, float, dict]] = []

    def reset(self, state: RobotState) -> None:
        self.first = state
        self.controller.reset(state)

    def set_command(self, speed_mps: float) -> None:
        self.command = float(speed_mps)
        self.controller.set_command(speed_mps)

    def step(self, state: RobotState, t: float):
        torques = self.controller.step(state, t)
        self.ticks.append((state, float(t), self.command, dict(torques)))
        return torques


def _pack(states: list[RobotState]) -> dict[str, np.ndarray]:
    joints = list(states[0].joint_position_rad)
    f32 = lambda rows: np.array(rows, dtype=np.float32)  # noqa: E731
    return {
        "joint_names": np.array(joints),
        "time_s": np.array([s.time_s for s in states]),
        "joint_position_rad": f32([[s.joint_position_rad[n] for n in joints] for s in states]),
        "joint_velocity_radps": f32([[s.joint_velocity_radps[n] for n in joints] for s in states]),
        "pelvis_position": f32([s.pelvis_position_in_world_m for s in states]),
        "pelvis_quaternion": f32([s.pelvis_quaternion_in_world for s in states]),
        "pelvis_linear_velocity": f32([s.pelvis_linear_velocity_in_world_mps for s in states]),
        "pelvis_angular_velocity": f32([s.pelvis_angular_velocity_in_pelvis_radps for s in states]),
    }


def states_of(data) -> list[RobotState]:
    """The recorded states (the reset's first, then one per tick) as :class:`RobotState`."""
    joints = [str(n) for n in data["joint_names"]]
    f64 = {k: np.asarray(data[k], dtype=float) for k in _ARRAYS}
    out = []
    for k in range(len(data["time_s"])):
        out.append(
            RobotState(
                float(data["time_s"][k]),
                dict(zip(joints, f64["joint_position_rad"][k].tolist(), strict=True)),
                dict(zip(joints, f64["joint_velocity_radps"][k].tolist(), strict=True)),
                f64["pelvis_position"][k].copy(),
                f64["pelvis_quaternion"][k].copy(),
                f64["pelvis_linear_velocity"][k].copy(),
                f64["pelvis_angular_velocity"][k].copy(),
            )
        )
    return out


_ARRAYS = (
    "joint_position_rad",
    "joint_velocity_radps",
    "pelvis_position",
    "pelvis_quaternion",
    "pelvis_linear_velocity",
    "pelvis_angular_velocity",
)


def replay(controller, data) -> tuple[np.ndarray, list[str]]:
    """Hand the recorded states to ``controller`` (reset, then each tick with its command);
    its torques (ticks × actuators) [N·m] in the recorded actuator order."""
    states = states_of(data)
    names = [str(n) for n in data["actuator_names"]]
    controller.reset(states[0])
    torques = np.empty((len(states) - 1, len(names)))
    for k, (state, t, command) in enumerate(
        zip(states[1:], data["t"], data["command_mps"], strict=True)
    ):
        controller.set_command(float(command))
        returned = controller.step(state, float(t))
        torques[k] = [returned[n] for n in names]
    return torques, names


def record(path: Path = RECORDING) -> dict:
    """Walk, record, write ``path``; returns what was written."""
    from gaitlib.control.walking import WalkingController
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import flat_ground

    controller = WalkingController(LIBRARY)
    speed = next(iter(controller.gaits.values())).speed_mps
    tap = _Tap(controller)
    with tempfile.TemporaryDirectory() as tmp:
        scenario = flat_ground(DURATION_S, speed, name="recorded-flat-walk")
        run_scenario(scenario, tap, Path(tmp) / "out", plots=False)
    payload = _pack([tap.first] + [state for state, *_ in tap.ticks])
    payload |= {
        "t": np.array([t for _, t, _, _ in tap.ticks]),
        "command_mps": np.array([c for _, _, c, _ in tap.ticks]),
        "actuator_names": np.array(list(tap.ticks[0][3])),
    }
    # The reference: a fresh controller on the stored (single-precision) states.
    controller = WalkingController(LIBRARY)
    payload["torques_Nm"], _ = replay(controller, payload)
    status = controller.status
    payload |= {
        "steps": np.array(status.steps),
        "gait_id": np.array(status.gait_id),
        "fallbacks": np.array(repr(sorted(status.fallbacks.items()))),
        "library_sha256": np.array(library_digest()),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **payload)
    return payload


if __name__ == "__main__":
    written = record()
    print(f"{RECORDING}: {len(written['t'])} ticks, {int(written['steps'])} steps")
