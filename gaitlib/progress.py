"""Progress bars for the long commands: simulated time, control steps and real-time factor.

:class:`SimulationProgress` shows how far a MuJoCo run is without the runner knowing: it listens
on MuJoCo's control callback (``mujoco.set_mjcb_control``, called once per ``mj_step``), reads
``d.time`` and draws a :mod:`tqdm` bar on stderr whose unit is the simulated second, so its rate
*is* the real-time factor. It is drawn only on a terminal: in a pipe, under CI or with
``--quiet`` it is silent. A run starting over at ``t = 0`` (the next scenario of a sweep) starts
the bar over.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType

import mujoco
from tqdm import tqdm

UPDATE_EVERY_S = 0.05
"""Simulated time between two redraws [s] (100 control steps; a redraw costs ~10 µs)."""


def progress_enabled(quiet: bool) -> bool:
    """True when progress should be drawn: not ``quiet`` and stderr is a terminal."""
    return not quiet and sys.stderr.isatty()


class SimulationProgress:
    """A context manager drawing a bar of the simulated time of the MuJoCo runs inside it.

    Args:
        total_s: Simulated duration of one run [s] (``None``: unknown, no percentage).
        label: Text before the bar (the scenario name).
        enabled: Draw anything at all (see :func:`progress_enabled`).
    """

    def __init__(self, total_s: float | None, label: str, *, enabled: bool) -> None:
        self.total_s = total_s
        self.label = label
        self.enabled = enabled
        self._bar: tqdm | None = None
        self._shown_s = 0.0
        self._started = 0.0
        self._previous = None

    def __enter__(self) -> SimulationProgress:
        if self.enabled:
            self._previous = mujoco.get_mjcb_control()
            self._bar = self._new_bar()
            mujoco.set_mjcb_control(self._on_step)
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        err: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._bar is not None:
            mujoco.set_mjcb_control(self._previous)
            self._bar.close()
            self._bar = None

    def set_label(self, label: str) -> None:
        """Name the run that comes next (a sweep's next scenario)."""
        self.label = label
        if self._bar is not None:
            self._bar.set_description_str(label, refresh=False)

    def _new_bar(self) -> tqdm:
        self._shown_s = 0.0
        self._started = time.perf_counter()
        return tqdm(
            total=self.total_s,
            desc=self.label,
            unit="sim s",
            unit_scale=False,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} sim s "
            "[{elapsed}<{remaining}, {postfix}]"
            if self.total_s
            else "{desc}: {n:.1f} sim s [{elapsed}, {postfix}]",
            leave=False,
            file=sys.stderr,
        )

    def _on_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        t = float(data.time)
        bar = self._bar
        if bar is None:
            return
        if t + 1e-12 < self._shown_s:  # a new run started at t = 0
            bar.close()
            self._bar = bar = self._new_bar()
        if t - self._shown_s < UPDATE_EVERY_S:
            return
        wall = time.perf_counter() - self._started
        steps = round(t / float(model.opt.timestep))
        bar.update(t - self._shown_s)
        self._shown_s = t
        bar.set_postfix_str(
            f"{steps} steps, real-time factor {t / wall:.2f}" if wall > 0 else f"{steps} steps",
            refresh=True,
        )
