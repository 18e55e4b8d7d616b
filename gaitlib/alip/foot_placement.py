"""Lateral foot placement with the variable-height ALIP: the paper's numerical procedure.

The model has no closed form, so the foothold is found numerically (robust-walking-paper,
section "Lateral Stabilization of the Robot"):

1. From the current state (θ_c, L) with ``t_left`` seconds left in the step, Euler-integrate
   to the end of the step, apply the impact map (:func:`~gaitlib.alip.impact.impact_map`) for
   a candidate stance→swing lateral offset y, and Euler-integrate through the whole next step.
   This predicts L (or θ_c) at the end of the next step, before its impact.
2. Do it for two nearby candidates y₁ (the nominal foothold) and y₂ = y₁ ± δ, giving
   (y₁, L₁) and (y₂, L₂).
3. Interpolate linearly to the foothold that gives the desired value:
   ``y_des = y₁ + (L_des − L₁) / slope``, ``slope = (L₂ − L₁) / (y₂ − y₁)``
   (or the same with θ_des, θ₁, θ₂).

Signs and axes are those of the lateral plane (:mod:`gaitlib.alip.dynamics`): y is along the
robot's left axis, so the swing foot of a left-stance step lands at y < 0. The current step
uses the nominal r*_c(s) of this step and the next step the one of the following step
(:meth:`~gaitlib.alip.nominal.NominalStep.next_step`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.height import check_positive
from gaitlib.alip.impact import impact_map
from gaitlib.alip.integration import EulerPlan, step_times
from gaitlib.alip.nominal import NominalStep
from gaitlib.errors import ConfigError, GaitlibError

__all__ = [
    "FootPlacement",
    "FootPlacementConfig",
    "FootPlacementError",
    "LateralFootPlacement",
    "PlacementTarget",
]

_TIME_TOLERANCE_S = 1e-9
"""How far ``t_left_s`` may leave [0, T] before it is refused (rounding of a phase) [s]."""


class PlacementTarget(enum.Enum):
    """Which end-of-next-step quantity the foothold regulates."""

    ANGULAR_MOMENTUM = "angular_momentum"
    """L at the end of the next step equals L_des [kg·m²/s]."""
    COM_ANGLE = "com_angle"
    """θ_c at the end of the next step equals θ_des [rad]."""


class FootPlacementError(GaitlibError):
    """The two candidate footholds predict (nearly) the same value: the slope is degenerate.

    Attributes:
        slope: The finite-difference slope (value units per m) that was too small.
        candidates_m: The two candidate lateral offsets (y₁, y₂) [m].
    """

    def __init__(self, slope: float, candidates_m: tuple[float, float]) -> None:
        self.slope = slope
        self.candidates_m = candidates_m
        super().__init__(
            f"foot placement slope {slope!r} between candidates {candidates_m} m is degenerate: "
            "the state is outside the range where the foothold controls the next step; increase "
            "candidate_offset_m or check the state"
        )


@dataclass(frozen=True)
class FootPlacementConfig:
    """Settings of the numerical foot-placement procedure.

    Attributes:
        dt_s: Euler step [s] (the paper integrates with explicit Euler).
        candidate_offset_m: Distance δ between the two candidates [m], non-zero; y₂ is placed
            on the side of y₁ away from the stance foot, ``y₂ = y₁ + copysign(δ, y₁)``, so that
            the laws of the two stance legs are exact mirror images.
        target: Regulate L or θ_c at the end of the next step.
        step_height_m: Height of the next foothold above the stance foot, the P_z of the step
            vector [m]; ``None`` (default) takes the nominal step's own P_z
            (``NominalStep.step_vector_m[1]``: 0 on flat ground, 0.21 m for the 20° gait at
            1.5 m/s).
        refinements: Secant iterations after the paper's single interpolation (0 = the paper).
            Each one predicts the last foothold and re-interpolates through the two latest
            points, removing the error from the curvature of the prediction in y.
    """

    dt_s: float = 1e-3
    candidate_offset_m: float = 0.01
    target: PlacementTarget = PlacementTarget.ANGULAR_MOMENTUM
    step_height_m: float | None = None
    refinements: int = 0

    def __post_init__(self) -> None:
        dt = check_positive("dt_s", self.dt_s)
        if dt > 0.05:
            raise ConfigError("dt_s", self.dt_s, "a step in (0, 0.05] s")
        offset = self.candidate_offset_m
        if not (math.isfinite(offset) and 1e-5 <= abs(offset) <= 0.1):
            raise ConfigError("candidate_offset_m", offset, "|δ| in [1e-5, 0.1] m")
        if not isinstance(self.target, PlacementTarget):
            raise ConfigError("target", self.target, "a PlacementTarget member")
        height = self.step_height_m
        if height is not None and not (math.isfinite(height) and abs(height) <= 0.5):
            raise ConfigError("step_height_m", self.step_height_m, "a number in [-0.5, 0.5] m")
        if not (isinstance(self.refinements, int) and 0 <= self.refinements <= 10):
            raise ConfigError("refinements", self.refinements, "an integer in [0, 10]")


@dataclass(frozen=True)
class FootPlacement:
    """Result of the procedure for one state.

    Attributes:
        y_des_m: Stance→swing lateral offset of the next foothold [m].
        candidates_m: The candidates (y₁, y₂) [m].
        predicted: Predicted end-of-next-step values (L₁, L₂) [kg·m²/s] or (θ₁, θ₂) [rad].
        target_value: L_des [kg·m²/s] or θ_des [rad].
        target: Which quantity was regulated.
    """

    y_des_m: float
    candidates_m: tuple[float, float]
    predicted: tuple[float, float]
    target_value: float
    target: PlacementTarget


class LateralFootPlacement:
    """The numerical foot-placement law of one nominal step (build once, solve per state).

    Args:
        nominal: Nominal step of the current stance in the lateral plane.
        config: Integration step, candidate spacing and target.
        target_value: L_des [kg·m²/s] or θ_des [rad] at the end of the next step; default the
            next step's nominal end value (L* or θ* at s = 1 of :meth:`NominalStep.next_step`).
    """

    def __init__(
        self,
        nominal: NominalStep,
        config: FootPlacementConfig = FootPlacementConfig(),
        target_value: float | None = None,
    ) -> None:
        self.nominal = nominal
        self.config = config
        self.mass_kg = nominal.mass_kg
        self.step_duration_s = nominal.step_duration_s
        following = nominal.next_step()
        if target_value is None:
            end = following.L if config.target is PlacementTarget.ANGULAR_MOMENTUM else None
            end = following.theta_rad if end is None else end
            target_value = float(end[-1])
        if not math.isfinite(target_value):
            raise ConfigError("target_value", target_value, "a finite number")
        self.target_value = float(target_value)
        self.nominal_foot_m = float(nominal.step_vector_m[0])
        height = config.step_height_m
        self.step_height_m = float(nominal.step_vector_m[1] if height is None else height)
        self._height = nominal.height
        self._r_end = float(self._height.r(1.0))
        self._rdot_end = float(self._height.rdot(1.0))
        T = self.step_duration_s
        self._next_plan = EulerPlan(
            step_times(0.0, T, config.dt_s),
            following.height,
            self.mass_kg,
            gravity_mps2=nominal.gravity_mps2,
        )

    def current_step_plan(self, t_left_s: float) -> EulerPlan:
        """Euler coefficients from ``T − t_left_s`` to the end of the current step."""
        T = self.step_duration_s
        t_left = float(t_left_s)
        if not (-_TIME_TOLERANCE_S <= t_left <= T + _TIME_TOLERANCE_S):
            raise ConfigError("t_left_s", t_left_s, f"a time left in [0, {T}] s")
        start = min(max(T - t_left, 0.0), T)
        return EulerPlan(
            step_times(start, T, self.config.dt_s),
            self._height,
            self.mass_kg,
            gravity_mps2=self.nominal.gravity_mps2,
        )

    def predict(
        self,
        t_left_s: float,
        theta_rad: ArrayLike,
        L: ArrayLike,
        y_foot_m: ArrayLike,
        plan: EulerPlan | None = None,
    ) -> tuple[NDArray[np.float64] | float, NDArray[np.float64] | float]:
        """State at the end of the next step, before its impact, for a foothold y.

        Args:
            t_left_s: Time left in the current step [s], in [0, T].
            theta_rad: Current lateral θ_c [rad] (scalar or 1-D batch).
            L: Current lateral L [kg·m²/s], same shape.
            y_foot_m: Candidate lateral offset of the next foothold [m] (broadcast).
            plan: A precomputed :meth:`current_step_plan` for this ``t_left_s`` (optional).

        Returns:
            ``(θ_c, L)`` at the end of the next step.
        """
        plan = self.current_step_plan(t_left_s) if plan is None else plan
        theta_minus, L_minus = plan.run(_as_state(theta_rad), _as_state(L))
        after = impact_map(
            theta_minus,
            L_minus,
            self._r_end,
            self._rdot_end,
            (y_foot_m, self.step_height_m),
            self.mass_kg,
        )
        theta_plus, L_plus = after.theta_rad, after.L
        if isinstance(theta_plus, np.ndarray) and theta_plus.ndim == 0:
            theta_plus, L_plus = float(theta_plus), float(L_plus)
        return self._next_plan.run(theta_plus, L_plus)

    def solve(self, t_left_s: float, theta_rad: float, L: float) -> FootPlacement:
        """Foothold for one state by the two-candidate procedure.

        Args:
            t_left_s: Time left in the current step [s], in [0, T].
            theta_rad: Current lateral θ_c [rad].
            L: Current lateral L [kg·m²/s].

        Returns:
            The foothold and the numbers it was interpolated from.

        Raises:
            ConfigError: ``t_left_s`` is outside [0, T] or the state is not finite.
            FootPlacementError: The two candidates predict the same value.
        """
        if not (math.isfinite(theta_rad) and math.isfinite(L)):
            raise ConfigError("(theta_rad, L)", (theta_rad, L), "a finite state")
        y_des, candidates, predicted = self._interpolate(t_left_s, float(theta_rad), float(L))
        return FootPlacement(
            y_des_m=float(y_des),
            candidates_m=candidates,
            predicted=(float(predicted[0]), float(predicted[1])),
            target_value=self.target_value,
            target=self.config.target,
        )

    def solve_batch(
        self, t_left_s: float, theta_rad: ArrayLike, L: ArrayLike
    ) -> NDArray[np.float64]:
        """Footholds y_des [m] for a 1-D batch of states sharing one ``t_left_s``."""
        theta = np.array(theta_rad, dtype=float)
        momentum = np.array(L, dtype=float)
        if theta.ndim != 1 or theta.shape != momentum.shape:
            raise ConfigError("L.shape", momentum.shape, f"a 1-D batch shaped {theta.shape}")
        if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(momentum))):
            raise ConfigError("(theta_rad, L)", "…", "finite states")
        return self._interpolate(t_left_s, theta, momentum)[0]

    def _interpolate(self, t_left_s, theta, L):
        """The paper's three steps for a scalar state or a batch."""
        plan = self.current_step_plan(t_left_s)
        y1 = self.nominal_foot_m
        y2 = y1 + math.copysign(self.config.candidate_offset_m, y1)
        candidates = np.array([y1, y2])
        batch = np.ndim(theta) > 0
        if batch:  # every state with both candidates, interleaved
            thetas, Ls = np.repeat(theta, 2), np.repeat(L, 2)
            feet = np.tile(candidates, np.size(theta))
            theta_end, L_end = self.predict(t_left_s, thetas, Ls, feet, plan=plan)
        else:  # the current step is shared by both candidates
            theta_end, L_end = self.predict(t_left_s, theta, L, candidates, plan=plan)
        values = L_end if self.config.target is PlacementTarget.ANGULAR_MOMENTUM else theta_end
        values = np.asarray(values).reshape(-1, 2)
        slope = (values[:, 1] - values[:, 0]) / (y2 - y1)
        scale = max(1.0, float(np.max(np.abs(values))))
        degenerate = ~(np.abs(slope) > 1e-9 * scale)
        if np.any(degenerate):
            raise FootPlacementError(float(slope[np.argmax(degenerate)]), (y1, y2))
        y_des = y1 + (self.target_value - values[:, 0]) / slope
        y_last, v_last = np.full_like(y_des, y2), values[:, 1]
        for _ in range(self.config.refinements):
            theta_end, L_end = self.predict(t_left_s, theta, L, y_des, plan=plan)
            v_new = L_end if self.config.target is PlacementTarget.ANGULAR_MOMENTUM else theta_end
            v_new = np.atleast_1d(np.asarray(v_new, dtype=float))
            difference = v_new - v_last
            safe = np.abs(difference) > 1e-12 * scale
            y_next = np.where(
                safe,
                y_des
                + (self.target_value - v_new) * (y_des - y_last) / np.where(safe, difference, 1.0),
                y_des,
            )
            y_last, v_last, y_des = y_des, v_new, y_next
        if batch:
            return y_des, (y1, y2), values
        return float(y_des[0]), (y1, y2), values[0]


def _as_state(value: ArrayLike) -> float | NDArray[np.float64]:
    """Scalars as floats (Euler's fast path), arrays as float arrays."""
    return float(value) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
