"""A safety gantry whose tether tugs the pelvis backwards once the robot walks past its reach.

The paper's walkway experiments ran under a gantry that did not reach the end of the belt, so
the robot was tugged back near the end. A :class:`Gantry` models that tug as a horizontal force
on the pelvis (at its centre of mass) along -x that depends on the pelvis x only: zero up to
``free_until_x_m``, rising linearly to ``max_force_N`` at ``full_at_x_m``, held beyond. The
scenario key is ``[gantry]`` (``docs/scenarios.md``); the paper's walkways use 40 N
(docs/decisions/0501-paper-protocol-sizes.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gaitlib.errors import ConfigError

MAX_GANTRY_FORCE_N = 300.0  # about the robot's weight (32.9 kg · 9.81 m/s²)


@dataclass(frozen=True)
class Gantry:
    """Tether pull on the pelvis, backwards (-x), growing with the pelvis x.

    Attributes:
        free_until_x_m: Pelvis x up to which the tether is slack [m].
        full_at_x_m: Pelvis x at which the pull reaches ``max_force_N`` [m] (> ``free_until``).
        max_force_N: Largest pull, held beyond ``full_at_x_m`` [N].
    """

    free_until_x_m: float
    full_at_x_m: float
    max_force_N: float

    def __post_init__(self) -> None:
        for key in ("free_until_x_m", "full_at_x_m"):
            if not math.isfinite(getattr(self, key)):
                raise ConfigError(key, getattr(self, key), "a finite position [m]")
        if not self.full_at_x_m > self.free_until_x_m:
            raise ConfigError(
                "full_at_x_m",
                self.full_at_x_m,
                f"a position > free_until_x_m ({self.free_until_x_m:g} m)",
            )
        if not (math.isfinite(self.max_force_N) and 0 <= self.max_force_N <= MAX_GANTRY_FORCE_N):
            raise ConfigError(
                "max_force_N", self.max_force_N, f"a force in [0, {MAX_GANTRY_FORCE_N:g}] N"
            )

    def force_x_N(self, pelvis_x_m: float) -> float:
        """World-x force on the pelvis [N] (≤ 0: backwards) with the pelvis at ``pelvis_x_m``."""
        s = (pelvis_x_m - self.free_until_x_m) / (self.full_at_x_m - self.free_until_x_m)
        return -self.max_force_N * min(max(s, 0.0), 1.0)
