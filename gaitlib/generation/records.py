"""Solution → library record: a verified :class:`GaitSolution` as a record, and back.

The bridge between the optimizer and the file format, so that neither imports the other.

Only verified gaits are exported: :func:`export_gait` refuses a solution whose independent
verification failed (:class:`UnverifiedGaitError`). Each domain carries, besides the required
samples, the nominal ALIP quantities the runtime controller and the notebooks use (extras
``alip/*``), the internal constraint forces and the outputs ``h(q)``.
:func:`solution_from_record` turns such a record back into a solution to warm-start from.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaitlib.alip.reduced_state import reduced_state
from gaitlib.errors import GaitlibError
from gaitlib.generation.errors import UnverifiedGaitError
from gaitlib.library import (
    DomainRecord,
    GaitLibrary,
    GaitRecord,
    ModelInfo,
    Phase,
    SolverStats,
    WriteMode,
    default_gait_id,
    write_library,
)
from gaitlib.model.cassie import CassieModel
from gaitlib.model.outputs import OUTPUT_NAMES
from gaitlib.model.pivot import PIVOT_EXTRA, PIVOT_NAME, alip_pivot
from gaitlib.optimization.hybrid import Side
from gaitlib.optimization.solution import DomainSolution, GaitSolution
from gaitlib.optimization.solution import SolverStats as OptimizerStats
from gaitlib.optimization.spec import GaitSpec
from gaitlib.verification import VerificationReport


def model_info(robot: CassieModel) -> ModelInfo:
    """The ``/model`` group of a library file for ``robot``."""
    return ModelInfo(
        name=robot.description.name,
        urdf_sha256=robot.urdf_sha256,
        joint_names=robot.joint_names,
        actuator_names=robot.actuator_names,
        output_names=OUTPUT_NAMES,
        armature=robot.armature,
    )


def alip_quantities(robot: CassieModel, q: np.ndarray, v: np.ndarray, contact_frame: str):
    """Nominal ALIP quantities at each sample (Pinocchio layout) about the stance foot's ALIP
    points (:mod:`gaitlib.model.pivot`: sagittal on the toe axis, lateral the sole midpoint),
    and the sagittal pivot itself (``alip_pivot_world``, (N, 3) [m]) so that a reader can
    tell which point they are about.

    θ is measured from gravity's direction, so the same definition holds on any incline.
    """
    model = robot.pinocchio
    data = model.createData()
    pivot = alip_pivot(robot, contact_frame)
    forward = np.array([1.0, 0.0, 0.0])  # the walking direction (world x)
    rows, points = [], []
    for qk, vk in zip(q, v, strict=True):
        pin.framesForwardKinematics(model, data, qk)
        p, lateral = pivot.points_of(model, data)
        points.append(p)
        rs = reduced_state(model, data, qk, vk, p, forward_dir=forward, lateral_point_world=lateral)
        rows.append(
            [
                rs.sagittal.theta_rad,
                rs.sagittal.L,
                rs.sagittal.r_m,
                rs.sagittal.rdot_mps,
                rs.lateral.theta_rad,
                rs.lateral.L,
                rs.lateral.r_m,
                rs.lateral.rdot_mps,
            ]
        )
    rows = np.array(rows)
    names = ["theta_sagittal", "L_sagittal", "r_sagittal", "rdot_sagittal"]
    names += ["theta_lateral", "L_lateral", "r_lateral", "rdot_lateral"]
    extras = {f"alip/{n}": rows[:, i] for i, n in enumerate(names)}
    extras[PIVOT_EXTRA] = np.array(points)
    return extras


def refresh_alip_extras(path: Path | str, robot: CassieModel) -> int:
    """Recompute every gait's ``alip/*`` extras of a library file about the current pivot
    (derived data: the gaits themselves are unchanged) and rewrite the file atomically.

    Returns:
        The number of gaits rewritten.
    """
    library = GaitLibrary.open(path)
    gaits = []
    for gait in library.gaits.values():
        domains = tuple(
            d.with_extras(alip_quantities(robot, d.q, d.v, d.contact_frame)) for d in gait.domains
        )
        gaits.append(replace(gait, domains=domains))
    provenance = {**library.provenance, "alip_pivot": PIVOT_NAME}
    write_library(path, library.model, gaits, provenance=provenance, mode=WriteMode.REPLACE)
    return len(gaits)


def to_gait_record(
    solution: GaitSolution,
    report: VerificationReport,
    gait_id: str | None = None,
    settings: Mapping[str, object] | None = None,
) -> GaitRecord:
    """A library record of a verified solution.

    Raises:
        UnverifiedGaitError: the report has failed checks.
    """
    if not report.passed:
        raise UnverifiedGaitError(report)
    spec, robot = solution.spec, solution.robot
    domains = []
    for d, pd in zip(solution.domains, solution.pinocchio_domains, strict=True):
        extras = {
            "internal_forces": d.internal_forces,
            "outputs": d.outputs,
            "q_euler": d.q,
            "v_euler": d.v,
            "a_euler": d.a,
            "contact_multipliers": d.contact_multipliers,
        }
        extras.update(alip_quantities(robot, pd.q, pd.v, d.contact_frame))
        domains.append(
            DomainRecord(
                stance=d.stance.value,
                contact_frame=d.contact_frame,
                t=d.t,
                q=pd.q,
                v=pd.v,
                a=pd.a,
                tau=d.tau,
                wrench=d.wrench,
                alpha=d.alpha,
                extras=extras,
            )
        )
    stats = solution.stats
    verification: dict[str, float | bool] = {
        "verified": True,
        "max_dynamics_residual": float(report["dynamics_node"].value),
    }
    verification.update({k: v for k, v in report.as_dict().items() if k != "verified"})
    all_settings: dict[str, object] = dict(spec.settings())
    all_settings.update(
        {
            "peak_stance_ankle_torque_Nm": solution.peak_stance_ankle_torque_Nm,
            "peak_joint_torque_Nm": solution.peak_joint_torque_Nm,
            "solver_setup_time_s": stats.setup_time_s,
            "worst_constraint_group": stats.worst_group,
        }
    )
    if settings:
        all_settings.update(settings)
    return GaitRecord(
        gait_id=gait_id or default_gait_id(spec.incline_deg, spec.speed_mps),
        incline_deg=spec.incline_deg,
        speed_mps=spec.speed_mps,
        step_duration_s=float(np.mean([d.duration_s for d in solution.domains])),
        bezier_degree=spec.bezier_degree,
        phase=Phase(spec.phase.value),
        friction_coefficient=spec.friction_coefficient,
        domains=tuple(domains),
        solver=SolverStats(
            status=stats.status,
            iterations=stats.iterations,
            wall_time_s=stats.wall_time_s,
            objective=stats.objective,
            max_constraint_violation=stats.max_constraint_violation,
        ),
        verification=verification,
        settings=all_settings,
    )


def export_gait(
    path: Path | str,
    solution: GaitSolution,
    report: VerificationReport | None = None,
    *,
    gait_id: str | None = None,
    mode: WriteMode = WriteMode.UPDATE,
    provenance: Mapping[str, str | float | int] | None = None,
) -> Path:
    """Verify (unless a report is given) and write one gait into a library file (atomic).

    With ``mode=UPDATE`` other gaits of an existing file are kept and a gait with the same id
    is replaced.
    """
    report = report or solution.verify()
    record = to_gait_record(solution, report, gait_id)
    path = Path(path)
    if mode is WriteMode.UPDATE and not path.exists():
        mode = WriteMode.REPLACE
    return write_library(
        path, model_info(solution.robot), [record], provenance=provenance, mode=mode
    )


def solution_from_record(record: GaitRecord, robot: CassieModel) -> GaitSolution:
    """Rebuild a :class:`GaitSolution` from a record written by :func:`export_gait`.

    Used for warm starts; the spec holds the record's settings where they map onto
    :class:`~gaitlib.optimization.spec.GaitSpec` fields.
    """
    needed = ("q_euler", "v_euler", "a_euler", "contact_multipliers", "internal_forces")
    domains = []
    for d in record.domains:
        missing = [k for k in needed if k not in d.extras]
        if missing:
            raise GaitlibError(
                f"gait {record.gait_id!r} lacks {', '.join(missing)}; only gaits written by "
                "`gaitlib generate` or `gaitlib build` can warm-start the optimizer"
            )
        domains.append(
            DomainSolution(
                stance=Side(getattr(d.stance, "value", d.stance)),
                contact_frame=d.contact_frame,
                t=np.asarray(d.t),
                q=np.asarray(d.extras["q_euler"]),
                v=np.asarray(d.extras["v_euler"]),
                a=np.asarray(d.extras["a_euler"]),
                tau=np.asarray(d.tau),
                wrench=np.asarray(d.wrench),
                internal_forces=np.asarray(d.extras["internal_forces"]),
                contact_multipliers=np.asarray(d.extras["contact_multipliers"]),
                alpha=np.asarray(d.alpha),
                outputs=np.asarray(d.extras.get("outputs", np.zeros((len(d.t), 9)))),
            )
        )
    spec = GaitSpec(
        incline_deg=record.incline_deg,
        speed_mps=record.speed_mps,
        step_duration_s=record.step_duration_s,
        bezier_degree=record.bezier_degree,
        friction_coefficient=record.friction_coefficient,
    )
    s = record.solver
    stats = OptimizerStats(
        s.status,
        True,
        s.iterations,
        s.wall_time_s,
        0.0,
        s.objective,
        s.max_constraint_violation,
        "",
    )
    return GaitSolution(spec=spec, robot=robot, domains=tuple(domains), stats=stats)
