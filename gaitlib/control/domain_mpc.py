"""A gait domain's ankle-torque MPC, built with the impact map its settings choose.

The controller builds one :class:`~gaitlib.alip.AnkleTorqueMPC` per gait domain when a library
is loaded (:mod:`gaitlib.control.gaits`). With ``horizon_steps = 2`` and ``impact_map =
"full_order"`` it predicts through the design model's impact at the gait's touchdown (the
domain's last sample), linearized in the ALIP state
(:func:`~gaitlib.alip.impact_full_order.full_order_impact_jacobian`, 2–4 ms a domain, so
neither cached nor stored; ``docs/decisions/0303-full-order-impact-map.md``).
"""

from __future__ import annotations

from gaitlib.alip import AnkleTorqueMPC, ImpactMap, MPCConfig, NominalStep
from gaitlib.alip.impact_full_order import full_order_impact_jacobian
from gaitlib.errors import GaitlibError

__all__ = ["build_domain_mpc"]


def build_domain_mpc(
    config: MPCConfig, nominal: NominalStep, robot, domain, new_contact_frame: str
) -> AnkleTorqueMPC:
    """The built MPC of a gait domain, with the full-order impact Jacobian of its touchdown
    (the end of ``domain``: ``q[-1]``, ``v[-1]``) when ``config`` asks for it.

    Raises:
        GaitlibError: The full-order map is asked for and the domain has no samples (an
            interpolated gait whose sources differ in shape), or its lift is singular.
    """
    mpc = AnkleTorqueMPC(config)
    jacobian = None
    if config.horizon_steps == 2 and config.impact_map is ImpactMap.FULL_ORDER:
        if domain.q is None or domain.v is None:
            raise GaitlibError("the full-order impact map needs the domain's samples q and v")
        jacobian = full_order_impact_jacobian(
            robot, domain.q[-1], domain.v[-1], domain.contact_frame, new_contact_frame
        ).jacobian
    mpc.build(nominal, jacobian)
    return mpc
