"""ALIP reduced models of a walking biped: dynamics, impacts, foot placement, ankle-torque MPC.

Per plane (sagittal: forward/up; lateral: left/up) the state is ``x = (θ_c, L)``: the angle of
the stance-contact→CoM vector from the up axis (−gravity) and the angular momentum about the
contact point along the plane normal, signed so that ``L = m r_c² θ̇_c`` for a point mass. The
variable-height ALIP (the paper's "new ALIP") is ``θ̇_c = L/(m r_c²)``, ``L̇ = m g r_c sin θ_c + u``
with r_c(s) from the nominal gait; every convention is in :mod:`gaitlib.alip.dynamics` and
``docs/alip.md``.

Modules, in the order data flows through them:

* :mod:`~gaitlib.alip.height`: nominal pendulum length r_c(s) (Bézier, constant).
* :mod:`~gaitlib.alip.dynamics`: the model and the constant-height closed form.
* :mod:`~gaitlib.alip.integration`: explicit Euler (the paper's) and RK4; Euler's error.
* :mod:`~gaitlib.alip.impact`: the impact map and the angular-momentum transfer formula.
* :mod:`~gaitlib.alip.reduced_state`: ALIP coordinates of a full-order state (Pinocchio).
* :mod:`~gaitlib.alip.nominal`: :class:`NominalStep` and a synthetic Cassie-like gait.
* :mod:`~gaitlib.alip.foot_placement`: the lateral foot-placement procedure.
* :mod:`~gaitlib.alip.placement_table`: its trilinear lookup table for the 2 kHz loop.
* :mod:`~gaitlib.alip.linearization`, :mod:`~gaitlib.alip.box_qp`, :mod:`~gaitlib.alip.mpc`,
  :mod:`~gaitlib.alip.mpc_config`: the sagittal ankle-torque MPC (linear model, QP solver,
  controller, settings).

Against real gaits (notebook 01, ``scripts/make_figures.py``; not imported here):
:mod:`~gaitlib.alip.gait_samples` (a stored domain in ALIP coordinates),
:mod:`~gaitlib.alip.compare` (the ALIP integrated along it), :mod:`~gaitlib.alip.impact_check`
(the impact map against its impacts), :mod:`~gaitlib.alip.impact_full_order` (the design
model's impact linearized in the ALIP state, which the controller's two-step MPC may use) and
:mod:`~gaitlib.alip.library_path` (the shipped file).

NumPy only: no optimization or integration library is imported by this package.
"""

from gaitlib.alip.box_qp import BoxQPSolution, solve_box_lowrank_qp
from gaitlib.alip.dynamics import STANDARD_GRAVITY_MPS2, ConstantHeightAlip, alip_rates
from gaitlib.alip.foot_placement import (
    FootPlacement,
    FootPlacementConfig,
    FootPlacementError,
    LateralFootPlacement,
    PlacementTarget,
)
from gaitlib.alip.height import BezierHeight, ConstantHeight, HeightProfile
from gaitlib.alip.impact import (
    ImpactGeometryError,
    PostImpactState,
    impact_jacobian,
    impact_map,
    transfer_angular_momentum,
)
from gaitlib.alip.integration import (
    AlipTrajectory,
    EulerErrorReport,
    EulerPlan,
    Integrator,
    euler_error,
    integrate,
    propagate,
    step_times,
)
from gaitlib.alip.linearization import LinearizedStep, interval_transition
from gaitlib.alip.mpc import (
    PAPER_ANKLE_TORQUE_BOUND_NM,
    AnkleTorqueMPC,
    CondensedQP,
    ImpactMap,
    MPCConfig,
    MPCNotBuiltError,
    MPCResult,
    MPCStatus,
)
from gaitlib.alip.nominal import (
    NominalStep,
    Plane,
    SyntheticGait,
    SyntheticGaitSpec,
    synthetic_gait,
)
from gaitlib.alip.placement_table import (
    TABLE_ACCURACY_M,
    TABLE_SCHEMA_VERSION,
    FootPlacementTable,
    TableFormatError,
    TableGridSpec,
    build_placement_table,
)
from gaitlib.alip.reduced_state import (
    PlaneState,
    ReducedState,
    WorldPlanes,
    plane_axes,
    reduced_state,
    world_planes,
)

__all__ = [
    "PAPER_ANKLE_TORQUE_BOUND_NM",
    "STANDARD_GRAVITY_MPS2",
    "TABLE_ACCURACY_M",
    "TABLE_SCHEMA_VERSION",
    "AlipTrajectory",
    "AnkleTorqueMPC",
    "BezierHeight",
    "BoxQPSolution",
    "CondensedQP",
    "ConstantHeight",
    "ConstantHeightAlip",
    "EulerErrorReport",
    "EulerPlan",
    "FootPlacement",
    "FootPlacementConfig",
    "FootPlacementError",
    "FootPlacementTable",
    "HeightProfile",
    "ImpactGeometryError",
    "ImpactMap",
    "Integrator",
    "LateralFootPlacement",
    "LinearizedStep",
    "MPCConfig",
    "MPCNotBuiltError",
    "MPCResult",
    "MPCStatus",
    "NominalStep",
    "PlacementTarget",
    "Plane",
    "PlaneState",
    "PostImpactState",
    "ReducedState",
    "SyntheticGait",
    "SyntheticGaitSpec",
    "TableFormatError",
    "TableGridSpec",
    "WorldPlanes",
    "alip_rates",
    "build_placement_table",
    "euler_error",
    "impact_jacobian",
    "impact_map",
    "integrate",
    "interval_transition",
    "plane_axes",
    "propagate",
    "reduced_state",
    "solve_box_lowrank_qp",
    "step_times",
    "synthetic_gait",
    "transfer_angular_momentum",
    "world_planes",
]
