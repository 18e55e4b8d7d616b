"""Pass criteria of an experiment, measured from the run's recorded log.

Each criterion is a pure function of a :class:`RunLog` (what :mod:`gaitlib.sim.runner` records;
tests build synthetic ones) and a :class:`Thresholds`, and each can fail:

* ``no_fall``: the pelvis stays ``min_pelvis_height_m`` above the surface under it, its tilt
  from the vertical stays within ``max_pelvis_tilt_deg``, and nothing of the robot but the two
  feet touches a surface (reasons ``fell_pelvis_low``, ``fell_tilted``, ``fell_body_contact``).
* ``on_surface``: the feet touch only surfaces of the scenario's course, never one behind the
  furthest both feet have reached, the pelvis stays within the width of the surface under it,
  and a run that lasts its whole duration ends with a foot on the course's last surface
  (reasons ``left_surface``, ``course_not_completed``).
* ``speed_tracking``: in every steady window of the commanded speed (a constant span of the
  command, less ``window_settle_s`` at its start, at least ``min_window_s`` long) the RMS of
  the per-step speed relative to the surface minus the command is at most
  ``speed_rms_base_mps + speed_rms_fraction · |command|`` (reason ``speed_tracking``). A step
  runs from one touchdown to the next; a window with fewer than two touchdowns counts as one
  step (a robot that stands still while told to walk fails).
* ``ankle_torque``: the stance-ankle demand *before any clip* is within ±``ankle_band_Nm`` for
  at least ``ankle_min_fraction`` of the stance time (any foot down) (reason ``ankle_demand``).
  When the controller does not expose its demand the clipped toe torque is used and the
  criterion is marked not measured.
* ``joint_torque``: no motor's requested torque is at or beyond ``saturation_ratio`` of its
  limit for more than ``max_saturated_fraction`` of the run (reason ``torque_saturated``).

:func:`evaluate` runs them all into a :class:`Verdict`, which goes into ``metrics.json``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from gaitlib.errors import ConfigError

__all__ = [
    "CriterionResult",
    "RunLog",
    "Thresholds",
    "Verdict",
    "ankle_torque",
    "evaluate",
    "joint_torque",
    "no_fall",
    "on_surface",
    "speed_tracking",
]

FLOOR = "floor"  # the catch floor below the surfaces: never on a course


@dataclass(frozen=True)
class Thresholds:
    """What a run must stay within to pass (why these values: docs/decisions/0500-pass-criteria.md).

    Attributes:
        min_pelvis_height_m: Pelvis height above the surface under it [m].
        max_pelvis_tilt_deg: Angle of the pelvis z axis from the world vertical [deg]
            (walking up to 1.9 m/s on the flat belt tilted it 15.2° at most, measured).
        speed_rms_base_mps: Constant part of the speed-tracking bound [m/s].
        speed_rms_fraction: Part of the bound proportional to the command [-].
        window_settle_s: Time skipped at the start of each steady window [s] (about two steps).
        min_window_s: Shortest window, after the settling, that is evaluated [s].
        ankle_band_Nm: The paper's bound on the stance ankle torque (its MPC's) [N·m].
        ankle_min_fraction: Stance time the demand must be within the band [-].
        saturation_ratio: Requested torque over the limit at which a motor counts as
            saturated [-].
        max_saturated_fraction: Longest saturated fraction of the run per motor [-].
    """

    min_pelvis_height_m: float = 0.55
    max_pelvis_tilt_deg: float = 40.0
    speed_rms_base_mps: float = 0.1
    speed_rms_fraction: float = 0.1
    window_settle_s: float = 1.0
    min_window_s: float = 2.0
    ankle_band_Nm: float = 23.0
    ankle_min_fraction: float = 0.95
    saturation_ratio: float = 0.995
    max_saturated_fraction: float = 0.05

    def __post_init__(self) -> None:
        for key, value in self.__dict__.items():
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(key, value, "a finite number >= 0")
        for key in ("ankle_min_fraction", "max_saturated_fraction"):
            if getattr(self, key) > 1:
                raise ConfigError(key, getattr(self, key), "a fraction in [0, 1]")
        if not 0 < self.max_pelvis_tilt_deg < 90:
            raise ConfigError("max_pelvis_tilt_deg", self.max_pelvis_tilt_deg, "(0, 90) deg")


@dataclass(frozen=True)
class RunLog:
    """What the criteria read: samples at the log rate, events at the control rate.

    Sampled arrays share one length N. Events are tuples sorted by time.

    Attributes:
        t_s: Sample times [s].
        pelvis_height_m: Pelvis height above the surface under it [m].
        pelvis_tilt_rad: Angle of the pelvis z axis from the world vertical [rad].
        pelvis_lateral_m: |pelvis y| minus half the width of the surface under it [m]
            (> 0: beside it).
        speed_rel_surface_mps: Pelvis speed relative to the surface, along the heading and the
            slope (what the command means) [m/s].
        commanded_speed_mps: The command [m/s].
        in_contact: By side, whether that foot touches a surface (N,) bool.
        stance_ankle_Nm: The stance ankle torque or demand at each sample, NaN with no foot
            down [N·m].
        ankle_demand_measured: ``stance_ankle_Nm`` is the controller's demand before any clip
            (else the clipped joint torque).
        stance_ankle_by_side_Nm: By side, that ankle's value while its foot is down, NaN
            otherwise (optional: without it the criterion reports the overall figures only).
        motor_torque_ratio: By motor, requested torque over its limit (N,) [-].
        touchdowns: ``(t_s, side)`` of each touchdown.
        foot_contacts: ``(t_s, side, surface)`` whenever a foot starts touching a surface,
            after ``MIN_FLIGHT_S`` (50 ms) off it (``"floor"`` for the catch floor).
        body_contacts: ``(t_s, body)`` of robot bodies other than the feet touching a surface.
        course: The surfaces the robot must keep to, in order.
        steady_windows: ``(t0_s, t1_s, command_mps)`` spans of constant command.
        duration_s: The scenario's duration [s].
        simulated_s: How long the run lasted [s].
    """

    t_s: np.ndarray
    pelvis_height_m: np.ndarray
    pelvis_tilt_rad: np.ndarray
    pelvis_lateral_m: np.ndarray
    speed_rel_surface_mps: np.ndarray
    commanded_speed_mps: np.ndarray
    in_contact: Mapping[str, np.ndarray]
    stance_ankle_Nm: np.ndarray
    ankle_demand_measured: bool
    stance_ankle_by_side_Nm: Mapping[str, np.ndarray] = field(default_factory=dict)
    motor_torque_ratio: Mapping[str, np.ndarray] = field(default_factory=dict)
    touchdowns: tuple[tuple[float, str], ...] = ()
    foot_contacts: tuple[tuple[float, str, str], ...] = ()
    body_contacts: tuple[tuple[float, str], ...] = ()
    course: tuple[str, ...] = ()
    steady_windows: tuple[tuple[float, float, float], ...] = ()
    duration_s: float = 0.0
    simulated_s: float = 0.0

    @property
    def completed(self) -> bool:
        """The run lasted its whole duration (not ended early by a fall)."""
        return self.simulated_s >= self.duration_s - 1e-6


@dataclass(frozen=True)
class CriterionResult:
    """One criterion's outcome.

    Attributes:
        name: ``no_fall``, ``on_surface``, ``speed_tracking``, ``ankle_torque``,
            ``joint_torque``.
        passed: Whether the run meets it.
        reason: Why it failed (a short code, e.g. ``left_surface``), ``None`` if it passed.
        detail: What was measured, in words with numbers and units.
        measured: ``False`` when the quantity was not available and a stand-in was used.
        values: The numbers (per window for speed tracking).
    """

    name: str
    passed: bool
    reason: str | None
    detail: str
    measured: bool = True
    values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Verdict:
    """Every criterion of a run."""

    results: tuple[CriterionResult, ...]

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def reasons(self) -> list[str]:
        """Failure codes in criterion order (empty when the run passes)."""
        return [r.reason for r in self.results if not r.passed and r.reason]

    def to_dict(self) -> dict:
        return {
            "passed": self.passed,
            "reasons": self.reasons,
            "criteria": {
                r.name: {
                    "passed": r.passed,
                    "reason": r.reason,
                    "measured": r.measured,
                    "detail": r.detail,
                    **r.values,
                }
                for r in self.results
            },
        }


def _ok(name: str, detail: str, **kw) -> CriterionResult:
    return CriterionResult(name, True, None, detail, **kw)


def _fail(name: str, reason: str, detail: str, **kw) -> CriterionResult:
    return CriterionResult(name, False, reason, detail, **kw)


def no_fall(log: RunLog, th: Thresholds = Thresholds()) -> CriterionResult:
    """Pelvis high enough, upright enough, and nothing but the feet on a surface."""
    name = "no_fall"
    low = np.flatnonzero(log.pelvis_height_m < th.min_pelvis_height_m)
    if low.size:
        i = int(low[0])
        return _fail(
            name,
            "fell_pelvis_low",
            f"pelvis {log.pelvis_height_m[i]:.3f} m above the surface at t = {log.t_s[i]:.2f} s "
            f"(< {th.min_pelvis_height_m:g} m)",
            values={"time_s": float(log.t_s[i])},
        )
    limit = math.radians(th.max_pelvis_tilt_deg)
    tilted = np.flatnonzero(log.pelvis_tilt_rad > limit)
    if tilted.size:
        i = int(tilted[0])
        return _fail(
            name,
            "fell_tilted",
            f"pelvis tilted {math.degrees(log.pelvis_tilt_rad[i]):.1f}° from the vertical at "
            f"t = {log.t_s[i]:.2f} s (> {th.max_pelvis_tilt_deg:g}°)",
            values={"time_s": float(log.t_s[i])},
        )
    if log.body_contacts:
        t, body = log.body_contacts[0]
        return _fail(
            name,
            "fell_body_contact",
            f"{body} touched a surface at t = {t:.2f} s",
            values={"time_s": float(t)},
        )
    tilt = float(np.max(log.pelvis_tilt_rad)) if log.pelvis_tilt_rad.size else 0.0
    height = float(np.min(log.pelvis_height_m)) if log.pelvis_height_m.size else math.nan
    return _ok(
        name,
        f"lowest pelvis {height:.3f} m, largest tilt {math.degrees(tilt):.1f}°",
        values={"min_pelvis_height_m": height, "max_pelvis_tilt_deg": math.degrees(tilt)},
    )


def on_surface(log: RunLog, th: Thresholds = Thresholds()) -> CriterionResult:
    """Feet on the course only, never back behind where both feet have been, pelvis not beside
    the surface, and (for a full-length run) the course's last surface reached."""
    name = "on_surface"
    rank = {s: i for i, s in enumerate(log.course)}
    touched: dict[int, set[str]] = {}  # course index → sides that have touched it
    boarded = 0  # furthest course index both feet have touched
    reached = 0  # furthest course index any foot has touched
    for t, side, surface in log.foot_contacts:
        if surface not in rank:
            return _fail(
                name,
                "left_surface",
                f"{side} foot touched {surface} (not on the course "
                f"{' → '.join(log.course)}) at t = {t:.2f} s",
                values={"time_s": float(t)},
            )
        k = rank[surface]
        if k < boarded:
            return _fail(
                name,
                "left_surface",
                f"{side} foot stepped back onto {surface} from {log.course[boarded]} at "
                f"t = {t:.2f} s",
                values={"time_s": float(t)},
            )
        touched.setdefault(k, set()).add(side)
        reached = max(reached, k)
        if len(touched[k]) == 2:
            boarded = max(boarded, k)
    beside = np.flatnonzero(log.pelvis_lateral_m > 0)
    if beside.size:
        i = int(beside[0])
        return _fail(
            name,
            "left_surface",
            f"pelvis {log.pelvis_lateral_m[i]:.2f} m beside the surface at t = {log.t_s[i]:.2f} s",
            values={"time_s": float(log.t_s[i])},
        )
    if log.completed and log.course and reached < len(log.course) - 1:
        return _fail(
            name,
            "course_not_completed",
            f"reached {log.course[reached]}, not {log.course[-1]}, by the end "
            f"(t = {log.simulated_s:.1f} s)",
        )
    return _ok(name, f"on {' → '.join(log.course[: reached + 1])}")


