"""What the walking controller reports about itself every tick (for logs, tests, plots)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gaitlib.control.output_dynamics import OUTPUT_NAMES
from gaitlib.side import Side

__all__ = ["ControllerStatus"]


@dataclass
class ControllerStatus:
    """What the controller is doing (for logs and tests); updated every tick.

    Attributes:
        time_s: Time of the last tick [s].
        gait_id: Gait in use.
        stance: The stance foot.
        phase: Phase s of the current step [-].
        steps: Steps taken (touchdowns and forced step ends).
        incline_estimate_deg: Filtered incline under the stance foot [deg].
        mpc_status: Status of the last MPC solve (``"off"`` when not used).
        ankle_moment_nm: Last MPC ankle moment u [N·m].
        stance_ankle_demand_Nm: The stance toe's joint torque this tick before the MPC's bound
            (what the controller asked of the ankle) [N·m].
        stance_ankle_torque_Nm: The same after the bound (what it commanded) [N·m].
        sagittal_offset_m: Last sagittal foothold correction [m].
        lateral_foothold_m: Last lateral foothold (swing_foot_y target at s = 1) [m].
        output_error: Last output error y − y_d (9,).
        alip_state: Last measured (θ_sag [rad], L_sag, θ_lat [rad], L_lat [kg·m²/s]).
        alip_nominal: The gait's nominal values of the same at the current phase.
        heading_error_rad: Pelvis yaw minus the start heading [rad].
        speed_bias_mps: Integral correction added to the commanded speed [m/s].
        surface_changes: Steps whose stance foot moved at another speed than the last's
            (onto or off a moving surface; their sagittal range widens on the side that
            recovers from the change).
        boarding_steps: Steps taken back because their stance foot came down on a surface
            moving ``boarding_speed_mps`` or more faster than the last (onto a walkway).
        step_ups: Steps whose swing foot was caught on an edge and lifted
            (:mod:`~gaitlib.control.step_up`).
        overspeed_steps: Steps started ``overspeed_mps`` or more faster than aimed for (off a
            walkway onto still ground); their bound for longer steps is raised.
        fallbacks: Counts by kind: ``invalid_state``, ``tick_error``, ``mpc``, ``forced_step``,
            ``gait_missing``, ``placement``.
        last_fault: Description of the last fault, or ``None``.
    """

    time_s: float = 0.0
    gait_id: str = ""
    stance: Side = Side.RIGHT
    phase: float = 0.0
    steps: int = 0
    incline_estimate_deg: float = 0.0
    mpc_status: str = "off"
    ankle_moment_nm: float = 0.0
    stance_ankle_demand_Nm: float = 0.0
    stance_ankle_torque_Nm: float = 0.0
    sagittal_offset_m: float = 0.0
    lateral_foothold_m: float = 0.0
    output_error: np.ndarray = field(default_factory=lambda: np.zeros(len(OUTPUT_NAMES)))
    alip_state: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    alip_nominal: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    heading_error_rad: float = 0.0
    speed_bias_mps: float = 0.0
    surface_changes: int = 0
    boarding_steps: int = 0
    overspeed_steps: int = 0
    step_ups: int = 0
    fallbacks: dict[str, int] = field(default_factory=dict)
    last_fault: str | None = None

    def count(self, kind: str, message: str) -> None:
        """Count one fault of ``kind`` and keep ``message`` as the last fault."""
        self.fallbacks[kind] = self.fallbacks.get(kind, 0) + 1
        self.last_fault = f"t={self.time_s:.4f} s {kind}: {message}"
