"""Progress bars for the long commands (:mod:`tqdm` on stderr, only on a terminal).

* :func:`with_progress` wraps a controller so that each control step moves a bar of simulated
  time, with the control steps done and the real-time factor (simulated / wall time). The
  runner sees the same controller, under the same name.
* :class:`ScenarioProgress` counts a sweep's scenarios and shows the last one's result.

Nothing is drawn in a pipe, under CI or with ``--quiet`` (:func:`progress_enabled`).
"""

from __future__ import annotations

import sys
import time
from types import TracebackType

from tqdm import tqdm

UPDATE_EVERY_S = 0.05
"""Simulated time between two redraws [s] (100 control steps at 2 kHz)."""


def progress_enabled(quiet: bool) -> bool:
    """True when progress should be drawn: not ``quiet`` and stderr is a terminal."""
    return not quiet and sys.stderr.isatty()


class _ProgressController:
    """Forwards every call to the wrapped controller; ``step`` also moves the bar."""

    def __init__(self, inner, bar: tqdm) -> None:
        self._inner = inner
        self._bar = bar
        self._shown_s = 0.0
        self._steps = 0
        self._started = time.perf_counter()

    def __getattr__(self, name: str):  # set_command and the rest, only if the inner has them
        return getattr(self._inner, name)

    def reset(self, *args, **kwargs):
        self._started = time.perf_counter()
        return self._inner.reset(*args, **kwargs)

    def step(self, sensors, t: float):
        self._steps += 1
        if t - self._shown_s >= UPDATE_EVERY_S:
            wall_s = time.perf_counter() - self._started
            self._bar.update(t - self._shown_s)
            self._shown_s = t
            rtf = f", real-time factor {t / wall_s:.2f}" if wall_s > 0 else ""
            self._bar.set_postfix_str(f"{self._steps} control steps{rtf}")
        return self._inner.step(sensors, t)


def with_progress(controller, name: str, bar: tqdm):
    """``controller`` wrapped to move ``bar``; its class is named ``name``, which the runner
    records as the controller's name in the metrics (as for a controller given by name)."""
    named = type(name, (_ProgressController,), {})
    return named(controller, bar)


def simulation_bar(duration_s: float, label: str, *, enabled: bool) -> tqdm:
    """A bar of ``duration_s`` simulated seconds (disabled: draws nothing)."""
    return tqdm(
        total=duration_s,
        desc=label,
        unit="sim s",
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} sim s "
        "[{elapsed}<{remaining}{postfix}]",
        leave=False,
        disable=not enabled,
        file=sys.stderr,
    )


class ScenarioProgress:
    """A bar over a sweep's scenarios; :meth:`done` advances it with the scenario's result."""

    def __init__(
        self, total: int, *, enabled: bool, desc: str = "scenarios", unit: str = "scenario"
    ) -> None:
        self._bar = tqdm(total=total, desc=desc, unit=unit, disable=not enabled, file=sys.stderr)

    def done(self, text: str) -> None:
        self._bar.set_postfix_str(text, refresh=False)
        self._bar.update(1)

    def write(self, line: str) -> None:
        """Print a line above the bar (plain ``print`` when the bar is disabled)."""
        self._bar.write(line, file=sys.stdout)

    def __enter__(self) -> ScenarioProgress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        err: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._bar.close()
