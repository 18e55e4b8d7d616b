"""The compiled kernels (gaitlib.control.compiled, compiled_double_support) against the NumPy
paths, and their cache.

One compile for the session, at ``-O0`` (the same C code as the default ``-O1``, built ~5×
faster): ~21 s including the CasADi graphs on this 2-core machine (load ~2); the
corrupted-entry test compiles once more (~21 s); the file takes ~45 s in all.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from gaitlib.control import compiled as compiled_module
from gaitlib.control.compiled import (
    CompiledOutputDynamics,
    KernelBuildError,
    make_output_dynamics,
)
from gaitlib.control.compiled_double_support import (
    CompiledDoubleSupportDynamics,
    make_double_support_dynamics,
)
from gaitlib.control.double_support import DoubleSupportDynamics
from gaitlib.control.output_dynamics import OutputDynamics
from gaitlib.model.cassie import standing_configuration
from gaitlib.side import SIDES

pytestmark = pytest.mark.skipif(compiled_module.find_compiler() is None, reason="no C compiler")

OPT = "-O0"
SHARED_FIELDS = (
    "y",
    "dy",
    "A",
    "b",
    "J",
    "drift",
    "stance_fixed_rows",
    "stance_point_velocity_world_mps",
    "stance_sole_low_m",
    "swing_sole_low_m",
    "stance_point_world_m",
    "swing_point_world_m",
    "stance_rotation",
    "com_world_m",
    "stance_pitch_rate_radps",
    "swing_heading_rad",
    "com_velocity_world_mps",
    "angular_momentum_about_com",
)


@pytest.fixture(scope="session")
def kernel_cache(robot, tmp_path_factory):
    """A cache folder holding the session's one compiled build."""
    folder = tmp_path_factory.mktemp("gaitlib-cache")
    start = time.perf_counter()
    CompiledOutputDynamics.load(robot, folder, OPT)
    print(f"compiled kernels built in {time.perf_counter() - start:.1f} s")
    return folder


@pytest.fixture(scope="session")
def compiled(robot, kernel_cache):
    """The compiled output dynamics, loaded from the session's cache."""
    return CompiledOutputDynamics.load(robot, kernel_cache, OPT)


def _states(robot, n=20, seed=7):
    """Random states near the standing pose (joints ±0.1 rad, tilted base, random rates)."""
    rng = np.random.default_rng(seed)
    q0 = robot.to_pinocchio_q(standing_configuration(robot))
    for _ in range(n):
        q = q0.copy()
        q[7:] += 0.1 * rng.standard_normal(14)
        q[:3] += 0.05 * rng.standard_normal(3)
        q[3:7] += 0.1 * rng.standard_normal(4)
        q[3:7] /= np.linalg.norm(q[3:7])  # Pinocchio would read a scaled rotation otherwise
        yield q, 0.5 * rng.standard_normal(20), rng


def _close(found, expected, tol=1e-9):
    found, expected = np.asarray(found, dtype=float), np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.abs(expected).max()))
    return float(np.abs(found - expected).max()) <= tol * scale


def test_compiled_evaluate_equals_numpy_path_on_random_states(robot, compiled):
    """Every field the tick reads (y, ẏ, A, b, points, rotations, CoM, momentum, ...) and the
    Jacobian rows agree with the Pinocchio path to 1e-9 (relative to magnitude), both stances."""
    numpy_path = OutputDynamics(robot)
    for q, v, _ in _states(robot):
        for side in SIDES:
            expected = numpy_path.evaluate(q, v, side.value)
            found = compiled.evaluate(q, v, side.value)
            for name in SHARED_FIELDS:
                assert _close(getattr(found, name), getattr(expected, name)), (name, side)
            assert found.free_columns == expected.free_columns
            assert _close(found.joint_map, expected.joint_map)


def test_compiled_solve_inputs_equals_numpy_solve(robot, compiled):
    """The damped least-squares torques agree with OutputDynamics.solve_inputs to 1e-9."""
    numpy_path = OutputDynamics(robot)
    toes = {s: list(robot.actuator_names).index(s.joint("foot")) for s in SIDES}
    for q, v, rng in _states(robot, seed=11):
        for side in SIDES:
            out = compiled.evaluate(q, v, side.value)
            ydd, reference = 5.0 * rng.standard_normal(9), 20.0 * rng.standard_normal(10)
            args = (ydd, toes[side], float(rng.normal(0, 10)), reference, 0.3)
            expected = OutputDynamics.solve_inputs(numpy_path.evaluate(q, v, side.value), *args)
            assert _close(compiled.solve_inputs(out, *args), expected)


