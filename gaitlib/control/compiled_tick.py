"""The tick's arithmetic compiled: C code of :mod:`gaitlib.model.tick_kernels`, cached.

:class:`CompiledTickMath` computes what :class:`~gaitlib.control.tick_math.TickMath` does in
two C calls per tick (``tick_targets`` and ``tick_torques_<toe>``) on the compiled output
dynamics' flat result, in place of ~20 NumPy and ``math`` calls of 1-10 µs each. The kernels
are built like the output dynamics' (:mod:`gaitlib.control.kernel_library`) into their own
small library, ``tick-<key>.so`` in the same cache folder, so that changing them does not
rebuild the output dynamics. :func:`make_tick_math` falls back to the NumPy class with one
warning when they cannot be built, and the compiled class uses the NumPy methods for what the
kernels do not cover (NumPy output dynamics, curves of degree 8 or more, the joint-PD law, an
undamped solve). Measured in ``docs/decisions/0103-compiled-tick-arithmetic.md``.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

from gaitlib.alip import WorldPlanes
from gaitlib.control.compiled import OPT_LEVEL, CompiledOutputDynamics, choose_path
from gaitlib.control.kernel_library import (
    Kernel,
    KernelBuildError,
    cache_dir,
    cached_library,
    compile_functions,
    library_key,
    start_build,
)
from gaitlib.control.output_dynamics import N_OUTPUTS
from gaitlib.control.tick_math import TickFront, TickMath
from gaitlib.control.tracking import Tracking
from gaitlib.side import SIDES

__all__ = ["CompiledTickMath", "make_tick_math"]

_SOURCES = ("gaitlib.model.tick_kernels", "gaitlib.model.kernels")
MAX_COEFFICIENTS = 8  # tick_kernels.MAX_COEFFICIENTS (not imported: it imports CasADi)
_N_TARGETS_P, _N_TORQUES_P = 15, 8  # len(TARGETS_PARAMETERS), len(TORQUES_PARAMETERS)


def tick_key(fields: list, toes: list[int], n_u: int, opt_level: str = OPT_LEVEL) -> str:
    """Hash of everything the tick kernels depend on (without importing CasADi)."""
    parts = {"fields": [[name, list(shape)] for name, shape in fields], "toes": list(toes)}
    return library_key(_SOURCES, {**parts, "inputs": n_u}, opt_level)


def tick_library(
    robot, fields: list, toes: list[int], folder: Path | None = None, opt_level: str = OPT_LEVEL
) -> Path:
    """The tick kernels' library from the cache (``folder``, default :func:`cache_dir`),
    built on a miss.

    Raises:
        KernelBuildError: no compiler or CasADi, or the compiler failed.
    """
    folder = Path(folder) if folder is not None else cache_dir()
    n_u = len(robot.actuator_names)
    key = tick_key(fields, toes, n_u, opt_level)
    entry = cached_library(folder, f"tick-{key}")
    if entry is not None:
        return entry[0]
    compiler, work = start_build(folder, key)
    from gaitlib.model.kernels import ControllerKernels
    from gaitlib.model.tick_kernels import tick_targets, tick_torques

    kernels = ControllerKernels(robot)
    functions = [tick_targets(fields)]
    functions += [tick_torques(fields, kernels.solve_inputs(k), k) for k in toes]
    entry = {"fields": [[name, list(shape)] for name, shape in fields]}
    return compile_functions(functions, compiler, folder, work, f"tick-{key}", entry, opt_level)[0]


class CompiledTickMath(TickMath):
    """:class:`TickMath` from the compiled tick kernels (the same arguments, plus):

    Args:
        dynamics: The compiled output dynamics whose flat results the kernels read.
        library: The tick kernels' library (:func:`tick_library`).
    """

    def __init__(
        self, heading, footholds, tracker, pivots, mass_kg, *, dynamics, library: Path
    ) -> None:
        super().__init__(heading, footholds, tracker, pivots, mass_kg)
        n_flat = int(dynamics.flat_size)
        n_u = len(tracker.limit)
        try:
            lib = ctypes.PyDLL(str(library))
            self._targets = Kernel(
                lib, "tick_targets", [n_flat, 21, 3 * N_OUTPUTS * MAX_COEFFICIENTS, _N_TARGETS_P],
                [3 * N_OUTPUTS, 3, 6, 3, 1],
            )  # fmt: skip
            sizes = [n_flat, 3 * N_OUTPUTS, _N_TORQUES_P, 2 * N_OUTPUTS + 2 * n_u]
            self._torques = {
                k: Kernel(lib, f"tick_torques_{k}", sizes, [n_u, N_OUTPUTS])
                for k in dynamics.toe_columns
            }
        except (OSError, AttributeError) as err:
            raise KernelBuildError(f"cannot load {library} ({err})", path=library) from err
        for kernel in self._torques.values():  # kp, kd, (nominal torques), limits
            gains = kernel.inputs[3]
            gains[: 2 * N_OUTPUTS] = tracker.config.kp_per_s2 + tracker.config.kd_per_s
            gains[2 * N_OUTPUTS + n_u :] = tracker.limit
        self._nominal = slice(2 * N_OUTPUTS, 2 * N_OUTPUTS + n_u)
        # The stacked curves in the kernel's layout (27 × 8, column-major), per StepCurves.
        self._curves_seen = None
        self._curves_view = self._targets.inputs[2].reshape(MAX_COEFFICIENTS, 3 * N_OUTPUTS).T
        up = heading.hip_yaw_up
        self._up = {s: (up[s], up[s.other]) for s in SIDES}
        self._pivot = {s: tuple(pivots[s].offset_in_contact_m.tolist()) for s in SIDES}
        self._linearization = tracker.config.law is Tracking.OUTPUT_LINEARIZATION
        self._damping = float(tracker.config.output_damping)

    def front(self, out, q, curves, phase, nominal, stance, incline_deg, late_descent_mps):
        """As :meth:`TickMath.front` (one C call)."""
        flat = getattr(out, "kernel_output", None)
        stacked = curves.stacked
        if flat is None or stacked.shape[1] > MAX_COEFFICIENTS:
            return super().front(out, q, curves, phase, nominal, stance, incline_deg,
                                 late_descent_mps)  # fmt: skip
        kernel = self._targets
        inputs = kernel.inputs
        inputs[0][:] = flat
        inputs[1][:] = q
        if curves is not self._curves_seen:
            self._curves_view[:] = 0.0
            self._curves_view[:, : stacked.shape[1]] = stacked
            self._curves_seen = curves
        heading, (up, up_swing), pivot = self.heading, self._up[stance], self._pivot[stance]
        config = heading.config
        inputs[3][:] = (
            phase, curves.T, late_descent_mps, heading.heading_rad, config.gain,
            config.max_error_rad, up, up_swing, nominal.pelvis_yaw_rad,
            nominal.swing_heading_rad, self.mass_kg, incline_deg, *pivot,
        )  # fmt: skip
        result = kernel()
        n = N_OUTPUTS
        values = result[27:40].tolist()
        targets = (result[:n], result[n : 2 * n], result[2 * n : 3 * n])
        planes = WorldPlanes(*values[3:9], result[36:39])
        error = values[2] if config.gain > 0.0 else None
        return TickFront(targets, planes, values[12], error)

    def torques(
        self, out, targets, phase, step_duration_s, slope, gait_incline_deg, toe, toe_torque_Nm,
        nominal_Nm,
    ):  # fmt: skip
        """As :meth:`TickMath.torques` (one C call)."""
        flat = getattr(out, "kernel_output", None)
        kernel = self._torques.get(toe)
        if flat is None or kernel is None or not self._linearization or self._damping <= 0.0:
            return super().torques(out, targets, phase, step_duration_s, slope,
                                   gait_incline_deg, toe, toe_torque_Nm, nominal_Nm)  # fmt: skip
        inputs = kernel.inputs
        inputs[0][:] = flat
        n, packed = N_OUTPUTS, inputs[1]
        packed[:n], packed[n : 2 * n], packed[2 * n :] = targets
        footholds = self.footholds
        config = footholds.config
        rise = 0.0
        if config.terrain_height_correction:
            rise = math.tan(math.radians(gait_incline_deg)) - slope
        inputs[2][:] = (
            phase, step_duration_s, footholds.offset_y_m if config.lateral else 0.0,
            footholds.offset_x_m if config.sagittal_gain > 0 else 0.0, slope, rise,
            toe_torque_Nm, self._damping,
        )  # fmt: skip
        inputs[3][self._nominal] = nominal_Nm
        result = kernel()
        return result[: len(self.tracker.limit)], result[len(self.tracker.limit) :]


def make_tick_math(
    heading, footholds, tracker, pivots, mass_kg, dynamics, compiled: bool | None = None,
    folder: Path | None = None,
) -> TickMath:  # fmt: skip
    """The tick arithmetic: compiled when ``dynamics`` is (``compiled`` as in
    :func:`~gaitlib.control.compiled.make_output_dynamics`), else the NumPy :class:`TickMath`.

    Raises:
        KernelBuildError: ``compiled=True`` and the kernels cannot be built or loaded.
    """
    args = (heading, footholds, tracker, pivots, mass_kg)
    if not isinstance(dynamics, CompiledOutputDynamics):
        return TickMath(*args)  # the NumPy dynamics already warned, if they did

    def load() -> CompiledTickMath:
        toes = list(dynamics.toe_columns)
        library = tick_library(dynamics.robot, dynamics.fields, toes, folder)
        return CompiledTickMath(*args, dynamics=dynamics, library=library)

    return choose_path(compiled, load, lambda: TickMath(*args), "tick arithmetic")
