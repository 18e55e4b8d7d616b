"""Names and collision bits shared by the MuJoCo model, the world builder and the runner.

Names follow Agility Robotics' MuJoCo Cassie (cassie-mujoco-sim, MuJoCo Menagerie): a user's own
Agility-style MJCF is accepted when it has these joints, actuators and bodies.
"""

from __future__ import annotations

SIDES = ("left", "right")
PELVIS_BODY = "cassie-pelvis"
FREEJOINT = "cassie-pelvis-free"

LEG_JOINTS = (
    "hip-roll",
    "hip-yaw",
    "hip-pitch",
    "knee",
    "shin",
    "tarsus",
    "heel-spring",
    "foot-crank",
    "plantar-rod",
    "foot",
)
LEG_MOTORS = ("hip-roll", "hip-yaw", "hip-pitch", "knee", "foot")

JOINT_NAMES = tuple(f"{side}-{j}" for side in SIDES for j in LEG_JOINTS)
MOTOR_NAMES = tuple(f"{side}-{m}" for side in SIDES for m in LEG_MOTORS)
# The passive springs, modelled as joints with stiffness: knee (shin) and heel (the leaf spring
# at the tarsus that the achilles rod pulls on).
SPRING_JOINTS = tuple(f"{side}-{j}" for side in SIDES for j in ("shin", "heel-spring"))
FOOT_BODIES = tuple(f"{side}-foot" for side in SIDES)
TOE_MOTORS = tuple(f"{side}-foot" for side in SIDES)

# Geom groups (MuJoCo's viewer shows 0-2 by default).
GEOM_GROUP_GROUND = 0
GEOM_GROUP_VISUAL = 2
GEOM_GROUP_COLLISION = 3

# Collision bits: the ground touches every robot part; the two legs touch each other; nothing
# else collides (no self-collision within a leg, none between ground pieces).
_GROUND, _LEFT, _RIGHT, _PELVIS = 1, 2, 4, 8


def contact_bits() -> tuple[int, int, int, int]:
    """``(ground, left leg, right leg, pelvis)`` contype bits."""
    return _GROUND, _LEFT, _RIGHT, _PELVIS


def ground_conaffinity() -> int:
    """conaffinity of ground geoms: every robot part."""
    return _LEFT | _RIGHT | _PELVIS