def test_compiled_double_support_equals_numpy_path_on_random_states(robot, kernel_cache):
    """The launch's y, ẏ, A, b and feet agree with DoubleSupportDynamics to 1e-9 (relative)."""
    numpy_path = DoubleSupportDynamics(robot)
    compiled_ds = CompiledDoubleSupportDynamics.load(robot, kernel_cache, OPT)
    for q, v, _ in _states(robot, seed=13):
        expected, found = numpy_path.evaluate(q, v), compiled_ds.evaluate(q, v)
        for name, a, b in zip(("y", "dy", "A", "b", "feet"), found, expected, strict=True):
            assert np.shape(a) == np.shape(b) and _close(a, b), name


def test_evaluate_returns_arrays_that_later_calls_do_not_overwrite(robot, compiled):
    """An OutputState kept across ticks keeps its values (the kernel's buffer is copied)."""
    states = _states(robot, n=2)
    (q1, v1, _), (q2, v2, _) = states
    first = compiled.evaluate(q1, v1, "left")
    kept = first.A.copy(), first.y.copy()
    compiled.evaluate(q2, v2, "left")
    assert np.array_equal(first.A, kept[0]) and np.array_equal(first.y, kept[1])


def test_second_build_loads_from_cache_without_compiling(robot, kernel_cache, monkeypatch):
    """A warm cache loads in well under 5 s, neither generating nor compiling code."""

    def no_build(*args, **kwargs):
        raise AssertionError("the cache was not used")

    monkeypatch.setattr(compiled_module, "build_library", no_build)
    start = time.perf_counter()
    dynamics = CompiledOutputDynamics.load(robot, kernel_cache, OPT)
    assert time.perf_counter() - start < 2.0
    assert dynamics.library_path.parent == kernel_cache


def test_a_warm_load_imports_neither_casadi_nor_the_optimizer(kernel_cache):
    """Loading the compiled dynamics from the cache needs no CasADi (and never the optimizer)."""
    code = (
        "import sys; from gaitlib.model.cassie import load_cassie; "
        "from gaitlib.control.compiled import CompiledOutputDynamics; "
        f"CompiledOutputDynamics.load(load_cassie(), {str(kernel_cache)!r}, {OPT!r}); "
        "bad = [m for m in sys.modules if m == 'casadi' or m.startswith('gaitlib.optimization')]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_compiler_falls_back_to_numpy_with_one_warning(robot, tmp_path, monkeypatch):
    """With CC naming no program and a cold cache, the factory warns once and returns the
    NumPy output dynamics (the double-support factory likewise); with compiled=True it raises
    a KernelBuildError instead."""
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        dynamics = make_output_dynamics(robot, folder=tmp_path)
    assert isinstance(dynamics, OutputDynamics)
    assert len(caught) == 1 and "no C compiler" in str(caught[0].message)
    with pytest.raises(KernelBuildError, match="no C compiler"):
        make_output_dynamics(robot, compiled=True, folder=tmp_path)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        assert isinstance(
            make_double_support_dynamics(robot, folder=tmp_path), DoubleSupportDynamics
        )


def test_corrupted_cache_entry_is_rebuilt_not_loaded(robot, kernel_cache, tmp_path, monkeypatch):
    """A library whose bytes no longer match its manifest is compiled again, and the new one
    evaluates like the original."""
    folder = tmp_path / "cache"
    shutil.copytree(kernel_cache, folder)
    (library,) = folder.glob("*.so")
    library.write_bytes(library.read_bytes()[:1000])  # a truncated file
    builds = []
    real_build = compiled_module.build_library

    def counting_build(*args, **kwargs):
        builds.append(args)
        return real_build(*args, **kwargs)

    monkeypatch.setattr(compiled_module, "build_library", counting_build)
    rebuilt = CompiledOutputDynamics.load(robot, folder, OPT)
    assert len(builds) == 1
    q, v, _ = next(_states(robot, n=1))
    expected = OutputDynamics(robot).evaluate(q, v, "right")
    assert _close(rebuilt.evaluate(q, v, "right").A, expected.A)
