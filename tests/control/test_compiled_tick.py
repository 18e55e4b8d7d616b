"""The compiled tick arithmetic (targets, heading, ALIP state, footholds, tracking torques)
equals the NumPy reference :class:`TickMath` to 1e-9, setting by setting, and falls back to
it where it does not apply."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gaitlib.control.compiled import find_compiler, make_output_dynamics
from gaitlib.control.compiled_tick import CompiledTickMath, make_tick_math, tick_library
from gaitlib.control.heading import HeadingConfig, HeadingKeeper
from gaitlib.control.placement import FootholdPlanner, PlacementConfig
from gaitlib.control.step_targets import StepCurves
from gaitlib.control.tick_math import TickMath
from gaitlib.control.tracking import OutputTracker, Tracking, TrackingConfig
from gaitlib.library import GaitLibrary
from gaitlib.model.cassie import standing_configuration
from gaitlib.model.pivot import alip_pivots
from gaitlib.side import SIDES, Side

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
pytest.importorskip("casadi")

OPT = "-O0"
PHASES = (-0.1, 0.0, 0.35, 0.79, 1.0, 1.25)
UP = {Side.LEFT: 1.0, Side.RIGHT: -1.0}  # hip-yaw axes' world z signs (any ±1 will do)


@pytest.fixture(scope="module")
def dynamics(robot):
    return make_output_dynamics(robot, compiled=True)


@pytest.fixture(scope="module")
def library_file(robot, dynamics, tmp_path_factory):
    folder = tmp_path_factory.mktemp("tick-cache")
    return tick_library(robot, dynamics.fields, list(dynamics.toe_columns), folder, OPT)


@pytest.fixture(scope="module")
def domains(walking_library_path):
    from gaitlib.alip import MPCConfig
    from gaitlib.control.gaits import ControlGait
    from gaitlib.model.cassie import load_cassie

    library = GaitLibrary.open(walking_library_path)
    gait_id, gait = next(iter(library.gaits.items()))
    return ControlGait.from_gait(gait, gait_id, load_cassie(), MPCConfig())


def _pair(robot, dynamics, library_file, heading=None, placement=None, tracking=None):
    """``(NumPy TickMath, CompiledTickMath)`` on equal, separate collaborators."""
    made = []
    for compiled in (False, True):
        keeper = HeadingKeeper(heading or HeadingConfig(), UP)
        keeper.reset(0.05)
        footholds = FootholdPlanner(placement or PlacementConfig())
        footholds.offset_x_m, footholds.offset_y_m = 0.07, -0.03
        tracker = OutputTracker(tracking or TrackingConfig(), robot.torque_limits(), dynamics)
        args = (keeper, footholds, tracker, alip_pivots(robot), robot.total_mass)
        if compiled:
            made.append(CompiledTickMath(*args, dynamics=dynamics, library=library_file))
        else:
            made.append(TickMath(*args))
    return made


def _states(robot, n=6, seed=3):
    rng = np.random.default_rng(seed)
    q0 = robot.to_pinocchio_q(standing_configuration(robot))
    for _ in range(n):
        q = q0.copy()
        q[7:] += 0.1 * rng.standard_normal(14)
        q[3:7] += 0.1 * rng.standard_normal(4)
        q[3:7] /= np.linalg.norm(q[3:7])
        yield q, 0.5 * rng.standard_normal(20), rng


def _close(found, expected, tol=1e-9):
    found, expected = np.asarray(found, dtype=float), np.asarray(expected, dtype=float)
    scale = np.maximum(1.0, np.abs(expected))
    same_nan = np.isnan(found) == np.isnan(expected)
    return bool(same_nan.all() and (np.nan_to_num(np.abs(found - expected)) <= tol * scale).all())


class _Counted:
    """A kernel that counts its calls (to see that the compiled path ran)."""

    def __init__(self, kernel):
        self.kernel, self.inputs, self.calls = kernel, kernel.inputs, 0

    def __call__(self):
        self.calls += 1
        return self.kernel()


def _compare(robot, dynamics, pair, domains, q, v, rng):
    numpy_math, compiled_math = pair
    counted = compiled_math._targets = _Counted(compiled_math._targets)
    toes = compiled_math._torques = {k: _Counted(f) for k, f in compiled_math._torques.items()}
    for stance in SIDES:
        domain = domains.domains[stance]
        out = dynamics.evaluate(q, v, stance)
        curves = StepCurves(domain.alpha, out, domains.step_duration_s)
        incline, slope = float(rng.uniform(-10, 10)), float(rng.uniform(-0.2, 0.2))
        for phase in PHASES:
            sc = min(max(phase, 0.0), 1.0)
            nominal = domain.nominal(sc)
            fronts = [m.front(out, q, curves, phase, nominal, stance, incline, 0.1) for m in pair]
            expected, found = fronts
            for a, b in zip(found.targets, expected.targets, strict=True):
                assert _close(a, b), (stance, phase)
            assert _close(found.planes[:6], expected.planes[:6]), (stance, phase)
            assert _close(found.planes.com_velocity_mps, expected.planes.com_velocity_mps)
            assert _close(found.speed_mps, expected.speed_mps)
            assert (found.heading_error_rad is None) == (expected.heading_error_rad is None)
            if expected.heading_error_rad is not None:
                assert _close(found.heading_error_rad, expected.heading_error_rad)
            toe = robot.actuator_names.index(stance.joint("foot"))
            args = (sc, domains.step_duration_s, slope, 3.0, toe, -4.0, nominal.tau)
            (tau, e), (tau_n, e_n) = (
                m.torques(out, tuple(t.copy() for t in f.targets), *args)
                for m, f in zip((compiled_math, numpy_math), (found, expected), strict=True)
            )
            assert _close(tau, tau_n), (stance, phase, np.abs(tau - tau_n).max())
            assert _close(e, e_n), (stance, phase)
    ran = [counted.calls, *(k.calls for k in toes.values())]
    compiled_math._targets = counted.kernel
    compiled_math._torques = {k: f.kernel for k, f in toes.items()}
    linearization = compiled_math.tracker.config.law is Tracking.OUTPUT_LINEARIZATION
    assert ran == [2 * len(PHASES), len(PHASES) * linearization, len(PHASES) * linearization]


def test_compiled_tick_equals_numpy_on_random_states_and_phases(
    robot, dynamics, library_file, domains
):
    """Targets (before, inside and past the step), heading corrections, ALIP state, CoM
    speed, footholds, slope correction, torques and output errors agree to 1e-9, both
    stances, with the default settings."""
    pair = _pair(robot, dynamics, library_file)
    for q, v, rng in _states(robot):
        _compare(robot, dynamics, pair, domains, q, v, rng)


@pytest.mark.parametrize(
    "settings",
    [
        {"heading": HeadingConfig(gain=0.0)},
        {"heading": HeadingConfig(gain=0.7, max_error_rad=0.01)},
        {"placement": PlacementConfig(lateral=False, terrain_height_correction=False)},
        {"placement": PlacementConfig(sagittal_gain=0.0)},
        {"tracking": TrackingConfig(torque_scale_limit=0.05)},
    ],
    ids=["no-heading", "clipped-heading", "no-lateral-no-slope", "no-sagittal", "clipped"],
)
def test_compiled_tick_equals_numpy_with_other_settings(
    robot, dynamics, library_file, domains, settings
):
    """Heading off or clipped, footholds or the slope correction off, torques at their
    limits: the compiled arithmetic follows the NumPy one's branches to 1e-9."""
    pair = _pair(robot, dynamics, library_file, **settings)
    for q, v, rng in _states(robot, n=2, seed=11):
        _compare(robot, dynamics, pair, domains, q, v, rng)


