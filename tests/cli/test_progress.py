"""Progress display: it changes nothing the runner records, and stays quiet off a terminal."""

from __future__ import annotations

from gaitlib.progress import progress_enabled, simulation_bar, with_progress


class _Recorder:
    def __init__(self) -> None:
        self.calls: list[float] = []

    def reset(self, sensors) -> None:
        self.calls.clear()

    def step(self, sensors, t: float) -> str:
        self.calls.append(t)
        return "torques"

    def set_command(self, speed_mps: float) -> float:
        return speed_mps


def test_the_wrapped_controller_keeps_its_name_calls_and_results():
    """The runner names a controller object by its class: the wrapper is named like the
    controller it wraps, forwards every call and returns the wrapped results."""
    inner = _Recorder()
    with simulation_bar(1.0, "test", enabled=False) as bar:
        wrapped = with_progress(inner, "walking", bar)
        wrapped.reset(None)
        results = [wrapped.step(None, 0.0005 * k) for k in range(400)]
    assert type(wrapped).__name__ == "walking"
    assert results == ["torques"] * 400 and len(inner.calls) == 400
    assert wrapped.set_command(0.5) == 0.5


def test_no_progress_when_quiet_or_off_a_terminal(capsys):
    """--quiet always disables it; under pytest stderr is captured, not a terminal."""
    assert progress_enabled(quiet=True) is False
    assert progress_enabled(quiet=False) is False
