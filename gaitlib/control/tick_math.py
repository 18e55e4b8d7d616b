"""The tick's arithmetic around the decisions: targets, heading, ALIP state, tracking torques.

:class:`TickMath` is what :meth:`~gaitlib.control.walking.WalkingController.step` calls
after the output dynamics, in two halves around the decisions that stay in Python (the
surface watch, the footholds' table query and law, the MPC, the toe torque):

* :meth:`TickMath.front`: the step's targets at the phase, the hip-yaw heading corrections
  added, and the ALIP state about the stance foot's pivots;
* :meth:`TickMath.torques`: the footholds' offsets and the slope correction blended into the
  targets, then the output tracking law's torques.

This class is the NumPy reference, made of the collaborators' own methods;
:class:`~gaitlib.control.compiled_tick.CompiledTickMath` computes the same in two compiled C
kernels (held to it to 1e-9 by ``tests/control/test_compiled_tick.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gaitlib.alip import WorldPlanes, world_planes
from gaitlib.control.gaits import NominalSample
from gaitlib.control.heading import HeadingKeeper
from gaitlib.control.output_dynamics import OutputState
from gaitlib.control.placement import FootholdPlanner
from gaitlib.control.step_targets import StepCurves, Targets, onto_slope
from gaitlib.control.tracking import OutputTracker
from gaitlib.model.outputs import Output
from gaitlib.model.pivot import AlipPivot
from gaitlib.side import Side

__all__ = ["TickFront", "TickMath"]

_STANCE_YAW, _SWING_YAW = int(Output.STANCE_HIP_YAW), int(Output.SWING_HIP_YAW)


class TickFront(NamedTuple):
    """What :meth:`TickMath.front` gives.

    Attributes:
        targets: ``(y_d, ẏ_d, ÿ_d)`` with the heading corrections.
        planes: The ALIP state about the stance foot's pivots.
        speed_mps: The CoM speed along the estimated slope, relative to the stance foot [m/s].
        heading_error_rad: The pelvis heading error (``None`` with the heading gain at 0).
    """

    targets: Targets
    planes: WorldPlanes
    speed_mps: float
    heading_error_rad: float | None


class TickMath:
    """The NumPy tick arithmetic (module docstring).

    Args:
        heading: The heading keeper.
        footholds: The foothold planner (its offsets are updated by the caller).
        tracker: The output tracker.
        pivots: The ALIP pivots by stance foot.
        mass_kg: The robot's mass [kg].
    """

    def __init__(
        self,
        heading: HeadingKeeper,
        footholds: FootholdPlanner,
        tracker: OutputTracker,
        pivots: dict[Side, AlipPivot],
        mass_kg: float,
    ) -> None:
        self.heading, self.footholds, self.tracker = heading, footholds, tracker
        self.pivots, self.mass_kg = pivots, mass_kg

    def front(
        self,
        out: OutputState,
        q: np.ndarray,
        curves: StepCurves,
        phase: float,
        nominal: NominalSample,
        stance: Side,
        incline_deg: float,
        late_descent_mps: float,
    ) -> TickFront:
        """Targets at ``phase`` (unclipped) with the heading corrections, and the ALIP state.

        Args:
            out: The outputs at this tick.
            q: The design configuration (21,).
            curves: The step's target curves.
            phase: The phase s [-].
            nominal: The gait's nominal values at the clipped phase.
            stance: The stance foot.
            incline_deg: The estimated incline [deg].
            late_descent_mps: The swing foot's descent past s = 1 [m/s].
        """
        sc = min(max(phase, 0.0), 1.0)
        targets = curves.at(phase, late_descent_mps)
        yd = targets[0]
        heading = self.heading.correct(
            q, sc, yd[_SWING_YAW], nominal.pelvis_yaw_rad, nominal.swing_heading_rad, out, stance
        )
        error = None
        if heading is not None:
            yd[_STANCE_YAW] += heading.stance_yaw_rad
            yd[_SWING_YAW] -= heading.swing_yaw_rad
            error = heading.error_rad
        planes, speed = self.alip(out, stance, incline_deg)
        return TickFront(targets, planes, speed, error)

    def alip(self, out: OutputState, stance: Side, incline_deg: float) -> tuple[WorldPlanes, float]:
        """ALIP coordinates about the stance foot's pivots (:mod:`gaitlib.model.pivot`),
        relative to the surface under them, and the CoM speed along the slope [m/s]."""
        p = out.stance_point_world_m  # the lateral plane's point, the sagittal's on the toe axis
        planes = world_planes(
            self.mass_kg, out.com_world_m, out.com_velocity_world_mps,
            out.angular_momentum_about_com, self.pivots[stance].world(p, out.stance_rotation),
            out.stance_point_velocity_world_mps, p,
        )  # fmt: skip
        slope = math.radians(incline_deg)
        vc = planes.com_velocity_mps
        return planes, float(vc[0] * math.cos(slope) + vc[2] * math.sin(slope))

    def torques(
        self,
        out: OutputState,
        targets: Targets,
        phase: float,
        step_duration_s: float,
        slope: float,
        gait_incline_deg: float,
        toe: int,
        toe_torque_Nm: float,
        nominal_Nm: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(torques (10,), output error (9,))``: the footholds' offsets and the terrain
        height correction added to ``targets`` (in place), then :meth:`OutputTracker.torques`.

        Args:
            phase: The clipped phase [-]; step_duration_s: T [s].
            slope: tan of the estimated incline; gait_incline_deg: the gait's [deg].
            toe, toe_torque_Nm: The stance toe's actuator index and torque [N·m].
            nominal_Nm: The gait's torques at this phase (10,) [N·m].
        """
        footholds = self.footholds
        footholds.add_to(targets, phase, step_duration_s, slope)
        if footholds.config.terrain_height_correction:
            onto_slope(targets, gait_incline_deg, slope, phase, step_duration_s)
        return self.tracker.torques(out, targets, toe, toe_torque_Nm, nominal_Nm)
