"""Library figures: every joint line is distinguishable and every axis names its unit."""

from __future__ import annotations

from gaitlib.library.plots import joint_styles, output_unit
from gaitlib.model.outputs import OUTPUT_NAMES


def test_the_fourteen_joints_get_fourteen_distinct_styles(robot):
    """Colour per joint kind, line style per side: no two joints share a (colour, style)."""
    styles = joint_styles(robot.joint_names)
    assert len(robot.joint_names) == 14
    assert len({(s["color"], s["ls"]) for s in styles}) == 14


def test_a_joint_and_its_mirror_share_a_colour_not_a_line_style(robot):
    """left-knee and right-knee: same colour, solid vs dashed."""
    styles = dict(zip(robot.joint_names, joint_styles(robot.joint_names), strict=True))
    left, right = styles["left-knee"], styles["right-knee"]
    assert left["color"] == right["color"] and left["ls"] != right["ls"]


def test_every_output_has_a_unit():
    """Lengths in m (CoM height, swing-foot position), angles in rad."""
    units = {name: output_unit(name) for name in OUTPUT_NAMES}
    assert units["com_height"] == units["swing_foot_z"] == "m"
    assert units["pelvis_pitch"] == units["swing_foot_pitch"] == "rad"
