"""The transcribed gait NLP is exactly the one the reference code built (no solve).

The numbers were computed with ``build_gait_problem`` before it was split into one function per
constraint group; any change of a variable, a constraint, its order, a bound or the cost moves
at least one of them.
"""

import casadi as ca
import numpy as np
import pytest

from gaitlib.optimization.initial_guess import kinematic_guess
from gaitlib.optimization.problem import build_gait_problem
from gaitlib.optimization.solve import _set_initial
from gaitlib.optimization.spec import GaitSpec, PhaseKind, Transcription

SPECS = {
    "hermite_simpson_time": GaitSpec(incline_deg=4.0, speed_mps=0.6, nodes=3),
    "trapezoidal_state_free_duration": GaitSpec(
        incline_deg=4.0,
        speed_mps=0.6,
        nodes=5,
        transcription=Transcription.TRAPEZOIDAL,
        phase=PhaseKind.STATE,
        free_step_duration=True,
    ),
}

REFERENCE = {
    "hermite_simpson_time": {
        "nx": 1212,
        "ng": 1662,
        "np": 8,
        "groups": {
            "dynamics": 280,
            "collocation": 480,
            "holonomic": 126,
            "virtual_constraints": 144,
            "impact": 64,
            "guard": 14,
            "periodicity": 22,
            "contact_wrench": 84,
            "swing_foot": 56,
            "bounds": 392,
        },
        "lbg_finite_sum": -363.94812,
        "ubg_finite_sum": 317.58495999999997,
        "lbg_inf": 20,
        "ubg_inf": 146,
        "lbg_weighted": -322.97606957882067,
        "x0_sum": -64.68438818362787,
        "f": 648.4703027821655,
        "g_sum": 28.683476306124035,
        "g_weighted": 20.214055164538532,
        "g_norm": 13.535390535999941,
        "f_random": 632.2912017152098,
        "g_random_weighted": 57.522249387435956,
    },
    "trapezoidal_state_free_duration": {
        "nx": 1056,
        "ng": 1432,
        "np": 8,
        "groups": {
            "dynamics": 240,
            "collocation": 400,
            "holonomic": 108,
            "virtual_constraints": 126,
            "impact": 64,
            "guard": 14,
            "periodicity": 22,
            "contact_wrench": 72,
            "swing_foot": 48,
            "bounds": 338,
        },
        "lbg_finite_sum": -311.44696,
        "ubg_finite_sum": 273.39568,
        "lbg_inf": 18,
        "ubg_inf": 126,
        "lbg_weighted": -276.50159108938544,
        "x0_sum": -52.965765301559486,
        "f": 647.3530684161115,
        "g_sum": 26.57026171363252,
        "g_weighted": 18.622375571888806,
        "g_norm": 12.740700147399531,
        "f_random": 651.7047012919022,
        "g_random_weighted": 32.991881060996114,
    },
}


def fingerprint(spec: GaitSpec, robot) -> dict:
    """Sizes, bounds and the cost and constraints at the kinematic guess and near it."""
    problem = build_gait_problem(spec, robot)
    _set_initial(problem, kinematic_guess(problem))
    opti = problem.opti
    x0 = np.array(opti.debug.value(opti.x, opti.initial())).ravel()
    p0 = np.array(opti.debug.value(opti.p, opti.value_parameters())).ravel()
    lbg = np.array(opti.debug.value(opti.lbg)).ravel()
    ubg = np.array(opti.debug.value(opti.ubg)).ravel()
    nlp = ca.Function("nlp", [opti.x, opti.p], [opti.f, opti.g])
    f, g = (np.array(v).ravel() for v in nlp(x0, p0))
    x_near = x0 + 0.01 * np.random.default_rng(0).standard_normal(x0.size)
    f_near, g_near = (np.array(v).ravel() for v in nlp(x_near, p0))
    w = np.arange(1, g.size + 1) / g.size  # weights that see the order of the constraints
    return {
        "nx": int(opti.nx),
        "ng": int(opti.ng),
        "np": int(opti.np),
        "groups": {name: group.size for name, group in problem.groups.items()},
        "lbg_finite_sum": float(lbg[np.isfinite(lbg)].sum()),
        "ubg_finite_sum": float(ubg[np.isfinite(ubg)].sum()),
        "lbg_inf": int((~np.isfinite(lbg)).sum()),
        "ubg_inf": int((~np.isfinite(ubg)).sum()),
        "lbg_weighted": float((np.where(np.isfinite(lbg), lbg, 0.0) * w).sum()),
        "x0_sum": float(x0.sum()),
        "f": float(f[0]),
        "g_sum": float(g.sum()),
        "g_weighted": float((g * w).sum()),
        "g_norm": float(np.linalg.norm(g)),
        "f_random": float(f_near[0]),
        "g_random_weighted": float((g_near * w).sum()),
    }


@pytest.mark.parametrize("name", sorted(SPECS))
def test_built_nlp_matches_the_reference_sizes_bounds_and_values(name, robot):
    """Same variables, constraint groups (in order), bounds, cost and constraint values."""
    found = fingerprint(SPECS[name], robot)
    expected = REFERENCE[name]
    assert list(found["groups"].items()) == list(expected["groups"].items())
    for key, value in expected.items():
        if key == "groups":
            continue
        if isinstance(value, int):
            assert found[key] == value, key
        else:
            assert found[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
