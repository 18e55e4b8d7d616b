"""Nominal pendulum length r_c(s) of one step, as a function of the step phase.

The variable-height ALIP needs the length ``r_c`` of the stance-contact→CoM vector (projected
on the plane of the model) and its time rate ``ṙ_c`` along the step. Both come from the nominal
gait as functions of the phase ``s = t / T`` ∈ [0, 1] (``t`` [s] time since touchdown, ``T`` [s]
the step duration), so ``ṙ_c = (dr_c/ds) / T``.

Every profile derives from :class:`HeightProfile`; the gait libraries store r_c(s) as a Bézier
curve (:class:`BezierHeight`), and :class:`ConstantHeight` is the constant-length pendulum.
"""

from __future__ import annotations

import abc

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.bezier import evaluate as bezier_evaluate
from gaitlib.errors import ConfigError

__all__ = ["BezierHeight", "ConstantHeight", "HeightProfile"]


def check_positive(field: str, value: float) -> float:
    """Return ``value`` as a float, or raise :class:`ConfigError` unless it is finite and > 0."""
    try:
        number = float(value)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, value, "a finite number > 0") from err
    if not (np.isfinite(number) and number > 0.0):
        raise ConfigError(field, value, "a finite number > 0")
    return number


class HeightProfile(abc.ABC):
    """Pendulum length of one step as a function of the phase s ∈ [0, 1].

    Subclasses implement :meth:`r` and :meth:`dr_ds`; :meth:`rdot` follows from the step
    duration. Phases are clipped into [0, 1] (a runtime phase may overshoot 1 slightly before
    the impact is detected).

    Attributes:
        step_duration_s: Duration T of the step [s].
    """

    step_duration_s: float

    @abc.abstractmethod
    def r(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Pendulum length r_c(s) [m], same shape as ``s``."""

    @abc.abstractmethod
    def dr_ds(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Derivative of the pendulum length in the phase, dr_c/ds [m per unit phase]."""

    def rdot(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Time rate of the pendulum length, ṙ_c = (dr_c/ds) / T [m/s]."""
        return self.dr_ds(s) / self.step_duration_s

    def r_at_time(self, t_s: ArrayLike) -> NDArray[np.float64] | float:
        """Pendulum length at times since touchdown ``t_s`` [s] (phase ``t_s / T``) [m]."""
        return self.r(np.asarray(t_s, dtype=float) / self.step_duration_s)


class ConstantHeight(HeightProfile):
    """A pendulum of constant length (the length, not the CoM height, is constant).

    Args:
        r_m: Pendulum length [m], > 0.
        step_duration_s: Step duration T [s], > 0.
    """

    def __init__(self, r_m: float, step_duration_s: float) -> None:
        self.r_m = check_positive("r_m", r_m)
        self.step_duration_s = check_positive("step_duration_s", step_duration_s)

    def r(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Constant length r_c [m], broadcast to the shape of ``s``."""
        if np.ndim(s) == 0:
            return self.r_m
        return np.full(np.shape(s), self.r_m)

    def dr_ds(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Zero [m per unit phase]."""
        if np.ndim(s) == 0:
            return 0.0
        return np.zeros(np.shape(s))

    def __repr__(self) -> str:
        return f"ConstantHeight(r_m={self.r_m}, step_duration_s={self.step_duration_s})"


class BezierHeight(HeightProfile):
    """Pendulum length given by a Bézier curve of the phase (see :mod:`gaitlib.bezier`).

    Args:
        alpha_m: Control points of r_c(s), shape (M + 1,) [m]; all finite and > 0 (a Bézier
            curve lies in the convex hull of its control points, so the length stays > 0).
        step_duration_s: Step duration T [s], > 0.
    """

    def __init__(self, alpha_m: ArrayLike, step_duration_s: float) -> None:
        alpha = np.array(alpha_m, dtype=float)
        if alpha.ndim != 1 or alpha.size < 1:
            raise ConfigError("alpha_m.shape", alpha.shape, "(M + 1,) control points, M >= 0")
        bad = ~(np.isfinite(alpha) & (alpha > 0.0))
        if bad.any():
            index = int(np.argmax(bad))
            raise ConfigError(f"alpha_m[{index}]", float(alpha[index]), "a finite length > 0")
        alpha.setflags(write=False)
        self.alpha_m = alpha
        self.step_duration_s = check_positive("step_duration_s", step_duration_s)

    def r(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Pendulum length r_c(s) [m]."""
        return bezier_evaluate(self.alpha_m, _clip_phase(s), 0)

    def dr_ds(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """dr_c/ds [m per unit phase]."""
        return bezier_evaluate(self.alpha_m, _clip_phase(s), 1)

    def __repr__(self) -> str:
        return (
            f"BezierHeight(alpha_m={self.alpha_m.tolist()}, step_duration_s={self.step_duration_s})"
        )


def _clip_phase(s: ArrayLike) -> float | NDArray[np.float64]:
    """Clip a phase (scalar or 1-D array) into [0, 1]."""
    if np.ndim(s) == 0:
        return min(max(float(s), 0.0), 1.0)
    return np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