def _step_speeds(log: RunLog, t0: float, t1: float) -> list[float]:
    """Mean speed relative to the surface over each step that lies within [t0, t1]."""
    times = sorted(t for t, _ in log.touchdowns if t0 <= t <= t1)
    inside = (log.t_s >= t0) & (log.t_s < t1)
    if len(times) < 2:
        return [float(np.mean(log.speed_rel_surface_mps[inside]))] if inside.any() else []
    speeds = []
    for a, b in itertools.pairwise(times):
        sel = (log.t_s >= a) & (log.t_s < b)
        if sel.any():
            speeds.append(float(np.mean(log.speed_rel_surface_mps[sel])))
    return speeds


def speed_tracking(log: RunLog, th: Thresholds = Thresholds()) -> CriterionResult:
    """Per-step speed error RMS within ``base + fraction · |command|`` in every steady window."""
    name = "speed_tracking"
    windows = []
    worst = None
    for w0, w1, command in log.steady_windows:
        t0, t1 = w0 + th.window_settle_s, min(w1, log.simulated_s)
        if t1 - t0 < th.min_window_s:
            continue
        speeds = _step_speeds(log, t0, t1)
        if not speeds:
            continue
        rms = float(np.sqrt(np.mean((np.array(speeds) - command) ** 2)))
        limit = th.speed_rms_base_mps + th.speed_rms_fraction * abs(command)
        entry = {
            "t0_s": round(t0, 3),
            "t1_s": round(t1, 3),
            "command_mps": command,
            "steps": len(speeds),
            "rms_error_mps": rms,
            "limit_mps": limit,
            "passed": rms <= limit,
        }
        windows.append(entry)
        if rms > limit and worst is None:
            worst = entry
    values = {"windows": windows}
    if not windows:
        return _ok(name, "no steady window long enough to evaluate", measured=False, values=values)
    if worst is not None:
        return _fail(
            name,
            "speed_tracking",
            f"RMS speed error {worst['rms_error_mps']:.3f} m/s over {worst['steps']} steps at "
            f"{worst['command_mps']:g} m/s in {worst['t0_s']:g}–{worst['t1_s']:g} s "
            f"(> {worst['limit_mps']:.3f} m/s)",
            values=values,
        )
    return _ok(
        name,
        "RMS speed errors "
        + ", ".join(f"{w['rms_error_mps']:.3f}/{w['limit_mps']:.2f}" for w in windows)
        + " m/s",
        values=values,
    )


