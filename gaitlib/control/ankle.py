"""The stance ankle: the gait's toe torque plus the ALIP MPC's correction, on a schedule.

The MPC (:class:`~gaitlib.alip.AnkleTorqueMPC`, one per gait domain) is solved every
``mpc_period_ticks`` ticks and its correction of the ankle moment held in between; past s = 1
(waiting for a late touchdown) the last correction is held. For a commanded speed beyond the
library's speeds at this incline the MPC aims L higher by m H δv, passed as a state offset (≈
cosh(ℓ t_left) of it). The correction fades in over ``toe_ramp_s`` after touchdown and the toe
torque is bounded to the MPC's ±``torque_bound_nm``. The value before that bound is the *demand*
(``docs/decisions/0008-ankle.md``). The ALIP's sagittal u is about the pivot on the toe axis, so
u ≈ the toe torque and the MPC's own bounds (±23 N·m on u, ±23 N·m on the moment about the sole
midpoint) already keep the demand near ±23 N·m (``docs/decisions/0301-alip-pivot.md``).
With ``mpc.horizon_steps = 2`` and ``mpc.impact_map = "full_order"`` each domain's MPC
predicts through the design model's impact at the gait's touchdown, linearized in the ALIP
state (:func:`gaitlib.control.domain_mpc.build_domain_mpc`, ~3 ms a domain, so not cached;
``docs/decisions/0303-full-order-impact-map.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

from gaitlib.alip import MPCConfig
from gaitlib.control import settings as s
from gaitlib.control.gaits import ControlDomain
from gaitlib.side import Side
from gaitlib.units import GRAVITY_MPS2

__all__ = ["AnkleConfig", "AnkleController", "ToeTorque"]


@dataclass(frozen=True)
class AnkleConfig:
    """Settings of :class:`AnkleController`."""

    SECTION: ClassVar[str] = "ankle"

    use_mpc: bool = s.flag(True, "stance toe torque from the ALIP MPC (else the gait's)")
    mpc_period_ticks: int = s.integer(
        4, "solve the MPC every this many ticks, hold its correction between", low=1, high=100
    )
    toe_ramp_s: float = s.number(
        0.08,
        "the MPC's correction fades in over this time after touchdown (0: at once) [s]",
        low=0.0,
        high=1.0,
        high_open=True,
    )
    mpc: MPCConfig = s.section(
        MPCConfig,
        "the MPC's settings (bound ±23 N·m as in the paper); the horizon: horizon_steps = 1, "
        "or 2 through the touchdown with impact_map = 'reduced' or 'full_order' (record 0303)",
    )

    def __post_init__(self) -> None:
        s.validate(self)


class ToeTorque(NamedTuple):
    """The stance toe's joint torque [N·m]: bounded, and the demand before the bound."""

    torque_Nm: float
    demand_Nm: float


class AnkleController:
    """The MPC schedule and the stance toe torque.

    Args:
        config: Settings.
        toe_axis_y: World-y component of each toe joint axis at the neutral pose: the ground
            moment about the toe-axis pivot along +y is −τ (axis · y) plus the foot's inertia,
            so δτ = −δu / a_y.
        mass_kg: Total mass [kg].
    """

    def __init__(self, config: AnkleConfig, toe_axis_y: dict[Side, float], mass_kg: float):
        self.config = config
        self._axis_y = toe_axis_y
        self._mass = mass_kg
        self.start_step(None)

    def start_step(self, domain: ControlDomain | None) -> None:
        """A new step: solve at its first tick, no correction until then."""
        self._countdown = 0
        self.correction_nm = 0.0
        if domain is not None:
            domain.mpc.reset_warm_start()

    def due(self, phase: float) -> bool:
        """Count this tick; whether the MPC is to be solved now (never past s = 1)."""
        if not self.config.use_mpc:
            return False
        self._countdown -= 1
        if self._countdown <= 0 and phase < 1.0:
            self._countdown = self.config.mpc_period_ticks
            return True
        return False

    def solve(
        self,
        domain: ControlDomain,
        theta_rad: float,
        L: float,
        phase: float,
        step_duration_s: float,
        speed_beyond_mps: float,
        nominal_u_nm: float,
    ):
        """Solve the MPC from the measured sagittal (θ, L); returns its result."""
        H = domain.mean_height_m
        ell_t = math.sqrt(GRAVITY_MPS2 / H) * step_duration_s * max(0.0, 1.0 - phase)
        L -= self._mass * H * speed_beyond_mps / math.cosh(ell_t)
        result = domain.mpc.solve((theta_rad, L), phase)
        self.correction_nm = result.u_nm - nominal_u_nm
        return result

    def toe_torque(self, nominal_Nm: float, stance: Side, since_touchdown_s: float) -> ToeTorque:
        """The stance toe's joint torque from the gait's ``nominal_Nm`` and the correction."""
        if not self.config.use_mpc:
            return ToeTorque(nominal_Nm, nominal_Nm)
        correction = -self.correction_nm / self._axis_y[stance]
        ramp = self.config.toe_ramp_s
        demand = nominal_Nm + correction * (min(1.0, since_touchdown_s / ramp) if ramp > 0 else 1.0)
        bound = self.config.mpc.torque_bound_nm
        return ToeTorque(min(max(demand, -bound), bound), demand)
