"""The decision variables of one domain of the gait NLP, in physical units.

Torques, accelerations and forces are optimized scaled (``TORQUE_SCALE``,
:data:`ACCELERATION_SCALE`, ``m g``) and exposed here in physical units; :attr:`DomainVariables.raw`
keeps the Opti variables themselves, by name, for setting the initial guess.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from gaitlib.model.outputs import N_OUTPUTS
from gaitlib.optimization.hybrid import Side
from gaitlib.optimization.spec import GaitSpec
from gaitlib.optimization.stance import N_CONTACT, TORQUE_SCALE

ACCELERATION_SCALE = 10.0  # [rad/s², m/s²] per unit of the scaled acceleration variables


@dataclass
class DomainVariables:
    """The decision variables of one domain, physical units (scaling applied)."""

    stance: Side
    q: list  # columns (MX), node 0 shared with the previous domain's last node
    v: ca.MX
    a: ca.MX
    tau: ca.MX
    multipliers: ca.MX  # stance contact multipliers λ (wrench via contact_wrench_from_multipliers)
    internal: ca.MX
    alpha: ca.MX
    duration: ca.MX | float
    raw: dict  # the Opti variables themselves, by name


def domain_variables(
    opti: ca.Opti,
    spec: GaitSpec,
    stance: Side,
    n: int,
    nu: int,
    n_nodes: int,
    mg: float,
    previous: DomainVariables | None,
) -> DomainVariables:
    """The decision variables of one domain (node 0 of ``q`` is the previous domain's last)."""
    n_new = n_nodes if previous is None else n_nodes - 1
    Qn = opti.variable(n, n_new)
    q_cols = [Qn[:, j] for j in range(n_new)]
    if previous is not None:
        q_cols = [previous.q[-1], *q_cols]
    V = opti.variable(n, n_nodes)
    A_scaled = opti.variable(n, n_nodes)
    U = opti.variable(nu, n_nodes)
    W = opti.variable(N_CONTACT, n_nodes)
    L = opti.variable(4, n_nodes)
    alpha = opti.variable(N_OUTPUTS, spec.bezier_degree + 1)
    if spec.free_step_duration:
        T = opti.variable()  # bounded by the caller (group "bounds")
        T_raw = T
    else:
        T = float(spec.step_duration_s)
        T_raw = None
    raw = {"q": Qn, "v": V, "a": A_scaled, "u": U, "w": W, "l": L, "alpha": alpha, "T": T_raw}
    return DomainVariables(
        stance,
        q_cols,
        V,
        ACCELERATION_SCALE * A_scaled,
        TORQUE_SCALE * U,
        mg * W,
        TORQUE_SCALE * L,
        alpha,
        T,
        raw,
    )
