"""The runtime controller side of gaitlib. It reads library files and never imports the optimizer.

:class:`~gaitlib.control.walking.WalkingController` is an orchestrator over collaborators, one
concept per module, each with its own settings section of
:class:`~gaitlib.control.config.WalkingConfig`:

* the robot interface: :mod:`~gaitlib.control.interface` (the protocol, ``RobotState``),
  :mod:`~gaitlib.control.state_map` (the robot's conventions ↔ the design model);
* the dynamics: :mod:`~gaitlib.control.output_dynamics` (NumPy reference),
  :mod:`~gaitlib.control.compiled` and :mod:`~gaitlib.control.compiled_double_support`
  (compiled C kernels), :mod:`~gaitlib.control.output_state`,
  :mod:`~gaitlib.control.output_inversion`, :mod:`~gaitlib.control.double_support`;
* the gaits: :mod:`~gaitlib.control.gaits`, :mod:`~gaitlib.control.gait_selection`,
  :mod:`~gaitlib.control.table_cache`;
* the decisions of a tick: :mod:`~gaitlib.control.touchdown`, :mod:`~gaitlib.control.incline`,
  :mod:`~gaitlib.control.speed_tracking`, :mod:`~gaitlib.control.surface_watch`,
  :mod:`~gaitlib.control.heading`, :mod:`~gaitlib.control.step_targets`,
  :mod:`~gaitlib.control.placement`, :mod:`~gaitlib.control.ankle`,
  :mod:`~gaitlib.control.tracking`, :mod:`~gaitlib.control.launch`;
* settings and reporting: :mod:`~gaitlib.control.settings`, :mod:`~gaitlib.control.config`,
  :mod:`~gaitlib.control.status`.

Usage and measured behaviour: ``docs/controller.md``.

The heavy modules are imported lazily so that ``import gaitlib.control`` (which
``gaitlib.sim`` does for the interface) stays cheap.
"""

from gaitlib.control.interface import Commandable, Controller, RobotState

__all__ = [
    "Commandable",
    "ControlGait",
    "Controller",
    "ControllerStatus",
    "LibraryRefusedError",
    "RobotState",
    "WalkingConfig",
    "WalkingController",
]

_LAZY = {
    "ControlGait": "gaitlib.control.gaits",
    "LibraryRefusedError": "gaitlib.control.gaits",
    "WalkingConfig": "gaitlib.control.config",
    "WalkingController": "gaitlib.control.walking",
    "ControllerStatus": "gaitlib.control.walking",
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'gaitlib.control' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
