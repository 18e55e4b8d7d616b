"""Physical constants and rates that the whole package shares, defined once.

* :data:`GRAVITY_MPS2`: the magnitude of gravity [m/s²]. 9.81, the value of Pinocchio's default
  ``model.gravity`` and of MuJoCo's default ``<option gravity>``: the gaits are optimized, verified
  and simulated with it, so the reduced models and the controller use it too.
* :data:`CONTROL_PERIOD_S`: Cassie's control period, 0.5 ms (the robot's 2 kHz loop); the
  simulator's time step and every per-tick filter of the controller are set from it.

Why these values: ``docs/decisions/0002-units.md``.
"""

from __future__ import annotations

__all__ = ["CONTROL_PERIOD_S", "CONTROL_RATE_HZ", "GRAVITY_MPS2"]

GRAVITY_MPS2 = 9.81
CONTROL_PERIOD_S = 0.0005
CONTROL_RATE_HZ = 2000.0
