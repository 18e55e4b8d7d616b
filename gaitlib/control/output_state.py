"""What one evaluation of the output dynamics returns, and the stance-fixed joint map.

:class:`OutputState` is what :class:`~gaitlib.control.output_dynamics.OutputDynamics` (NumPy)
and :class:`~gaitlib.control.compiled.CompiledOutputDynamics` (compiled kernels) return for one
state; :class:`StanceJointMap` turns its stance-fixed constraint rows into ∂q/∂q_a on demand.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

__all__ = ["OutputState", "StanceJointMap"]

_gesv = lapack.dgesv  # LU solve without numpy.linalg.solve's ~8 µs of checks


@dataclass(frozen=True, eq=False)
class OutputState:
    """Outputs and their constrained dynamics at one state.

    Attributes:
        y: Outputs h(q) (9,) [rad, m].
        dy: Output rates J_y v (9,).
        J: Output Jacobian ∂h/∂q in Pinocchio velocity coordinates (9 × 20).
        drift: J̇_y v (9,).
        free_columns: The nine actuator columns of :attr:`joint_map` other than the stance toe.
        stance_fixed_rows: The 11 velocity constraints (11 × 20) of the stance-fixed robot:
            the stance contact frame's roll, the nine rows of J_c and the stance toe (the
            first rows of the evaluation's Jacobian rows; ``J`` is its last nine).
        joint_map_solver: Solves ``stance_fixed_rows`` for :attr:`joint_map`.
        stance_point_velocity_world_mps: Velocity of the stance contact point (3,) [m/s]: the
            surface's velocity on a treadmill or walkway while the foot does not slip.
        stance_sole_low_m: World z of the lower of the stance sole's toe and heel points [m].
        swing_sole_low_m: The same for the swing sole [m].
        A: ∂ÿ/∂u (9 × 10), actuator order of the design model (``None`` without dynamics).
        b: ÿ at u = 0 (9,) (``None`` without dynamics).
        stance_point_world_m: Stance contact point (3,) [m].
        swing_point_world_m: Swing contact point (3,) [m].
        stance_rotation: Stance contact frame orientation in the world (3 × 3).
        com_world_m: Centre of mass (3,) [m].
        stance_pitch_rate_radps: Stance contact frame's angular rate about its y axis [rad/s].
        swing_heading_rad: Heading (yaw of the horizontal part of the x axis) of the swing
            contact frame in the world [rad].
        com_velocity_world_mps: CoM velocity in the world (3,) [m/s] (the ALIP state's).
        angular_momentum_about_com: Angular momentum about the CoM, world axes (3,)
            [kg·m²/s].
    """

    y: np.ndarray
    dy: np.ndarray
    J: np.ndarray
    drift: np.ndarray
    free_columns: list[int]
    stance_fixed_rows: np.ndarray
    joint_map_solver: StanceJointMap
    stance_point_velocity_world_mps: np.ndarray
    stance_sole_low_m: float
    swing_sole_low_m: float
    A: np.ndarray | None
    b: np.ndarray | None
    stance_point_world_m: np.ndarray
    swing_point_world_m: np.ndarray
    stance_rotation: np.ndarray
    com_world_m: np.ndarray
    stance_pitch_rate_radps: float = 0.0
    swing_heading_rad: float = 0.0
    com_velocity_world_mps: np.ndarray | None = None
    angular_momentum_about_com: np.ndarray | None = None

    @cached_property
    def joint_map(self) -> np.ndarray:
        """∂q/∂q_a (20 × 10) of the stance-fixed robot: how the generalized velocity follows the
        actuator joints when the stance foot is fully fixed (roll included), the springs and
        closures hold and the stance toe is still (its column is zero).

        Solved on first access (the output-linearization tick never reads it).
        """
        return self.joint_map_solver.solve(self.stance_fixed_rows)


class StanceJointMap:
    """∂q/∂q_a from the stance-fixed constraint rows of one stance foot.

    Args:
        nv: Velocity dimension.
        actuator_indices: Velocity index of each actuator (design order).
        toe: Velocity index of the stance toe.
    """

    def __init__(self, nv: int, actuator_indices: np.ndarray, toe: int) -> None:
        free = [int(i) for i in actuator_indices if i != toe]
        dependent = [i for i in range(nv) if i not in free]  # base, springs, tarsi, toe
        columns = [int(np.flatnonzero(actuator_indices == i)[0]) for i in free]
        self.free_columns = columns
        self._n_dependent = len(dependent)
        self._column_order = np.array(dependent + free)  # dependent coordinates first
        self._template = np.zeros((nv, len(actuator_indices)))
        self._template[free, columns] = 1.0
        self._dependent_block = np.ix_(dependent, columns)

    def solve(self, rows: np.ndarray) -> np.ndarray:
        """The joint map (nv × n_u) of the rows (11 × nv) that the stance-fixed robot holds."""
        ordered = rows.take(self._column_order, axis=1)
        n = self._n_dependent
        _, _, block, info = _gesv(ordered[:, :n], ordered[:, n:])
        if info != 0:
            raise np.linalg.LinAlgError("singular stance-fixed joint map")
        N = self._template.copy()
        N[self._dependent_block] = -block
        return N
