"""Reading a library for people: a summary table, and independent re-verification of its gaits.

:func:`inspect_library` lists each gait's operating point, step time, peak stance-ankle torque,
verification and solver cost. :func:`validate_library` re-runs the independent verifier
(:func:`gaitlib.verification.verify_gait`) on every gait from its stored samples only.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gaitlib.library.reader import GaitLibrary
from gaitlib.library.records import GaitRecord

PEAK_ANKLE_KEY = "peak_stance_ankle_torque_Nm"


def stance_ankle_column(actuator_names: tuple[str, ...], stance: str) -> int | None:
    """Column of ``tau`` holding the stance ankle (Cassie: toe, ``"<side>-foot"``) torque."""
    for name in (f"{stance}-foot", f"{stance}-toe", f"{stance}_toe", f"{stance}-ankle"):
        if name in actuator_names:
            return actuator_names.index(name)
    return None


def peak_stance_ankle_torque_Nm(record: GaitRecord, actuator_names: tuple[str, ...]) -> float:
    """Largest |stance ankle torque| [N·m]: the stored setting, else from the samples (or NaN)."""
    if PEAK_ANKLE_KEY in record.settings:
        return float(record.settings[PEAK_ANKLE_KEY])
    peaks = []
    for domain in record.domains:
        column = stance_ankle_column(actuator_names, domain.stance.value)
        if column is None:
            return math.nan
        peaks.append(float(np.abs(domain.tau[:, column]).max()))
    return max(peaks)


def inspect_library(path: Path | str) -> str:
    """A readable summary of a library file: provenance, then one line per gait.

    Columns: gait id, incline [deg], speed [m/s], step time [s], peak stance-ankle torque
    [N·m], verified (yes/NO) with the worst verified dynamics residual [N, N·m], solver wall
    time [s] and iterations.

    Raises:
        LibraryFileError: The file is missing, corrupt or not a library.
    """
    library = GaitLibrary.open(path)
    names = library.model.actuator_names
    prov = library.provenance
    lines = [
        f"{library.path}: {len(library)} gaits, model {library.model.name} "
        f"(urdf {library.model.urdf_sha256[:12]}), schema {library.schema_version}, "
        f"written by gaitlib {library.gaitlib_version or '?'} on {library.modified_utc or '?'}",
    ]
    if "recipe_sha256" in prov:
        lines.append(
            f"recipe {prov.get('recipe_name', '?')} (sha256 {str(prov['recipe_sha256'])[:12]}), "
            f"command: {prov.get('command', '?')}"
        )
    width = max([7, *(len(g) for g in library.gait_ids)])
    header = (
        f"{'gait id':<{width}}  {'incline':>7}  {'speed':>5}  {'step':>5}  {'ankle':>7}  "
        f"{'verified':>8}  {'residual':>9}  {'time':>6}  {'iter':>5}"
    )
    units = (
        f"{'':<{width}}  {'[deg]':>7}  {'[m/s]':>5}  {'[s]':>5}  {'[N·m]':>7}  {'':>8}  "
        f"{'[N, N·m]':>9}  {'[s]':>6}  {'':>5}"
    )
    lines += [header, units]
    for gait in library:
        residual = float(gait.verification["max_dynamics_residual"])
        edited = " (edited)" if gait.settings.get("edit.reoptimized") is False else ""
        lines.append(
            f"{gait.gait_id:<{width}}  {gait.incline_deg:>7.2f}  {gait.speed_mps:>5.2f}  "
            f"{gait.step_duration_s:>5.3f}  {peak_stance_ankle_torque_Nm(gait, names):>7.2f}  "
            f"{'yes' if gait.verified else 'NO':>8}  {residual:>9.2e}  "
            f"{gait.solver.wall_time_s:>6.1f}  {gait.solver.iterations:>5d}{edited}"
        )
    return "\n".join(lines)


def validate_library(path: Path | str, robot=None) -> tuple[bool, str]:
    """Re-verifies every gait of a library from its stored samples (no optimizer involved).

    Args:
        path: The library file.
        robot: The design model (:func:`gaitlib.model.cassie.load_cassie` by default).

    Returns:
        ``(ok, report)``: whether every gait passed, and a text report with one line per gait
        and the full check table of each gait that failed.

    Raises:
        LibraryFileError: The file is missing, corrupt or not a library.
    """
    from gaitlib.verification import verify_gait

    library = GaitLibrary.open(path)
    if robot is None:
        from gaitlib.model.cassie import load_cassie

        robot = load_cassie()
    lines = [f"{library.path}: re-verifying {len(library)} gaits from their samples"]
    if library.model.urdf_sha256 != robot.urdf_sha256:
        lines.append(
            f"model mismatch: the file was made for urdf {library.model.urdf_sha256[:12]}, the "
            f"verifier's model is {robot.urdf_sha256[:12]}; the gaits cannot be checked"
        )
        return False, "\n".join(lines)
    ok = True
    for gait in library:
        try:
            report = verify_gait(
                robot,
                gait.domains,
                incline_deg=gait.incline_deg,
                speed_mps=gait.speed_mps,
                friction_coefficient=gait.friction_coefficient,
                min_normal_force_fraction=float(
                    gait.settings.get("min_normal_force_fraction", 0.0)
                ),
            )
        except Exception as err:  # malformed samples: report, go on with the next gait
            ok = False
            lines.append(f"FAILED {gait.gait_id}: could not verify ({type(err).__name__}: {err})")
            continue
        if report.passed:
            residual = report["dynamics_node"].value
            lines.append(f"ok     {gait.gait_id}: dynamics residual {residual:.2e} N, N·m")
        else:
            ok = False
            failed = ", ".join(
                f"{c.name} = {c.value:.3g} (limit {c.limit:.3g})" for c in report.failures()
            )
            lines.append(f"FAILED {gait.gait_id}: {failed}")
            lines.append(report.table())
    lines.append("all gaits pass" if ok else "some gaits FAILED")
    return ok, "\n".join(lines)
