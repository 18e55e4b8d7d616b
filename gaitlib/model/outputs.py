"""Names of the nine virtual-constraint outputs, shared by the optimizer and the controller.

Their definitions are in ``docs/virtual-constraints.md``; the optimizer builds them symbolically
(:mod:`gaitlib.optimization.outputs`) and the controller numerically
(:mod:`gaitlib.control.output_dynamics`), so that the controller needs no CasADi.
"""

from enum import IntEnum

OUTPUT_NAMES: tuple[str, ...] = (
    "pelvis_roll",
    "pelvis_pitch",
    "stance_hip_yaw",
    "swing_hip_yaw",
    "com_height",
    "swing_foot_x",
    "swing_foot_y",
    "swing_foot_z",
    "swing_foot_pitch",
)
N_OUTPUTS = len(OUTPUT_NAMES)


class Output(IntEnum):
    """Row of each output in ``y`` (the order of :data:`OUTPUT_NAMES`)."""

    PELVIS_ROLL = 0
    PELVIS_PITCH = 1
    STANCE_HIP_YAW = 2
    SWING_HIP_YAW = 3
    COM_HEIGHT = 4
    SWING_FOOT_X = 5
    SWING_FOOT_Y = 6
    SWING_FOOT_Z = 7
    SWING_FOOT_PITCH = 8


assert tuple(o.name.lower() for o in Output) == OUTPUT_NAMES
