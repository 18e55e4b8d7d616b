"""The launch's double-support dynamics from the compiled kernels (see :mod:`.compiled`).

:func:`make_double_support_dynamics` returns a :class:`CompiledDoubleSupportDynamics`, whose
``evaluate(q, v)`` is the kernel ``double_support`` of :mod:`gaitlib.model.double_support_kernel`
(the same library and cache as the output dynamics), or the NumPy
:class:`~gaitlib.control.double_support.DoubleSupportDynamics`. The launch plan's
``correction_map`` and ``joint_shift`` (a few calls per launch, with SVDs) stay NumPy.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gaitlib.control.compiled import (
    OPT_LEVEL,
    Kernel,
    KernelBuildError,
    cached_or_built,
    choose_path,
)
from gaitlib.control.double_support import DoubleSupportDynamics
from gaitlib.model.cassie import CassieModel

__all__ = ["CompiledDoubleSupportDynamics", "make_double_support_dynamics"]


class CompiledDoubleSupportDynamics:
    """:class:`DoubleSupportDynamics` with a compiled ``evaluate``.

    Args:
        robot: The design model.
        library: Path of the compiled kernels.
        fields: ``(name, shape)`` of the kernel's results (the manifest's).
    """

    def __init__(self, robot: CassieModel, library: Path, fields: list) -> None:
        self.robot = robot
        self.library_path = Path(library)
        sizes = [int(np.prod(shape)) for _, shape in fields]
        try:
            lib = ctypes.PyDLL(str(self.library_path))
            self._kernel = Kernel(lib, "double_support", [robot.nq, robot.nv], sizes)
        except (OSError, AttributeError) as err:
            raise KernelBuildError(f"cannot load {library} ({err})", path=library) from err
        self._numpy = DoubleSupportDynamics(robot)
        offsets = [int(o) for o in self._kernel.offsets]
        self._parts = [slice(offsets[k], offsets[k + 1]) for k in range(len(fields))]
        self._a_shape = tuple(reversed(fields[2][1]))  # column-major: reshape, then transpose
        self._feet_shape = tuple(reversed(fields[4][1]))  # a column per foot: rows here

    @classmethod
    def load(
        cls, robot: CassieModel, folder: Path | None = None, opt_level: str = OPT_LEVEL
    ) -> CompiledDoubleSupportDynamics:
        """From the cache (``folder``, default ``compiled.cache_dir()``), built on a miss."""
        library, entry = cached_or_built(robot, folder, opt_level)
        fields = [(name, tuple(shape)) for name, shape in entry["double_support_fields"]]
        return cls(robot, library, fields)

    def evaluate(self, q: np.ndarray, v: np.ndarray):
        """``(y (6,), dy (6,), A (6 × 10), b (6,), feet positions (2 × 3))``, as NumPy's."""
        kernel = self._kernel
        kernel.inputs[0][:] = q
        kernel.inputs[1][:] = v
        flat = kernel()
        y, dy, A, b, feet = (flat[part] for part in self._parts)
        return y, dy, A.reshape(self._a_shape).T, b, feet.reshape(self._feet_shape)

    def correction_map(self, q: np.ndarray, v: np.ndarray):
        """As :meth:`DoubleSupportDynamics.correction_map` (NumPy)."""
        return self._numpy.correction_map(q, v)

    def joint_shift(self, q: np.ndarray, v: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """As :meth:`DoubleSupportDynamics.joint_shift` (NumPy)."""
        return self._numpy.joint_shift(q, v, dy)


def make_double_support_dynamics(
    robot: CassieModel, compiled: bool | None = None, folder: Path | None = None
) -> DoubleSupportDynamics | CompiledDoubleSupportDynamics:
    """The double-support dynamics for the launch: compiled if possible (as
    :func:`gaitlib.control.compiled.make_output_dynamics`: ``None`` falls back with one
    warning, ``True`` raises :class:`KernelBuildError`, ``False`` is NumPy)."""
    return choose_path(
        compiled,
        lambda: CompiledDoubleSupportDynamics.load(robot, folder),
        lambda: DoubleSupportDynamics(robot),
        "double-support dynamics",
    )
