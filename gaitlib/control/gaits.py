"""What the controller keeps of one gait: per stance domain, the curves and reduced models.

A :class:`ControlGait` is built once per gait when a library is loaded (never inside a tick).
Each :class:`ControlDomain` holds the Bézier coefficients of the nine outputs and of their
phase derivatives, the nominal torques, the sagittal and lateral nominal ALIP steps built
from the gait's ``alip/*`` extras, a built :class:`~gaitlib.alip.AnkleTorqueMPC` and a
lateral :class:`~gaitlib.alip.FootPlacementTable` (read from the gait's
``tables/foot_placement_table`` if the library has one, else built here, about 0.3 s).

:func:`check_gait` refuses a gait that lacks what the controller needs, with a
:class:`LibraryRefusedError` naming the gait and every missing item.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gaitlib.alip import (
    AnkleTorqueMPC,
    FootPlacementTable,
    MPCConfig,
    NominalStep,
    Plane,
    TableGridSpec,
)
from gaitlib.control.domain_mpc import build_domain_mpc
from gaitlib.control.output_dynamics import OUTPUT_NAMES
from gaitlib.control.table_cache import placement_table
from gaitlib.errors import GaitlibError
from gaitlib.model.cassie import CassieModel
from gaitlib.model.pivot import PIVOT_EXTRA, alip_pivot, stale_pivot
from gaitlib.side import Side

__all__ = [
    "REQUIRED_EXTRAS",
    "ControlDomain",
    "ControlGait",
    "Landing",
    "LibraryRefusedError",
    "NominalSample",
    "bernstein_to_power",
    "check_gait",
]

REQUIRED_EXTRAS: tuple[str, ...] = tuple(
    f"alip/{quantity}_{plane}"
    for plane in ("sagittal", "lateral")
    for quantity in ("theta", "L", "r", "rdot")
)
"""Domain extras the controller reads (nominal ALIP quantities, see docs/library-format.md)."""

PLACEMENT_TABLE = "foot_placement_table"


class LibraryRefusedError(GaitlibError):
    """A gait library lacks what the walking controller needs.

    Attributes:
        path: The library file (or ``None``).
        gait_id: The offending gait (or ``None`` for the library as a whole).
        problems: Every problem found, one string each.
    """

    def __init__(self, path: object, gait_id: str | None, problems: list[str]) -> None:
        self.path = path
        self.gait_id = gait_id
        self.problems = list(problems)
        where = f"{path}" if path is not None else "gait library"
        if gait_id is not None:
            where += f" [gait {gait_id}]"
        super().__init__(
            f"{where}: the walking controller cannot use it: {'; '.join(problems)}. Export the "
            "gait with gaitlib.generation.records (it writes the nominal ALIP extras and the "
            "outputs) or pick another library"
        )


def check_gait(gait: object, gait_id: str, path: object = None) -> None:
    """Raise :class:`LibraryRefusedError` unless ``gait`` has everything the controller reads."""
    problems = []
    domains = getattr(gait, "domains", ())
    stances = [getattr(getattr(d, "stance", None), "value", None) for d in domains]
    if sorted(s for s in stances if s) != ["left", "right"] or len(domains) != 2:
        problems.append(f"needs 2 domains, one per stance foot (found stances {stances})")
    if getattr(getattr(gait, "phase", None), "value", None) != "time":
        problems.append("needs a time-based phase (phase = 'time')")
    for k, d in enumerate(domains):
        alpha = np.asarray(getattr(d, "alpha", np.zeros((0, 0))))
        if alpha.ndim != 2 or alpha.shape[0] != len(OUTPUT_NAMES) or alpha.shape[1] < 3:
            problems.append(f"domain {k}: alpha must be 9 × (degree + 1 ≥ 3), is {alpha.shape}")
        elif not np.all(np.isfinite(alpha)):
            problems.append(f"domain {k}: alpha is not finite")
        extras = getattr(d, "extras", {}) or {}
        missing = [name for name in REQUIRED_EXTRAS if name not in extras]
        if missing:
            problems.append(f"domain {k}: missing extras {', '.join(missing)}")
        for name in ("t", "tau", "wrench", "q"):
            if getattr(d, name, None) is None:
                problems.append(f"domain {k}: missing samples {name!r}")
    T = getattr(gait, "step_duration_s", None)
    if not (isinstance(T, float | int) and np.isfinite(T) and 0.1 <= T <= 2.0):
        problems.append(f"step_duration_s = {T!r} outside [0.1, 2] s")
    if problems:
        raise LibraryRefusedError(path, gait_id, problems)


def bernstein_to_power(degree: int) -> np.ndarray:
    """C ((M+1) × (M+1)) with ``alpha @ C`` the power-basis coefficients of Bézier curves.

    ``b(s) = Σ_j alpha_j C(M, j) s^j (1 − s)^(M−j) = Σ_k (alpha @ C)_k s^k``: the tick then
    evaluates b, b' and b'' with three dot products.
    """
    M = degree
    C = np.zeros((M + 1, M + 1))
    for j in range(M + 1):
        for i in range(M - j + 1):  # (1 − s)^(M−j) = Σ_i C(M−j, i) (−s)^i
            C[j, j + i] = math.comb(M, j) * math.comb(M - j, i) * (-1) ** i
    return C


@dataclass(eq=False)
class ControlDomain:
    """One stance domain of a gait, ready for the tick.

    Attributes:
        stance: The stance foot.
        alpha: Output control points (9 × (M+1)).
        mean_height_m: Mean nominal sagittal pendulum length (the constant-height ALIP's H) [m].
        phase_samples: Sample phases s ∈ [0, 1] of the stored trajectory.
        tau_samples: Nominal actuator torques at the samples (N × 10) [N·m].
        sagittal: Nominal sagittal ALIP step.
        lateral: Nominal lateral ALIP step.
        mpc: The built ankle-torque MPC of this stance.
        placement: Lateral foot-placement table of this stance.
        yaw_samples_rad: Pelvis yaw at the samples [rad].
        swing_heading_samples_rad: Heading of the swing contact frame at the samples [rad].
        landing: The nominal state at touchdown the sagittal foothold law linearizes its impact
            about (``None``: the law carries L over the impact unchanged).
    """

    stance: Side
    alpha: np.ndarray
    mean_height_m: float
    phase_samples: np.ndarray
    tau_samples: np.ndarray
    sagittal: NominalStep
    lateral: NominalStep
    mpc: AnkleTorqueMPC
    placement: FootPlacementTable
    yaw_samples_rad: np.ndarray
    swing_heading_samples_rad: np.ndarray
    landing: Landing | None = None

    def __post_init__(self) -> None:
        sag, lat = self.sagittal, self.lateral
        # One packed table so that one interpolation per tick gives every nominal value.
        self._packed = np.column_stack(
            [
                self.tau_samples,
                sag.theta_rad,
                sag.L,
                sag.r_m,
                sag.u_nm,
                lat.theta_rad,
                lat.L,
                self.yaw_samples_rad,
                self.swing_heading_samples_rad,
            ]
        )
        self._rows = list(self._packed)  # per-sample rows (views): no indexing per tick
        self._phases = self.phase_samples.tolist()
        self._n_tau = self.tau_samples.shape[1]

    def nominal(self, s: float) -> NominalSample:
        """Nominal torques and ALIP values at phase ``s`` (linear interpolation, clipped)."""
        s = min(max(s, 0.0), 1.0)
        phases = self._phases
        i = min(max(bisect_right(phases, s) - 1, 0), len(phases) - 2)
        w = (s - phases[i]) / (phases[i + 1] - phases[i])
        row = (1.0 - w) * self._rows[i] + w * self._rows[i + 1]
        n = self._n_tau
        return NominalSample(row[:n], *row[n:].tolist())

    def nominal_torque(self, s: float) -> np.ndarray:
        """Nominal actuator torques (10,) at phase ``s`` [N·m]."""
        return self.nominal(s).tau


@dataclass(frozen=True)
class Landing:
    """The gait's nominal state at the end of a step, where the swing foot lands (world
    frame of the gait, x forward).

    Attributes:
        height_m: CoM height above the stance foot's ALIP pivot [m].
        vz_mps: CoM vertical velocity [m/s].
        vh_mps: CoM forward velocity [m/s].
        rise_m: Height of the swing foot's pivot above the stance one's (``swing_foot_z`` with
            both feet flat) [m].
    """

    height_m: float
    vz_mps: float
    vh_mps: float
    rise_m: float

    @classmethod
    def at(
        cls, robot: CassieModel, q: np.ndarray, v: np.ndarray, stance_frame: str, swing_frame: str
    ) -> Landing:
        """From a configuration and velocity of the design model (Pinocchio). The CoM velocity
        is the model's, not the reduced model's θ̇_c = L/(m r_c²): that one counts the
        centroidal angular momentum as CoM motion (5 % more forward speed at 1.5 m/s)."""
        model = robot.pinocchio
        data = model.createData()
        pin.centerOfMass(model, data, q, v)
        com, vcom = data.com[0], data.vcom[0]
        pin.updateFramePlacements(model, data)
        stance = alip_pivot(robot, stance_frame).world_of(model, data)
        swing = alip_pivot(robot, swing_frame).world_of(model, data)
        return cls(
            float(com[2] - stance[2]),
            float(vcom[2]),
            float(vcom[0]),
            float(swing[2] - stance[2]),
        )


class NominalSample(NamedTuple):
    """The gait's nominal values at one phase (a named tuple: built every tick).

    Attributes:
        tau: Actuator torques (10,) [N·m].
        theta_sagittal_rad, L_sagittal, r_sagittal_m, u_sagittal_nm: Sagittal ALIP values.
        theta_lateral_rad, L_lateral: Lateral ALIP values.
        pelvis_yaw_rad: The gait's pelvis yaw (it sways with the hip yaws) [rad].
        swing_heading_rad: The gait's swing-foot heading [rad].
    """

    tau: np.ndarray
    theta_sagittal_rad: float
    L_sagittal: float
    r_sagittal_m: float
    u_sagittal_nm: float
    theta_lateral_rad: float
    L_lateral: float
    pelvis_yaw_rad: float
    swing_heading_rad: float


@dataclass(eq=False)
class ControlGait:
    """A gait as the controller uses it.

    Attributes:
        gait_id: Its id in the library (or a description for an interpolated gait).
        incline_deg: Incline it was made for [deg].
        speed_mps: Its nominal forward speed [m/s].
        step_duration_s: Step duration T [s].
        domains: By stance foot.
    """

    gait_id: str
    incline_deg: float
    speed_mps: float
    step_duration_s: float
    domains: Mapping[Side, ControlDomain]

    @classmethod
    def from_gait(
        cls,
        gait: object,
        gait_id: str,
        robot: CassieModel,
        mpc_config: MPCConfig,
        path: object = None,
    ) -> ControlGait:
        """Build from a :class:`~gaitlib.library.GaitRecord` or an interpolated gait.

        Raises:
            LibraryRefusedError: the gait lacks what the controller needs, or its nominal ALIP
                data cannot be turned into an MPC or a foot-placement table.
        """
        check_gait(gait, gait_id, path)
        T = float(gait.step_duration_s)
        domains = {}
        for domain in gait.domains:
            stance = Side.of(domain.stance)
            try:
                domains[stance] = _control_domain(domain, stance, T, robot, mpc_config, gait)
            except GaitlibError as err:
                raise LibraryRefusedError(path, gait_id, [f"{stance} stance: {err}"]) from err
        return cls(
            gait_id=gait_id,
            incline_deg=float(gait.incline_deg),
            speed_mps=float(gait.speed_mps),
            step_duration_s=T,
            domains=domains,
        )


def _control_domain(domain, side: Side, T, robot, mpc_config, gait) -> ControlDomain:
    stance = side.value
    mass_kg = robot.total_mass
    alpha = np.array(domain.alpha, dtype=float)
    t = np.asarray(domain.t, dtype=float)
    s = (t - t[0]) / (t[-1] - t[0])
    extras = domain.extras
    q = np.asarray(domain.q, dtype=float)
    swing = _other_foot(domain.contact_frame, stance)
    R, R_swing = _frame_rotations(robot, q, (domain.contact_frame, swing))
    wrench = np.asarray(domain.wrench, dtype=float)
    # The ALIP is about the pivot on the toe axis: docs/decisions/0301-alip-pivot.md
    stale = stale_pivot(robot, domain.contact_frame, q[0], extras.get(PIVOT_EXTRA))
    if stale:  # an older library's: about the sole midpoint
        raise GaitlibError(f"{stale}: `gaitlib refresh-alip FILE` recomputes them")
    offset = np.einsum("nij,j->ni", R, alip_pivot(robot, domain.contact_frame).offset_in_contact_m)
    # u* is the ground moment about the pivot, world y (≈ the toe torque); the moment about the
    # sole midpoint is u* + λ*. The MPC bounds both: docs/decisions/0301-alip-pivot.md
    force, moment = (np.einsum("nij,nj->ni", R, wrench[:, k : k + 3]) for k in (0, 3))
    lever = np.cross(offset, force)[:, 1]
    outputs = np.asarray(extras["outputs"]) if "outputs" in extras else None
    end = alpha[:, -1] if outputs is None else outputs[-1]
    steps = {}
    for plane, horizontal in ((Plane.SAGITTAL, 5), (Plane.LATERAL, 6)):
        name = plane.value
        steps[plane] = NominalStep(
            plane=plane,
            s=s,
            theta_rad=np.asarray(extras[f"alip/theta_{name}"], dtype=float),
            L=np.asarray(extras[f"alip/L_{name}"], dtype=float),
            r_m=np.asarray(extras[f"alip/r_{name}"], dtype=float),
            rdot_mps=np.asarray(extras[f"alip/rdot_{name}"], dtype=float),
            u_nm=moment[:, 1] - lever if plane is Plane.SAGITTAL else np.zeros_like(s),
            step_duration_s=T,
            mass_kg=mass_kg,
            step_vector_m=(float(end[horizontal]), float(end[7])),
            sole_lever_nm=lever if plane is Plane.SAGITTAL else None,
        )
    mpc = build_domain_mpc(mpc_config, steps[Plane.SAGITTAL], robot, domain, swing)
    table_arrays = getattr(gait, "tables", {}).get(f"{PLACEMENT_TABLE}_{stance}")
    if table_arrays is not None:
        placement = FootPlacementTable.from_arrays(dict(table_arrays))
    else:
        placement = placement_table(steps[Plane.LATERAL], TableGridSpec(n_time=13, n_L=17))
    return ControlDomain(
        stance=side,
        alpha=alpha,
        mean_height_m=float(np.mean(steps[Plane.SAGITTAL].r_m)),
        yaw_samples_rad=_pelvis_yaw(q),
        swing_heading_samples_rad=np.unwrap(np.arctan2(R_swing[:, 1, 0], R_swing[:, 0, 0])),
        phase_samples=s,
        tau_samples=np.asarray(domain.tau, dtype=float),
        sagittal=steps[Plane.SAGITTAL],
        lateral=steps[Plane.LATERAL],
        mpc=mpc,
        placement=placement,
        landing=Landing.at(
            robot,
            q[-1],
            np.asarray(domain.v, dtype=float)[-1],
            domain.contact_frame,
            swing,
        ),
    )


def _other_foot(frame: str, stance: str) -> str:
    """The swing foot's contact frame: ``frame`` with the stance side swapped."""
    swing = Side(stance).other.value
    if not frame.startswith(stance):
        raise GaitlibError(f"contact frame {frame!r} does not name the {stance} stance")
    return swing + frame[len(stance) :]


def _pelvis_yaw(q: np.ndarray) -> np.ndarray:
    """Z-Y-X yaw of the base quaternions (x y z w) of configurations ``q`` (N × 21) [rad]."""
    x, y, z, w = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
    return np.unwrap(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _frame_rotations(robot: CassieModel, q: np.ndarray, frames: tuple[str, ...]) -> np.ndarray:
    """World orientation of each of ``frames`` at the configurations ``q`` (N × 21), one
    forward-kinematics pass per configuration: shape (len(frames), N, 3, 3)."""
    model = robot.pinocchio
    data = model.createData()
    fids = [model.getFrameId(frame) for frame in frames]
    rotations = []
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        rotations.append([data.oMf[fid].rotation.copy() for fid in fids])
    return np.array(rotations).transpose(1, 0, 2, 3)
