"""What a build reports: its progress after each gait and, at the end, what it did."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from gaitlib.generation.tasks import GaitOutcome


@dataclass(frozen=True)
class BuildProgress:
    """Where a build stands; passed to the ``progress`` callback after each gait.

    Attributes:
        done: Gaits solved and written so far in this build.
        failed: Gaits that failed so far.
        skipped: Gaits kept from the file (same settings), not solved again.
        total: Gaits in the recipe.
        elapsed_s: Time since the build started [s].
        eta_s: Estimated time to finish [s] (NaN before the first gait ends).
        outcome: The gait that just ended, if any.
    """

    done: int
    failed: int
    skipped: int
    total: int
    elapsed_s: float
    eta_s: float
    outcome: GaitOutcome | None = None

    def line(self) -> str:
        """``[ 3/25] done 2, failed 1, kept 0; ETA 4.1 min; <gait>: <what>``."""
        finished = self.done + self.failed + self.skipped
        eta = "?" if math.isnan(self.eta_s) else _duration(self.eta_s)
        head = (
            f"[{finished:>{len(str(self.total))}}/{self.total}] done {self.done}, failed "
            f"{self.failed}, kept {self.skipped}; elapsed {_duration(self.elapsed_s)}, ETA {eta}"
        )
        o = self.outcome
        if o is None:
            return head
        if o.ok:
            what = (
                f"ok, {o.iterations} iterations, {o.wall_time_s:.1f} s (warm start: {o.warm_from})"
            )
        else:
            what = f"FAILED ({o.reason})"
        return f"{head}; {o.gait_id}: {what}"


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


@dataclass(frozen=True)
class BuildReport:
    """The result of :func:`build_library`.

    Attributes:
        path: The library file.
        recipe_sha256: Hash of the recipe built.
        total: Gaits in the recipe.
        solved: Outcomes of the gaits solved and written in this build, in completion order.
        failed: Outcomes of the gaits that failed, with their reasons.
        skipped: Ids of the gaits kept from the file because their settings were unchanged.
        wall_time_s: Duration of the build [s].
        workers: Number of worker chains used.
    """

    path: Path
    recipe_sha256: str
    total: int
    solved: tuple[GaitOutcome, ...]
    failed: tuple[GaitOutcome, ...]
    skipped: tuple[str, ...]
    wall_time_s: float
    workers: int

    @property
    def ok(self) -> bool:
        """Whether every gait of the recipe is now in the file."""
        return not self.failed

    @property
    def gaits_per_minute(self) -> float:
        """Gaits solved per minute of build time."""
        return 60.0 * len(self.solved) / self.wall_time_s if self.wall_time_s > 0 else math.nan

    def summary(self) -> str:
        """A few lines: counts, time, throughput, and each failure with its reason."""
        lines = [
            f"{self.path}: {len(self.solved)} solved, {len(self.skipped)} kept, "
            f"{len(self.failed)} failed of {self.total} gaits in {_duration(self.wall_time_s)} "
            f"with {self.workers} worker(s) ({self.gaits_per_minute:.2f} gaits/min)"
        ]
        lines += [f"  FAILED {o.gait_id}: {o.reason}" for o in self.failed]
        return "\n".join(lines)
