"""Test-only synthetic gaits and states for the controller tests (not a walking gait).

A structurally complete two-domain gait built from the design model: every sample is the
standing pose at rest, the outputs are held at their standing values and the nominal ALIP
quantities come from :func:`gaitlib.alip.synthetic_gait`. It lets the load checks, the fault
handling and the timing be tested without an optimized library.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gaitlib.alip import SyntheticGaitSpec, synthetic_gait
from gaitlib.control.interface import RobotState
from gaitlib.control.output_dynamics import OUTPUT_NAMES, OutputDynamics
from gaitlib.control.state_map import StateMap
from gaitlib.library import DomainRecord, GaitRecord, ModelInfo, SolverStats
from gaitlib.model.cassie import standing_configuration
from gaitlib.model.pivot import PIVOT_EXTRA, alip_pivot


def standing_q(robot) -> np.ndarray:
    return robot.to_pinocchio_q(standing_configuration(robot))


def standing_gait(robot, *, drop_extras: tuple[str, ...] = ()) -> tuple[ModelInfo, GaitRecord]:
    """A two-domain test gait: standing pose at rest, outputs held, synthetic ALIP nominal."""
    q = standing_q(robot)
    dynamics = OutputDynamics(robot)
    data = robot.pinocchio.createData()
    nominal = synthetic_gait(SyntheticGaitSpec(n_samples=11))
    n = 11
    s = np.linspace(0.0, 1.0, n)
    domains = []
    for k, stance in enumerate(("right", "left")):
        y = dynamics.evaluate(q, np.zeros(robot.nv), stance).y
        lateral_sign = -1.0 if stance == "left" else 1.0  # synthetic lateral is left stance
        extras = {
            "outputs": np.tile(y, (n, 1)),
            "alip/theta_sagittal": np.interp(s, nominal.sagittal.s, nominal.sagittal.theta_rad),
            "alip/L_sagittal": np.interp(s, nominal.sagittal.s, nominal.sagittal.L),
            "alip/r_sagittal": np.interp(s, nominal.sagittal.s, nominal.sagittal.r_m),
            "alip/rdot_sagittal": np.interp(s, nominal.sagittal.s, nominal.sagittal.rdot_mps),
            "alip/theta_lateral": -lateral_sign
            * np.interp(s, nominal.lateral.s, nominal.lateral.theta_rad),
            "alip/L_lateral": -lateral_sign * np.interp(s, nominal.lateral.s, nominal.lateral.L),
            "alip/r_lateral": np.interp(s, nominal.lateral.s, nominal.lateral.r_m),
            "alip/rdot_lateral": np.interp(s, nominal.lateral.s, nominal.lateral.rdot_mps),
        }
        pin.framesForwardKinematics(robot.pinocchio, data, q)
        pivot = alip_pivot(robot, robot.description.contact(stance).frame)
        extras[PIVOT_EXTRA] = np.tile(pivot.world_of(robot.pinocchio, data), (n, 1))
        for name in drop_extras:
            extras.pop(name)
        domains.append(
            DomainRecord(
                stance=stance,
                contact_frame=robot.description.contact(stance).frame,
                t=0.4 * (k + s),
                q=np.tile(q, (n, 1)),
                v=np.zeros((n, robot.nv)),
                a=np.zeros((n, robot.nv)),
                tau=np.zeros((n, 10)),
                wrench=np.zeros((n, 6)),
                alpha=np.tile(y[:, None], (1, 6)),
                extras=extras,
            )
        )
    gait = GaitRecord(
        gait_id="incline_00.0deg_speed_0.50mps",
        incline_deg=0.0,
        speed_mps=0.5,
        step_duration_s=0.4,
        bezier_degree=5,
        phase="time",
        friction_coefficient=0.6,
        domains=tuple(domains),
        solver=SolverStats("synthetic", 0, 0.0, 0.0, 0.0),
        verification={"verified": False, "max_dynamics_residual": float("nan")},
    )
    info = ModelInfo(
        name="cassie",
        urdf_sha256=robot.urdf_sha256,
        joint_names=robot.joint_names,
        actuator_names=robot.actuator_names,
        output_names=OUTPUT_NAMES,
        armature=robot.armature,
    )
    return info, gait


def single_gait(pair):
    info, gait = pair
    return info, [gait]


def robot_state(robot, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> RobotState:
    """The RobotState a robot would report (Agility's conventions) for design state (q, v)."""
    return StateMap(robot).robot_state(q, v, t)
