"""The robot's side of the controller interface: Agility's Cassie conventions as data.

:mod:`gaitlib.robot.conventions` (NumPy only, imported by the controller) holds the maps between
the design model's joint coordinates and a robot's; :mod:`gaitlib.robot.derive` (MuJoCo) derives
them from two models by matching body frames.
"""

from gaitlib.robot.conventions import (
    JointConvention,
    MotorConvention,
    PelvisJoint,
    RobotConventions,
    agility_conventions,
    design_conventions,
)

__all__ = [
    "JointConvention",
    "MotorConvention",
    "PelvisJoint",
    "RobotConventions",
    "agility_conventions",
    "design_conventions",
]
