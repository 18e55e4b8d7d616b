"""Settings of the ankle-torque MPC (:class:`MPCConfig`) and its choice of impact map."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from gaitlib.alip.height import check_positive
from gaitlib.errors import ConfigError

__all__ = ["PAPER_ANKLE_TORQUE_BOUND_NM", "ImpactMap", "MPCConfig"]

PAPER_ANKLE_TORQUE_BOUND_NM = 23.0
"""Stance ankle torque bound of the paper's MPC QP [N·m] (robust-walking-paper, hardware
results)."""


class ImpactMap(enum.Enum):
    """Which linearized impact map carries a two-step horizon through the touchdown."""

    REDUCED = "reduced"
    """The ALIP's own map (:func:`~gaitlib.alip.impact.impact_jacobian`)."""
    FULL_ORDER = "full_order"
    """The design model's impact at the gait's touchdown, linearized in the ALIP state
    (:func:`~gaitlib.alip.impact_full_order.full_order_impact_jacobian`; the paper's)."""


@dataclass(frozen=True)
class MPCConfig:
    """Settings of the ankle-torque MPC.

    Attributes:
        dt_s: Length of the prediction and torque intervals [s]; adjusted to divide
            the step duration, in [0.002, 0.2].
        horizon_steps: 1 = rest of the current step; 2 = also the next step through the
            linearized impact map.
        impact_map: That map with ``horizon_steps=2`` (ignored with 1): the reduced ALIP's or
            the full-order one, which :meth:`AnkleTorqueMPC.build` must then be given
            (``docs/decisions/0303-full-order-impact-map.md``).
        end_L_weight: w_L on δL at the end of the current step [1/(kg·m²/s)²], >= 0.
        end_theta_weight: w_θ on δθ at the end of the current step [1/rad²], >= 0.
        next_end_L_weight: Same for the end of the next step (``horizon_steps=2`` only).
        next_end_theta_weight: Same for θ at the end of the next step.
        torque_weight: ρ on ∫ (u − u*)² dt [1/((N·m)²·s)], > 0.
        torque_bound_nm: ū in |u| ≤ ū [N·m], > 0 (the paper's QP uses 23).
        sole_moment_bound_nm: s̄ in |u + λ*(s)| ≤ s̄ [N·m], > 0: the ground moment about the
            sole midpoint, which keeps the centre of pressure on the sole, for a nominal that
            gives its lever λ* (:attr:`NominalStep.sole_lever_nm`; ignored without one).
        max_iterations: Newton iteration limit of the QP solver.
        tolerance: Relative dual-residual tolerance of the QP solver.
    """

    dt_s: float = 0.02
    horizon_steps: int = 1
    impact_map: ImpactMap = ImpactMap.REDUCED
    end_L_weight: float = 1.0
    end_theta_weight: float = 0.0
    next_end_L_weight: float = 1.0
    next_end_theta_weight: float = 0.0
    torque_weight: float = 1e-2
    torque_bound_nm: float = PAPER_ANKLE_TORQUE_BOUND_NM
    sole_moment_bound_nm: float = PAPER_ANKLE_TORQUE_BOUND_NM
    max_iterations: int = 30
    tolerance: float = 1e-10

    def __post_init__(self) -> None:
        interval = check_positive("dt_s", self.dt_s)
        if not 0.002 <= interval <= 0.2:
            raise ConfigError("dt_s", self.dt_s, "an interval in [0.002, 0.2] s")
        if self.horizon_steps not in (1, 2) or isinstance(self.horizon_steps, bool):
            raise ConfigError("horizon_steps", self.horizon_steps, "1 or 2")
        try:
            object.__setattr__(self, "impact_map", ImpactMap(self.impact_map))
        except ValueError:
            allowed = "one of " + ", ".join(repr(m.value) for m in ImpactMap)
            raise ConfigError("impact_map", self.impact_map, allowed) from None
        for name in (
            "end_L_weight",
            "end_theta_weight",
            "next_end_L_weight",
            "next_end_theta_weight",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise ConfigError(name, value, "a finite weight >= 0")
        if not self._terminal_weights():
            raise ConfigError(
                "end_L_weight", self.end_L_weight, "> 0 for at least one terminal term"
            )
        check_positive("torque_weight", self.torque_weight)
        check_positive("torque_bound_nm", self.torque_bound_nm)
        check_positive("sole_moment_bound_nm", self.sole_moment_bound_nm)
        if not (isinstance(self.max_iterations, int) and 1 <= self.max_iterations <= 1000):
            raise ConfigError("max_iterations", self.max_iterations, "an integer in [1, 1000]")
        tolerance = check_positive("tolerance", self.tolerance)
        if tolerance >= 1e-2:
            raise ConfigError("tolerance", self.tolerance, "a tolerance in (0, 1e-2)")

    def _terminal_weights(self) -> list[tuple[int, float]]:
        """(row, weight) of the active terminal terms: rows θ_end, L_end, θ_next, L_next."""
        rows = [(0, self.end_theta_weight), (1, self.end_L_weight)]
        if self.horizon_steps == 2:
            rows += [(2, self.next_end_theta_weight), (3, self.next_end_L_weight)]
        return [(row, float(weight)) for row, weight in rows if weight > 0.0]
