"""The runtime controller side of gaitlib. It reads library files and never imports the optimizer.

Only the interface lives here so far (:mod:`gaitlib.control.interface`).
"""

from gaitlib.control.interface import Commandable, Controller, RobotState

__all__ = ["Commandable", "Controller", "RobotState"]
