"""Build the MuJoCo world of a scenario around the robot, and drive its moving surfaces.

Every surface is a box whose top face is the walking surface:

* ground: a static box of the world body, tilted by its constant incline about its start edge;
* treadmill and walkway: a chain ``world → {name}-frame`` (hinge about -y through the pivot,
  the incline) ``→ {name}-belt`` (slide along the surface, the belt) ``→`` box. Both joints are
  kinematic: before every step :meth:`World.drive` sets the hinge to the incline profile (angle
  and rate) and the slide to the belt speed. Their huge armature keeps the robot's contact forces
  from changing those velocities within a step, so the feet are carried by friction against a
  surface that really moves. A belt is the same everywhere along itself, so the slide position
  is put back to 0 each step (at most ``speed × 0.5 ms``, 1.1 mm at 2.2 m/s): an endless belt,
  not geometry teleported under the feet.

Below everything a floor catches what falls into a gap (1 m under the lowest surface).

The robot's file may come with its own world (cassie-mujoco-sim's floor plane and boxes): every
geom and body of the world body that is not the robot is removed first, since the scenario
defines the ground. The joints and geoms added here state every attribute the simulation
depends on (:func:`_world_joint`, :func:`_world_geom`), so none is inherited from the file's
``<default>`` (Agility's sets ``<joint limited="true"/>`` and ``<geom contype="0"
conaffinity="0" condim="1"/>``); no added element carries an angle, so the file's compiler
angle unit (degrees in Agility's files) does not matter to them.

The scenario's model errors (:class:`~gaitlib.sim.scenario.ModelScaling`) are applied to the
robot's spec before any surface is added (:func:`scale_robot`), so they touch the robot only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from gaitlib.sim.errors import SimulationError
from gaitlib.sim.mjcf import CONTACT_SOLREF
from gaitlib.sim.model import MujocoCassie
from gaitlib.sim.names import (
    FOOT_BODIES,
    GEOM_GROUP_GROUND,
    PELVIS_BODY,
    SPRING_JOINTS,
    contact_bits,
    ground_conaffinity,
)
from gaitlib.sim.scenario import ModelScaling, Scenario, Surface, SurfaceKind

BOX_THICKNESS_M = 0.2
KINEMATIC_ARMATURE = 1e6  # [kg] or [kg·m²]: makes a driven joint insensitive to contact forces
FLOOR_DEPTH_M = 1.0
FLOOR_GEOM = "gaitlib-floor"
# MuJoCo's own defaults, stated so that a file's <default> cannot change the world.
_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
_FRICTION = (1.0, 0.005, 0.0001)
_RGBA = {
    "ground": (0.6, 0.6, 0.55, 1),
    "treadmill": (0.25, 0.25, 0.3, 1),
    "walkway": (0.3, 0.4, 0.6, 1),
}


@dataclass(frozen=True)
class _Belt:
    surface: Surface
    hinge_qpos: int
    hinge_dof: int
    slide_qpos: int
    slide_dof: int


class World:
    """A compiled scenario world: ``model`` and ``data``, robot and surfaces.

    Attributes:
        model: The compiled world (robot first, so the robot's qpos/qvel come first).
        data: Its state.
        ground_geoms: Geom ids of every surface and of the floor below them.
    """

    def __init__(self, cassie: MujocoCassie, scenario: Scenario, extra_bodies=None) -> None:
        self.scenario = scenario
        spec = cassie.spec()
        for key in list(spec.keys):  # keyframes no longer fit once the world adds joints
            spec.delete(key)
        _remove_the_files_world(spec)
        scale_robot(spec, scenario.model)  # the spec holds the robot alone here
        set_sole_friction(spec, scenario.robot.sole_friction)
        spec.worldbody.add_light(pos=[0, -2, 4], dir=[0, 0.45, -0.9], diffuse=[0.8] * 3)
        ground = [self._add_surface(spec, surface) for surface in scenario.surfaces]
        lowest = min(s.height_at(x, 0.0) for s in scenario.surfaces for x in s.extent_x(0.0))
        floor = _world_geom(
            spec.worldbody,
            name=FLOOR_GEOM,
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0, 0, 1],
            pos=[0, 0, lowest - FLOOR_DEPTH_M],
            rgba=[0.3, 0.3, 0.3, 1],
        )
        self._collide(floor)
        ground.append(FLOOR_GEOM)
        if extra_bodies is not None:
            extra_bodies(spec)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.ground_geoms = frozenset(m.geom(name).id for name in ground)
        self.pelvis = m.body(PELVIS_BODY).id
        self._belts = []
        for surface in scenario.surfaces:
            if surface.moving:
                hinge, slide = m.joint(f"{surface.name}-incline"), m.joint(f"{surface.name}-belt")
                self._belts.append(
                    _Belt(
                        surface,
                        hinge.qposadr[0],
                        hinge.dofadr[0],
                        slide.qposadr[0],
                        slide.dofadr[0],
                    )
                )
        self.robot_nq = cassie.model.nq
        self.robot_nv = cassie.model.nv

    # --- building ---------------------------------------------------------------------------
    @staticmethod
    def _collide(geom) -> None:
        geom.contype = contact_bits()[0]
        geom.conaffinity = ground_conaffinity()
        geom.condim = 3
        geom.group = GEOM_GROUP_GROUND

    def _add_surface(self, spec: mujoco.MjSpec, surface: Surface) -> str:
        """Add one surface; returns its geom name."""
        behind = surface.pivot_x_m - surface.start_x_m
        centre_along = 0.5 * surface.length_m - behind  # box centre from the pivot, along it
        size = [0.5 * surface.length_m, 0.5 * surface.width_m, 0.5 * BOX_THICKNESS_M]
        rgba = _RGBA[surface.kind.value]
        name = f"{surface.name}-surface"
        if not surface.moving:
            a = surface.incline_rad(0.0)
            # Rotation about -y by the incline: the top face rises along +x.
            local = np.array([centre_along, 0.0, -0.5 * BOX_THICKNESS_M])
            R = np.array([[math.cos(a), 0, -math.sin(a)], [0, 1, 0], [math.sin(a), 0, math.cos(a)]])
            pos = np.array([surface.pivot_x_m, 0.0, surface.height_m]) + R @ local
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, R.ravel())
            geom = _world_geom(
                spec.worldbody,
                name=name,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=size,
                pos=pos,
                quat=quat,
                rgba=rgba,
            )
        else:
            frame = spec.worldbody.add_body(
                name=f"{surface.name}-frame",
                pos=[surface.pivot_x_m, 0.0, surface.height_m],
                gravcomp=1,
            )
            _world_joint(
                frame,
                name=f"{surface.name}-incline",
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0, -1, 0],
                armature=KINEMATIC_ARMATURE,
            )
            _world_geom(
                frame,
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[0.01],
                contype=0,
                conaffinity=0,
                mass=1.0,
                group=4,
            )
            belt = frame.add_body(name=f"{surface.name}-belt", gravcomp=1)
            _world_joint(
                belt,
                name=f"{surface.name}-belt",
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=[1, 0, 0],
                armature=KINEMATIC_ARMATURE,
            )
            geom = _world_geom(
                belt,
                name=name,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=size,
                pos=[centre_along, 0.0, -0.5 * BOX_THICKNESS_M],
                rgba=rgba,
                mass=1.0,
            )
        self._collide(geom)
        geom.friction = [surface.friction, 0.005, 0.0001]
        return name

    # --- running ----------------------------------------------------------------------------
    def drive(self, t: float) -> None:
        """Set every moving surface to its incline and belt speed at time ``t`` [s]."""
        if not self._belts:
            return
        qpos, qvel = self.data.qpos, self.data.qvel
        for belt in self._belts:
            s = belt.surface
            qpos[belt.hinge_qpos] = s.incline_rad(t)
            qvel[belt.hinge_dof] = s.incline_rate_radps(t)
            qpos[belt.slide_qpos] = 0.0
            qvel[belt.slide_dof] = s.direction * s.speed_mps.value(t)

    def place_robot(self, qpos_robot: np.ndarray) -> None:
        """Put the robot in ``qpos_robot`` (its own layout) at rest at the scenario's start x,
        its lowest foot collision point on the surface there."""
        m, d = self.model, self.data
        d.qpos[: self.robot_nq] = qpos_robot
        d.qvel[:] = 0.0
        self.drive(0.0)
        x = self.scenario.robot.start_x_m
        d.qpos[0] = x
        turn_robot(d.qpos, self.scenario.robot.start_y_m, self.scenario.robot.start_heading_deg)
        mujoco.mj_kinematics(m, d)
        surface = self.scenario.surface_at(x, 0.0)
        assert surface is not None  # checked by Scenario
        d.qpos[2] += surface.height_at(x, 0.0) - _lowest_foot_point(m, d)
        mujoco.mj_forward(m, d)

    def surface_speed_x(self, x: float, t: float) -> float:
        """World-x velocity of the surface under ``x`` at ``t`` [m/s]."""
        return self.scenario.nearest_surface(x, t).velocity_x(t)

    def surface_height_under(self, x: float, t: float) -> tuple[float, Surface]:
        """Height [m] and surface under world ``x`` (the nearest edge's surface over a gap)."""
        surface = self.scenario.nearest_surface(x, t)
        low, high = surface.extent_x(t)
        return surface.height_at(min(max(x, low), high), t), surface


class SurfaceProbe:
    """What :meth:`World.surface_height_under` and the surface's incline and belt speed give,
    for the runner's every step: the same numbers, with the extents, slopes and heights of the
    surfaces whose incline is fixed (all but treadmills) computed once.

    Args:
        world: The world whose scenario's surfaces are probed.
    """

    def __init__(self, world: World) -> None:
        self._world = world
        self._surfaces = world.scenario.surfaces
        self._fixed = []  # per surface: None, or what does not change with t
        for s in self._surfaces:
            if s.kind is SurfaceKind.TREADMILL:
                self._fixed.append(None)
            else:  # incline_rad(t) does not depend on t
                incline = s.incline_rad(0.0)
                self._fixed.append(
                    (s.extent_x(0.0), s.height_m, s.pivot_x_m, math.tan(incline), incline)
                )

    def at(self, x: float, t: float) -> tuple[float, Surface, float, float]:
        """``(height [m], surface, incline [rad], belt speed along it [m/s])`` under ``x``."""
        for surface, fixed in zip(self._surfaces, self._fixed, strict=True):
            low, high = fixed[0] if fixed is not None else surface.extent_x(t)
            if low - 1e-9 <= x <= high + 1e-9:  # Scenario.surface_at
                break
        else:  # over a gap
            height, surface = self._world.surface_height_under(x, t)
            return height, surface, surface.incline_rad(t), surface.velocity_along(t)
        x = min(max(x, low), high)
        if fixed is None:
            height, incline = surface.height_at(x, t), surface.incline_rad(t)
        else:  # Surface.height_at, term by term, with the fixed slope
            _, height_m, pivot_x_m, tan_incline, incline = fixed
            height = height_m + (x - pivot_x_m) * tan_incline
        return height, surface, incline, surface.velocity_along(t)


def _world_joint(body, **attributes):
    """A joint of the world with every attribute stated (unlimited, no spring, no damping)."""
    explicit = {
        "limited": mujoco.mjtLimited.mjLIMITED_FALSE,
        "actfrclimited": mujoco.mjtLimited.mjLIMITED_FALSE,
        "stiffness": [0.0, 0.0, 0.0],
        "damping": [0.0, 0.0, 0.0],
        "frictionloss": 0.0,
        "ref": 0.0,
        "springref": 0.0,
        "margin": 0.0,
        "group": 0,
    }
    return _with(body.add_joint(**attributes), explicit, attributes)


def _world_geom(body, **attributes):
    """A geom of the world with every contact attribute stated (gaitlib's contact stiffness,
    MuJoCo's other defaults): it collides as :meth:`World._collide` says, whatever the file."""
    explicit = {
        "contype": 0,
        "conaffinity": 0,
        "condim": 3,
        "group": GEOM_GROUP_GROUND,
        "priority": 0,
        "friction": list(_FRICTION),
        "solref": list(CONTACT_SOLREF),
        "solimp": list(_SOLIMP),
        "margin": 0.0,
        "gap": 0.0,
        "material": "",
    }
    return _with(body.add_geom(**attributes), explicit, attributes)


def _with(element, explicit: dict, given: dict):
    """``element`` with every ``explicit`` attribute not ``given`` set."""
    for key, value in explicit.items():
        if key not in given:
            setattr(element, key, value)
    return element


def _remove_the_files_world(spec: mujoco.MjSpec) -> None:
    """Delete the world body's own geoms and every body that is not the robot."""
    for geom in list(spec.worldbody.geoms):
        spec.delete(geom)
    for body in list(spec.worldbody.bodies):
        if body.name != PELVIS_BODY:
            spec.delete(body)


def scale_robot(spec: mujoco.MjSpec, scaling: ModelScaling) -> None:
    """Apply model errors to a spec that holds the robot alone (every body but the world).

    Masses and inertias are scaled as MuJoCo compiles them (so a body whose inertia comes from
    its geoms is scaled too): each body gets an explicit inertial with ``mass_scale`` times its
    compiled mass and principal inertia, at the same centre of mass and principal axes. The
    stiffness of each joint in :data:`~gaitlib.sim.names.SPRING_JOINTS` is multiplied by
    ``spring_stiffness_scale``; the springs' rest positions and damping do not change.

    Raises:
        SimulationError: a spring joint is missing from the spec.
    """
    if scaling.mass_scale != 1.0:
        compiled = spec.compile()
        for body in spec.bodies[1:]:  # [0] is the world
            i = body.id
            body.explicitinertial = True
            body.mass = float(compiled.body_mass[i]) * scaling.mass_scale
            body.inertia = compiled.body_inertia[i] * scaling.mass_scale
            body.fullinertia = [math.nan] * 6  # principal inertia about iquat, not a full matrix
            body.ipos = compiled.body_ipos[i].copy()
            body.iquat = compiled.body_iquat[i].copy()
    if scaling.spring_stiffness_scale != 1.0:
        for name in SPRING_JOINTS:
            joint = spec.joint(name)
            if joint is None:
                raise SimulationError(f"the robot has no spring joint {name!r} to scale")
            joint.stiffness = joint.stiffness * scaling.spring_stiffness_scale


def set_sole_friction(spec: mujoco.MjSpec, friction: float | None) -> None:
    """Give the colliding geoms of both foot bodies the sliding friction ``friction`` [-]
    (``None``: leave the model's own). Torsional and rolling coefficients are kept.

    Raises:
        SimulationError: a foot body is missing or has no colliding geom.
    """
    if friction is None:
        return
    for name in FOOT_BODIES:
        body = spec.body(name)
        soles = [g for g in body.geoms if g.contype or g.conaffinity] if body else []
        if not soles:
            raise SimulationError(f"the robot has no colliding geom on {name!r} to give friction")
        for geom in soles:
            geom.friction = [friction, geom.friction[1], geom.friction[2]]


def turn_robot(qpos: np.ndarray, y_m: float, heading_deg: float) -> None:
    """Move the free joint's pelvis to ``y_m`` and turn it by ``heading_deg`` about the world
    vertical (positive towards +y); the joints, and so the pose, are unchanged."""
    qpos[1] = y_m
    if heading_deg:
        half = 0.5 * math.radians(heading_deg)
        turned = np.zeros(4)
        mujoco.mju_mulQuat(turned, np.array([math.cos(half), 0.0, 0.0, math.sin(half)]), qpos[3:7])
        qpos[3:7] = turned


def _lowest_foot_point(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Lowest z [m] of the colliding capsules, spheres and boxes of the foot bodies."""
    lowest = math.inf
    feet = {model.body(f"{side}-foot").id for side in ("left", "right")}
    for g in range(model.ngeom):
        if model.geom_bodyid[g] not in feet or not (
            model.geom_contype[g] or model.geom_conaffinity[g]
        ):
            continue
        kind, size = model.geom_type[g], model.geom_size[g]
        centre, R = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3)
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            z = centre[2] - size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            z = centre[2] - abs(R[2, 2]) * size[1] - size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            z = centre[2] - np.abs(R[2, :]) @ size
        else:
            continue
        lowest = min(lowest, float(z))
    if not math.isfinite(lowest):
        raise SimulationError("the foot bodies have no capsule, sphere or box to stand on")
    return lowest