def test_a_nan_state_gives_nan_torques_on_both_paths(robot, dynamics, library_file, domains):
    """A NaN in the state reaches the torques (the tick's fault check sees it) rather than
    being clipped into a finite number."""
    numpy_math, compiled_math = _pair(robot, dynamics, library_file)
    q, v, _ = next(_states(robot, n=1))
    v[8] = np.nan
    domain = domains.domains[Side.LEFT]
    out = dynamics.evaluate(q, v, Side.LEFT)
    curves = StepCurves(domain.alpha, out, domains.step_duration_s)
    nominal = domain.nominal(0.5)
    toe = robot.actuator_names.index(Side.LEFT.joint("foot"))
    for math_ in (numpy_math, compiled_math):
        front = math_.front(out, q, curves, 0.5, nominal, Side.LEFT, 0.0, 0.1)
        tau, _ = math_.torques(out, front.targets, 0.5, 0.4, 0.0, 0.0, toe, 1.0, nominal.tau)
        assert np.isnan(tau).any()


def test_what_the_kernels_do_not_cover_takes_the_numpy_path(robot, dynamics, library_file, domains):
    """Curves of degree 8 or more, the joint-PD law and NumPy output dynamics use the NumPy
    methods (same results), and make_tick_math gives the NumPy class for NumPy dynamics."""
    joint_pd = TrackingConfig(law=Tracking.JOINT_PD)
    numpy_math, compiled_math = _pair(robot, dynamics, library_file, tracking=joint_pd)
    domain = domains.domains[Side.RIGHT]
    q, v, _ = next(_states(robot, n=1))
    out = dynamics.evaluate(q, v, Side.RIGHT)
    alpha = np.repeat(domain.alpha, 2, axis=1)  # degree 11
    curves = StepCurves(alpha, out, domains.step_duration_s)
    nominal = domain.nominal(0.4)
    fronts = [m.front(out, q, curves, 0.4, nominal, Side.RIGHT, 0.0, 0.1) for m in
              (numpy_math, compiled_math)]  # fmt: skip
    for a, b in zip(fronts[0].targets, fronts[1].targets, strict=True):
        np.testing.assert_array_equal(a, b)
    toe = robot.actuator_names.index(Side.RIGHT.joint("foot"))
    results = [
        m.torques(out, f.targets, 0.4, 0.4, 0.0, 0.0, toe, 1.0, nominal.tau)
        for m, f in zip((numpy_math, compiled_math), fronts, strict=True)
    ]
    np.testing.assert_array_equal(results[0][0], results[1][0])
    heading, footholds, tracker = numpy_math.heading, numpy_math.footholds, numpy_math.tracker
    numpy_dynamics = make_output_dynamics(robot, compiled=False)
    made = make_tick_math(heading, footholds, tracker, {}, 1.0, numpy_dynamics)
    assert type(made) is TickMath


