"""Each gait domain's MPC, with the impact map its settings choose."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitlib.alip import AnkleTorqueMPC, ImpactMap, MPCConfig
from gaitlib.alip.impact_full_order import full_order_impact_jacobian
from gaitlib.control.domain_mpc import build_domain_mpc
from gaitlib.control.gaits import ControlGait
from gaitlib.errors import GaitlibError
from gaitlib.side import Side

GAIT = "incline_08.0deg_speed_1.00mps"


def test_each_domain_predicts_through_its_own_full_order_touchdown(robot, walking_library):
    """With ``impact_map = full_order`` a domain's two-step QP is the one built from the
    full-order Jacobian at that domain's last sample; the reduced map gives another QP."""
    gait = walking_library.gaits[GAIT]
    config = MPCConfig(horizon_steps=2, impact_map=ImpactMap.FULL_ORDER)
    control = ControlGait.from_gait(gait, GAIT, robot, config)
    reduced = ControlGait.from_gait(gait, GAIT, robot, MPCConfig(horizon_steps=2))
    for k, domain in enumerate(gait.domains):
        side = Side.of(domain.stance)
        other = gait.domains[(k + 1) % len(gait.domains)].contact_frame
        J = full_order_impact_jacobian(
            robot, domain.q[-1], domain.v[-1], domain.contact_frame, other
        ).jacobian
        expected = AnkleTorqueMPC(config)
        expected.build(control.domains[side].sagittal, J)
        theta, L, _ = expected.nominal_at(0.4)
        state = (theta + 0.01, L + 1.5)
        got = control.domains[side].mpc.condensed_qp(state, 0.4)
        np.testing.assert_allclose(got.G, expected.condensed_qp(state, 0.4).G, rtol=1e-12)
        other_map = reduced.domains[side].mpc.condensed_qp(state, 0.4)
        assert not np.allclose(got.G, other_map.G, rtol=1e-3)


def test_the_full_order_map_needs_the_domain_samples(robot, walking_library):
    """A domain without samples (an interpolated gait whose sources differ in shape) cannot
    give the full-order map: the build says so instead of silently using the reduced one."""
    gait = walking_library.gaits[GAIT]
    nominal = ControlGait.from_gait(gait, GAIT, robot, MPCConfig()).domains
    step = next(iter(nominal.values())).sagittal
    bare = SimpleNamespace(q=None, v=None, contact_frame=gait.domains[0].contact_frame)
    config = MPCConfig(horizon_steps=2, impact_map="full_order")
    with pytest.raises(GaitlibError, match="samples"):
        build_domain_mpc(config, step, robot, bare, gait.domains[1].contact_frame)
    assert build_domain_mpc(MPCConfig(), step, robot, bare, "unused").nominal is step
