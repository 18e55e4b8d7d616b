"""The actuation delay delays the motor commands: whole control periods from a buffer, the
remainder as a sub-step delay (the time-weighted mean of two buffered commands)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlib.errors import ConfigError
from gaitlib.sim.actuation import ActuationDelay

DT = 0.0005


def _run(delay: ActuationDelay, commands: np.ndarray) -> np.ndarray:
    out = []
    for u in commands:
        ctrl = u.copy()
        delay.apply(ctrl)
        out.append(ctrl)
    return np.array(out)


def test_zero_delay_passes_the_command_through_unchanged():
    delay = ActuationDelay(0.0, DT, 3)
    commands = np.random.default_rng(0).normal(size=(20, 3))
    assert delay.passthrough
    assert np.array_equal(_run(delay, commands), commands)


def test_a_delay_of_two_periods_applies_each_command_two_ticks_later_after_zeros():
    """1 ms at 0.5 ms per tick: tick n applies the command of tick n-2; before the first
    command the motors are off (0)."""
    delay = ActuationDelay(0.001, DT, 2)
    commands = np.random.default_rng(1).normal(size=(30, 2))
    out = _run(delay, commands)
    assert (delay.whole_periods, delay.fraction) == (2, 0.0)
    assert np.array_equal(out[:2], np.zeros((2, 2)))
    assert np.allclose(out[2:], commands[:-2], rtol=0, atol=1e-15)


def test_a_sub_step_delay_gives_the_impulse_of_the_delayed_continuous_command():
    """A delay of 1.3 periods. Reference: the command held over each tick, delayed by τ in
    continuous time, integrated over every tick (an independent numerical integral)."""
    tau = 1.3 * DT
    delay = ActuationDelay(tau, DT, 1)
    commands = np.random.default_rng(2).normal(size=(40, 1))
    out = _run(delay, commands)[:, 0]

    def delayed(t: np.ndarray) -> np.ndarray:  # the zero-order hold shifted by τ
        k = np.floor((t - tau) / DT + 1e-12).astype(int)
        return np.where(k >= 0, commands[np.clip(k, 0, None), 0], 0.0)

    fine = 1000
    for n in range(len(commands)):
        t = n * DT + (np.arange(fine) + 0.5) * DT / fine
        assert out[n] == pytest.approx(delayed(t).mean(), abs=2e-3 * np.abs(commands).max())


def test_a_ramp_is_delayed_by_exactly_the_delay():
    """A command ramp u = t (held over each tick) comes out as t - τ from the third tick on."""
    tau = 0.00073
    delay = ActuationDelay(tau, DT, 1)
    t = np.arange(50) * DT
    out = _run(delay, t[:, None])[:, 0]
    assert np.allclose(out[3:], t[3:] - tau, rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", [-1e-4, float("nan"), 1.0])
def test_a_bad_delay_is_refused_naming_the_field(bad):
    with pytest.raises(ConfigError) as info:
        ActuationDelay(bad, DT, 1)
    assert info.value.field == "actuation_delay_s"


class _OpenLoop:
    """Torques that depend on time only (not on the state), so that a delayed run commands
    exactly what the undelayed one did."""

    def reset(self, state) -> None:
        pass

    def step(self, state, t: float) -> dict[str, float]:
        from gaitlib.sim.names import MOTOR_NAMES

        return {name: 2.0 * np.sin(40.0 * t + i) for i, name in enumerate(MOTOR_NAMES)}


def test_the_runner_applies_the_delay_to_what_mujoco_steps_with(tmp_path, monkeypatch):
    """The ctrl MuJoCo steps with, recorded at every mj_step: with a 1 ms delay it is the
    undelayed run's ctrl two ticks earlier (zeros for the first two ticks)."""
    import mujoco

    from gaitlib.sim import runner
    from gaitlib.sim.model import load_mujoco_model
    from gaitlib.sim.scenario import scenario_from_dict

    scenario = scenario_from_dict(
        {
            "schema_version": 1,
            "name": "flat",
            "duration_s": 0.02,
            "surfaces": [{"name": "ground", "kind": "ground", "start_x_m": -2.0, "length_m": 4.0}],
        }
    )
    cassie = load_mujoco_model()
    real_step = mujoco.mj_step
    seen: list[np.ndarray] = []

    def recording_step(m, d):
        seen.append(d.ctrl.copy())
        real_step(m, d)

    monkeypatch.setattr(runner.mujoco, "mj_step", recording_step)
    ctrl = {}
    for delay in (0.0, 0.001):
        seen.clear()
        metrics = runner.run_scenario(
            scenario, _OpenLoop(), tmp_path / str(delay), cassie=cassie, plots=False,
            actuation_delay_s=delay,
        )  # fmt: skip
        assert metrics["actuation_delay_s"] == delay
        ctrl[delay] = np.array(seen)
    nominal, delayed = ctrl[0.0], ctrl[0.001]
    assert len(nominal) == len(delayed) == 40 and np.abs(nominal).max() > 0.1
    assert np.array_equal(delayed[:2], np.zeros_like(delayed[:2]))
    assert np.allclose(delayed[2:], nominal[:-2], rtol=0, atol=1e-12)