def ankle_torque(log: RunLog, th: Thresholds = Thresholds()) -> CriterionResult:
    """Stance ankle demand within ±band for at least the required fraction of stance time."""
    name = "ankle_torque"
    stance = ~np.isnan(log.stance_ankle_Nm)
    measured = log.ankle_demand_measured
    source = "demand before any clip" if measured else "clipped torque (demand not exposed)"
    if not stance.any():
        return _ok(name, "no stance time", measured=measured)
    value = np.abs(log.stance_ankle_Nm[stance])
    within = float(np.mean(value <= th.ankle_band_Nm + 1e-9))
    figures = _ankle_figures(value, th.ankle_band_Nm)
    peak = figures["max_stance_ankle_demand_Nm"]
    values = {"fraction_within_band": within, "max_abs_Nm": peak, **figures}
    by_side = {}
    for side, samples in log.stance_ankle_by_side_Nm.items():
        down = np.abs(samples[~np.isnan(samples)])
        by_side[side] = _ankle_figures(down, th.ankle_band_Nm) if down.size else None
    if by_side:
        values["by_side"] = by_side
    detail = (
        f"{source}: within ±{th.ankle_band_Nm:g} N·m for {100 * within:.1f} % of stance "
        f"(needs ≥ {100 * th.ankle_min_fraction:g} %), max {peak:.1f} N·m"
    )
    if within < th.ankle_min_fraction:
        return _fail(name, "ankle_demand", detail, measured=measured, values=values)
    return _ok(name, detail, measured=measured, values=values)


