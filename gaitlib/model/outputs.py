"""Names of the nine virtual-constraint outputs, shared by the optimizer and the controller.

Their definitions are in ``docs/virtual-constraints.md``; the optimizer builds them symbolically
(:mod:`gaitlib.optimization.outputs`) and the controller numerically
(:mod:`gaitlib.control.output_dynamics`), so that the controller needs no CasADi.
"""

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
