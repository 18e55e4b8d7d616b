"""The runtime controller side of gaitlib. It reads library files and never imports the optimizer.

* :mod:`~gaitlib.control.interface`: the controller protocol and :class:`RobotState`.
* :mod:`~gaitlib.control.state_map`: measured state → design-model coordinates.
* :mod:`~gaitlib.control.output_dynamics`: the nine outputs and their constrained dynamics.
* :mod:`~gaitlib.control.double_support`: the same with both feet down.
* :mod:`~gaitlib.control.gaits`: what the controller keeps of a library gait; load checks.
* :mod:`~gaitlib.control.placement`: lateral (table) and sagittal (ALIP) footholds.
* :mod:`~gaitlib.control.launch`: the weight shift from standing before the first step.
* :mod:`~gaitlib.control.config`, :mod:`~gaitlib.control.status`: settings and reporting.
* :mod:`~gaitlib.control.walking`: :class:`WalkingController`, the 2 kHz tick.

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