def _ankle_figures(value: np.ndarray, band_Nm: float) -> dict[str, float]:
    """The demand's peak and the fraction of stance samples at or beyond the bound (where a
    clipped command sits on it)."""
    return {
        "max_stance_ankle_demand_Nm": float(np.max(value)),
        "stance_ankle_saturated_fraction": float(np.mean(value >= band_Nm - 1e-9)),
    }


def joint_torque(log: RunLog, th: Thresholds = Thresholds()) -> CriterionResult:
    """No motor saturated for more than the allowed fraction of the run."""
    name = "joint_torque"
    fractions = {
        motor: float(np.mean(np.abs(ratio) >= th.saturation_ratio)) if len(ratio) else 0.0
        for motor, ratio in log.motor_torque_ratio.items()
    }
    values = {"saturated_fraction": fractions}
    if not fractions:
        return _ok(name, "no torques recorded", measured=False, values=values)
    motor = max(fractions, key=fractions.get)
    detail = f"most saturated: {motor} {100 * fractions[motor]:.1f} % of the run"
    if fractions[motor] > th.max_saturated_fraction:
        return _fail(
            name,
            "torque_saturated",
            detail + f" (> {100 * th.max_saturated_fraction:g} %)",
            values=values,
        )
    return _ok(name, detail, values=values)


CRITERIA = (no_fall, on_surface, speed_tracking, ankle_torque, joint_torque)


def evaluate(log: RunLog, thresholds: Thresholds | None = None) -> Verdict:
    """Every criterion of :data:`CRITERIA` on ``log``."""
    th = thresholds or Thresholds()
    return Verdict(tuple(criterion(log, th) for criterion in CRITERIA))
