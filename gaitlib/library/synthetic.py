"""Small synthetic models and gaits, for tests and examples of code that uses libraries.

The records have Cassie's sizes (nq = 27, nv = 26, 10 actuators, 9 outputs, degree 5) and valid
shapes, unit quaternions and increasing times, but random, physically meaningless values. They
let the library, controller and CLI be tested without running an optimization.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitlib.library.domain import DomainRecord, Stance
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.records import GaitRecord, Phase, SolverStats, Table
from gaitlib.library.schema import (
    ALIP_L,
    ALIP_R_C,
    ALIP_THETA_C,
    BASE_NV,
    FOOT_PLACEMENT_TABLE,
    QUATERNION_SLICE,
    default_gait_id,
)

N_JOINTS = 20
N_ACTUATORS = 10
N_OUTPUTS = 9
BEZIER_DEGREE = 5


def synthetic_model(
    *, n_joints: int = N_JOINTS, n_actuators: int = N_ACTUATORS, n_outputs: int = N_OUTPUTS
) -> ModelInfo:
    """Returns a model description with made-up names and a constant armature."""
    return ModelInfo(
        name="synthetic_cassie",
        urdf_sha256="0123456789abcdef" * 4,
        joint_names=tuple(f"joint_{i:02d}" for i in range(n_joints)),
        actuator_names=tuple(f"motor_{i:02d}" for i in range(n_actuators)),
        output_names=tuple(f"output_{i}" for i in range(n_outputs)),
        armature=np.full(BASE_NV + n_joints, 0.01),
    )


def synthetic_gait(
    incline_deg: float,
    speed_mps: float,
    *,
    model: ModelInfo | None = None,
    seed: int = 0,
    n_samples: int = 11,
    degree: int = BEZIER_DEGREE,
    step_duration_s: float = 0.4,
    alpha: Sequence[np.ndarray] | None = None,
    gait_id: str | None = None,
) -> GaitRecord:
    """Returns a two-domain gait (right then left stance) with seeded random samples.

    Args:
        incline_deg: Incline of the gait [deg].
        speed_mps: Speed of the gait [m/s].
        model: Model whose sizes to use; :func:`synthetic_model` by default.
        seed: Seed of the random samples.
        n_samples: Samples per domain.
        degree: Bézier degree.
        step_duration_s: Duration of each domain [s].
        alpha: Bézier coefficients per domain, shape ``(n_outputs, degree + 1)``; random by
            default.
        gait_id: Id; :func:`~gaitlib.library.schema.default_gait_id` by default.
    """
    model = model or synthetic_model()
    rng = np.random.default_rng(seed)
    n_out = len(model.output_names)
    domains = []
    for k, stance in enumerate((Stance.RIGHT, Stance.LEFT)):
        t = np.linspace(k * step_duration_s, (k + 1) * step_duration_s, n_samples)
        q = rng.normal(size=(n_samples, model.nq))
        quaternion = q[:, QUATERNION_SLICE]
        q[:, QUATERNION_SLICE] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
        domain_alpha = rng.normal(size=(n_out, degree + 1)) if alpha is None else alpha[k]
        domains.append(
            DomainRecord(
                stance=stance,
                contact_frame=f"{stance.value}_toe",
                t=t,
                q=q,
                v=rng.normal(size=(n_samples, model.nv)),
                a=rng.normal(size=(n_samples, model.nv)),
                tau=rng.normal(size=(n_samples, len(model.actuator_names))),
                wrench=rng.normal(size=(n_samples, 6)),
                alpha=domain_alpha,
                extras={
                    ALIP_THETA_C: rng.normal(size=n_samples),
                    ALIP_L: rng.normal(size=n_samples),
                    ALIP_R_C: 0.9 + 0.01 * rng.normal(size=n_samples),
                },
            )
        )
    table = Table(
        arrays={"gains": rng.normal(size=(2, 3)), "sample_count": np.arange(3)},
        attrs={"gains_units": "s", "description": "synthetic foot-placement gains"},
    )
    return GaitRecord(
        gait_id=gait_id or default_gait_id(incline_deg, speed_mps),
        incline_deg=incline_deg,
        speed_mps=speed_mps,
        step_duration_s=step_duration_s,
        bezier_degree=degree,
        phase=Phase.TIME,
        friction_coefficient=0.8,
        domains=tuple(domains),
        solver=SolverStats("Solve_Succeeded", 42, 1.5, float(rng.normal()), 1e-9),
        verification={
            "verified": True,
            "max_dynamics_residual": 1e-8,
            "max_foot_slip_m": 1e-5,
            "periodic": True,
        },
        settings={"collocation.nodes": n_samples, "solver": "ipopt", "weights": [1.0, 2.0]},
        tables={FOOT_PLACEMENT_TABLE: table},
    )
