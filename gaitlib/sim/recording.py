"""What a run records for its pass criteria (:mod:`gaitlib.sim.criteria`).

:class:`CriteriaRecorder` is driven by :func:`gaitlib.sim.runner.run_scenario`:
:meth:`~CriteriaRecorder.contacts` every 0.5 ms step (foot contacts by surface, touchdowns,
other robot bodies touching a surface) and :meth:`~CriteriaRecorder.sample` at the log rate
(pelvis height, tilt and lateral position, speed relative to the surface, the stance ankle
demand, the requested motor torques). :meth:`~CriteriaRecorder.run_log` turns that into the
:class:`~gaitlib.sim.criteria.RunLog` the criteria read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from gaitlib.sim.criteria import FLOOR, RunLog
from gaitlib.sim.names import FOOT_BODIES, SIDES
from gaitlib.sim.scenario import Scenario
from gaitlib.sim.world import FLOOR_GEOM, World

MIN_FLIGHT_S = 0.05  # a foot must be off the ground this long before a touchdown counts


def pelvis_tilt_rad(quat_wxyz: np.ndarray) -> float:
    """Angle between the pelvis z axis and the world vertical [rad]."""
    _, x, y, _ = quat_wxyz
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)  # R[2, 2]
    return math.acos(min(1.0, max(-1.0, cos_tilt)))


def stance_ankle_demand(controller: object) -> float | Mapping[str, float] | None:
    """The controller's stance-ankle demand before any clip [N·m] if it exposes one
    (``controller.status.stance_ankle_demand_Nm``), else ``None``; keyed by the stance side
    when the status names it (``status.stance``, a :class:`~gaitlib.side.Side`)."""
    status = getattr(controller, "status", None)
    demand = getattr(status, "stance_ankle_demand_Nm", None)
    side = getattr(getattr(status, "stance", None), "value", None)
    if demand is None or side not in SIDES:
        return demand
    return {side: demand}


class CriteriaRecorder:
    """Collects what the criteria need during one run.

    Args:
        world: The compiled world.
        scenario: Its scenario (course, command, heading).
        actuators: Actuator names in actuator index order.
        limit: Motor torque limit per actuator (motor side) [N·m].
    """

    def __init__(
        self, world: World, scenario: Scenario, actuators: list[str], limit: np.ndarray
    ) -> None:
        m = world.model
        self._geom_surface = {m.geom(f"{s.name}-surface").id: s.name for s in scenario.surfaces} | {
            m.geom(FLOOR_GEOM).id: FLOOR
        }
        self._foot = {m.body(name).id: side for side, name in zip(SIDES, FOOT_BODIES, strict=True)}
        self._geom_body = m.geom_bodyid.tolist()
        self._pelvis = world.pelvis
        self._model = m
        # Per geom, as lists (one look-up per contact): the surface it is (an index into
        # _surface_names, -1: none), and what of the robot it is (0, 1: the foot of SIDES[k];
        # 2: another robot body; -1: not the robot, e.g. a test box).
        self._surface_names = list(dict.fromkeys(self._geom_surface.values()))
        number = {name: i for i, name in enumerate(self._surface_names)}
        self._surface_of = [-1] * m.ngeom
        for geom, name in self._geom_surface.items():
            self._surface_of[geom] = number[name]
        self._robot_part = [-1] * m.ngeom
        for geom, body in enumerate(self._geom_body):
            if m.body_rootid[body] == self._pelvis:
                side = self._foot.get(body)
                self._robot_part[geom] = 2 if side is None else SIDES.index(side)
        self._mask = [0] * len(SIDES)  # surfaces under each foot at the last step (bits)
        # Per foot, per surface (bit index): when the foot last touched it [s].
        self._touched = [[-math.inf] * len(self._surface_names) for _ in SIDES]
        self._labels: dict[int, str] = {}  # surface label of a set of surfaces (bits)
        self._rank = {name: i for i, name in enumerate(scenario.course_names)}
        self._actuators = list(actuators)
        self._limit = np.where(np.isfinite(limit) & (limit > 0), limit, np.inf)
        self.course = scenario.course_names
        self.touchdowns: list[tuple[float, str]] = []
        self.foot_contacts: list[tuple[float, str, str]] = []
        self.body_contacts: list[tuple[float, str]] = []
        self._label: dict[str, str | None] = dict.fromkeys(SIDES)
        self._flight_since: dict[str, float | None] = dict.fromkeys(SIDES, None)
        self._seen_bodies: set[str] = set()
        self._rows: list[tuple] = []
        self._ratios: list[np.ndarray] = []
        self.demand_measured = True

    # --- every step ---------------------------------------------------------------------------
    def contacts(self, d: mujoco.MjData, t: float) -> tuple[dict[str, bool], str | None]:
        """Scan the contacts after a step at time ``t``: which feet touch a surface and the
        first other robot body that does (or ``None``); records onsets and touchdowns."""
        masks = [0] * len(SIDES)
        bad = None
        if d.ncon:
            surface_of, part_of = self._surface_of, self._robot_part
            for g1, g2 in d.contact.geom.tolist():
                surface, other = surface_of[g1], g2
                if surface < 0:
                    surface, other = surface_of[g2], g1
                    if surface < 0:
                        continue
                part = part_of[other]
                if part < 0:
                    continue  # something else on a surface (a test box)
                if part < 2:
                    masks[part] |= 1 << surface
                else:
                    body = self._geom_body[other]
                    name = mujoco.mj_id2name(self._model, mujoco.mjtObj.mjOBJ_BODY, body)
                    bad = bad or name
                    if name not in self._seen_bodies:
                        self._seen_bodies.add(name)
                        self.body_contacts.append((t, name))
        feet = {}
        for k, side in enumerate(SIDES):
            mask = masks[k]
            feet[side] = mask != 0
            if mask:
                # Surfaces the foot starts touching: not touched for MIN_FLIGHT_S (a sole across
                # an edge chatters on both sides of it). A foot that only stops touching one of
                # two surfaces has not moved on.
                last, onset, i, bits = self._touched[k], 0, 0, mask
                while bits:
                    if bits & 1:
                        if t - last[i] >= MIN_FLIGHT_S:
                            onset |= 1 << i
                        last[i] = t
                    bits >>= 1
                    i += 1
                if onset:
                    label = self._label_of(onset)
                    if label != self._label[side]:
                        self._label[side] = label
                        self.foot_contacts.append((t, side, label))
                since = self._flight_since[side]
                if since is not None and t - since >= MIN_FLIGHT_S:
                    self.touchdowns.append((t, side))
                self._flight_since[side] = None
            elif self._flight_since[side] is None:
                self._flight_since[side] = t
            self._mask[k] = mask
        return feet, bad

    def _label_of(self, mask: int) -> str:
        """The surface a foot on the surfaces ``mask`` (bits) counts as on: one off the course
        (the first by name), else the furthest along it."""
        label = self._labels.get(mask)
        if label is None:
            names = self._surface_names
            surfaces = {names[i] for i in range(len(names)) if mask >> i & 1}
            off_course = sorted(s for s in surfaces if s not in self._rank)
            label = off_course[0] if off_course else max(surfaces, key=self._rank.get)
            self._labels[mask] = label
        return label

    def touchdowns_by_side(self) -> dict[str, int]:
        return {side: sum(1 for _, s in self.touchdowns if s == side) for side in SIDES}

    # --- at the log rate ----------------------------------------------------------------------
    def sample(
        self,
        t: float,
        *,
        height_m: float,
        quat_wxyz: np.ndarray,
        lateral_m: float,
        speed_rel_mps: float,
        command_mps: float,
        feet: Mapping[str, bool],
        toe_torque_Nm: Mapping[str, float],
        demand: float | Mapping[str, float] | None,
        requested: Mapping[str, float],
    ) -> None:
        """One log sample (see :class:`~gaitlib.sim.criteria.RunLog` for the quantities)."""
        if demand is None or (isinstance(demand, float) and math.isnan(demand)):
            self.demand_measured = False
            by_side = {side: abs(toe_torque_Nm[side]) for side in SIDES}
        elif isinstance(demand, Mapping):  # a side it does not name is no stance ankle
            by_side = {side: abs(float(demand.get(side, math.nan))) for side in SIDES}
        else:  # one stance demand: that of whichever foot is down
            by_side = dict.fromkeys(SIDES, abs(float(demand)))
        side_ankle = [by_side[side] if feet[side] else math.nan for side in SIDES]
        down = [value for value in side_ankle if not math.isnan(value)]
        ankle = max(down) if down else math.nan
        self._rows.append(
            (
                t,
                height_m,
                pelvis_tilt_rad(quat_wxyz),
                lateral_m,
                speed_rel_mps,
                command_mps,
                feet[SIDES[0]],
                feet[SIDES[1]],
                ankle,
                *side_ankle,
            )
        )
        torque = np.array([requested.get(name, 0.0) for name in self._actuators])
        self._ratios.append(np.abs(torque) / self._limit)

    # --- the end ------------------------------------------------------------------------------
    def run_log(self, scenario: Scenario, simulated_s: float) -> RunLog:
        """The recorded run as the criteria read it."""
        rows = np.array(self._rows, dtype=float).reshape(-1, 11)
        ratios = np.array(self._ratios).reshape(-1, len(self._actuators))
        return RunLog(
            t_s=rows[:, 0],
            pelvis_height_m=rows[:, 1],
            pelvis_tilt_rad=rows[:, 2],
            pelvis_lateral_m=rows[:, 3],
            speed_rel_surface_mps=rows[:, 4],
            commanded_speed_mps=rows[:, 5],
            in_contact={SIDES[0]: rows[:, 6] > 0.5, SIDES[1]: rows[:, 7] > 0.5},
            stance_ankle_Nm=rows[:, 8],
            stance_ankle_by_side_Nm={SIDES[0]: rows[:, 9], SIDES[1]: rows[:, 10]},
            ankle_demand_measured=self.demand_measured and bool(self._rows),
            motor_torque_ratio={name: ratios[:, i] for i, name in enumerate(self._actuators)},
            touchdowns=tuple(self.touchdowns),
            foot_contacts=tuple(self.foot_contacts),
            body_contacts=tuple(self.body_contacts),
            course=self.course,
            steady_windows=tuple(
                scenario.robot.speed_profile_mps.constant_spans(scenario.duration_s)
            ),
            duration_s=scenario.duration_s,
            simulated_s=simulated_s,
        )


def speed_along_heading(
    v_world: np.ndarray, surface_along_mps: float, slope_rad: float, heading_rad: float
) -> float:
    """Pelvis speed relative to the surface along the heading and the slope [m/s] (what a
    command means): the horizontal relative velocity along the heading, carried onto the
    slope. With heading 0 it is ``vx cos θ + vz sin θ − belt``."""
    c, s = math.cos(slope_rad), math.sin(slope_rad)
    vx = float(v_world[0]) - surface_along_mps * c
    vz = float(v_world[2]) - surface_along_mps * s
    horizontal = vx * math.cos(heading_rad) + float(v_world[1]) * math.sin(heading_rad)
    return horizontal * c + vz * s