def test_missing_compiler_gives_the_numpy_tick_math_with_one_warning(
    robot, dynamics, tmp_path, monkeypatch
):
    """With no compiler and a cold cache the factory warns once and returns TickMath."""
    monkeypatch.setenv("CC", "/nonexistent/cc")
    parts = (HeadingKeeper(HeadingConfig(), UP), FootholdPlanner(PlacementConfig()))
    tracker = OutputTracker(TrackingConfig(), robot.torque_limits(), dynamics)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        made = make_tick_math(*parts, tracker, {}, 1.0, dynamics, folder=tmp_path)
    assert type(made) is TickMath
    assert len(caught) == 1 and "no C compiler" in str(caught[0].message)


def test_the_loader_agrees_with_the_kernels_on_their_layout():
    """compiled_tick (which must not import CasADi) and tick_kernels name the same padded
    curve width and parameter counts."""
    from gaitlib.control import compiled_tick
    from gaitlib.model import tick_kernels

    assert compiled_tick.MAX_COEFFICIENTS == tick_kernels.MAX_COEFFICIENTS
    assert len(tick_kernels.TARGETS_PARAMETERS) == compiled_tick._N_TARGETS_P
    assert len(tick_kernels.TORQUES_PARAMETERS) == compiled_tick._N_TORQUES_P


def test_a_warm_controller_imports_neither_casadi_nor_the_optimizer(walking_library_path):
    """With warm caches, building the walking controller (compiled dynamics and tick
    arithmetic) loads the libraries without importing CasADi or gaitlib.optimization."""
    import subprocess
    import sys

    from gaitlib.control.walking import WalkingController

    WalkingController(walking_library_path)  # warms the default cache if needed
    code = (
        "import sys; from gaitlib.control.walking import WalkingController; "
        f"c = WalkingController({str(walking_library_path)!r}); "
        "assert type(c.tick_math).__name__ == 'CompiledTickMath', type(c.tick_math); "
        "bad = [m for m in sys.modules if m == 'casadi' or m.startswith('gaitlib.optimization')]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
