"""The output dynamics compiled: C code of :mod:`gaitlib.model.kernels`, built once and cached.

:func:`make_output_dynamics` is what the controller calls. The compiled path generates C code
for the kernels with CasADi, compiles it with the system C compiler (``$CC``, else ``cc``) into
one shared library, and caches it in :func:`cache_dir` under a key of everything the code
depends on (model file, armature, frames, actuators, the kernels' source, CasADi's version,
the compiler flags). With a warm cache neither CasADi nor the compiler runs: the library is
checked against its manifest's digest and loaded with :mod:`ctypes`; each call passes
preallocated NumPy buffers to the generated C function. Entries are written atomically (temp
file + rename, the manifest last), so a concurrent process sees a whole entry or none; a
corrupted entry fails its digest and is rebuilt. Measurements behind the choices:
``docs/decisions/0101-compiled-tick.md``.
"""

from __future__ import annotations

import ctypes
import warnings
from pathlib import Path

import numpy as np

from gaitlib.control.kernel_library import (
    Kernel,
    KernelBuildError,
    cache_dir,
    cached_library,
    compile_functions,
    find_compiler,
    library_key,
    start_build,
)
from gaitlib.control.output_dynamics import OutputDynamics, OutputState, StanceJointMap
from gaitlib.model.cassie import CassieModel
from gaitlib.side import SIDES, Side

__all__ = [
    "CompiledOutputDynamics",
    "Kernel",
    "KernelBuildError",
    "cache_dir",
    "find_compiler",
    "make_output_dynamics",
]

OPT_LEVEL = "-O1"  # 0101: 2.5× faster than −O0 at run time; −O2 only doubles the compile
_KERNEL_SOURCES = (
    "gaitlib.model.kernels",
    "gaitlib.model.double_support_kernel",
    "gaitlib.model.symbolic",
)


def _toe_columns(robot: CassieModel) -> dict[Side, int]:
    """Actuator column of each stance toe (the input fixed in the torque solve)."""
    return {s: list(robot.actuator_names).index(s.joint("foot")) for s in SIDES}


def kernel_key(robot: CassieModel, opt_level: str = OPT_LEVEL) -> str:
    """Hash of everything the compiled kernels depend on (without importing CasADi)."""
    desc = robot.description
    parts = {
        "urdf_sha256": robot.urdf_sha256,
        "armature": [float(a) for a in robot.armature],
        "contacts": [[c.side, c.frame, c.toe_frame, c.heel_frame] for c in desc.contacts],
        "closures": [[c.frame_a, c.frame_b] for c in desc.closures],
        "actuators": list(robot.actuator_names),
    }
    return library_key(_KERNEL_SOURCES, parts, opt_level)


def build_library(
    robot: CassieModel, folder: Path, key: str, opt_level: str = OPT_LEVEL
) -> tuple[Path, dict]:
    """Generate, compile and cache the kernels' shared library; returns it and its manifest.

    Raises:
        KernelBuildError: no compiler, or it failed (its output is in the message).
    """
    compiler, work = start_build(folder, key)
    from gaitlib.model.double_support_kernel import DOUBLE_SUPPORT_FIELDS, build_double_support
    from gaitlib.model.kernels import OUTPUT_FIELDS, ControllerKernels

    kernels = ControllerKernels(robot)
    functions = [kernels.output_dynamics(s) for s in SIDES]
    functions += [kernels.solve_inputs(k) for k in _toe_columns(robot).values()]
    functions.append(build_double_support(kernels))
    entry = {"fields": OUTPUT_FIELDS, "double_support_fields": DOUBLE_SUPPORT_FIELDS}
    return compile_functions(functions, compiler, folder, work, f"kernels-{key}", entry, opt_level)


def cached_or_built(
    robot: CassieModel, folder: Path | None = None, opt_level: str = OPT_LEVEL
) -> tuple[Path, dict]:
    """The kernels' library and manifest from the cache (``folder``, default
    :func:`cache_dir`), built on a miss."""
    folder = Path(folder) if folder is not None else cache_dir()
    key = kernel_key(robot, opt_level)
    entry = cached_library(folder, f"kernels-{key}")
    return entry if entry is not None else build_library(robot, folder, key, opt_level)


class CompiledOutputDynamics:
    """:class:`OutputDynamics`' ``evaluate`` and ``solve_inputs`` from compiled kernels.

    Build with :meth:`load` (or :func:`make_output_dynamics`). ``evaluate`` with
    ``dynamics=False`` runs the same kernel and drops ``A`` and ``b``.

    Args:
        robot: The design model.
        library: Path of the compiled kernels (from :func:`build_library`).
        fields: ``(name, shape)`` of the output kernels' results, in order (column-major).
    """

    joint_corrections = staticmethod(OutputDynamics.joint_corrections)

    def __init__(self, robot: CassieModel, library: Path, fields: list) -> None:
        self.robot = robot
        self.library_path = Path(library)
        self.fields = [(name, tuple(shape)) for name, shape in fields]
        try:
            # PyDLL keeps the GIL: no release and re-take around a call of tens of µs.
            lib = ctypes.PyDLL(str(self.library_path))
            sizes = [int(np.prod(shape)) for _, shape in fields]
            self._evaluate = {
                s: Kernel(lib, f"output_dynamics_{s.value}", [robot.nq, robot.nv], sizes)
                for s in SIDES
            }
            self._toe = _toe_columns(robot)
            self._solve = {
                k: Kernel(lib, f"solve_inputs_{k}", [90, 9, 9, 1, 10, 1], [10])
                for k in self._toe.values()
            }
        except (OSError, AttributeError) as err:
            raise KernelBuildError(f"cannot load {library} ({err})", path=library) from err
        act = np.asarray(robot.actuator_indices, dtype=int)
        self._joint_maps = {
            s: StanceJointMap(robot.nv, act, robot.index(s.joint("foot"))) for s in SIDES
        }
        # Where each field sits in a kernel's flat output: scalars, vectors, matrices.
        offsets = [int(o) for o in self._evaluate[Side.LEFT].offsets]
        scalars, self._vectors, self._matrices = [], [], []
        for k, (name, shape) in enumerate(fields):
            start, stop = offsets[k], offsets[k + 1]
            if not shape:
                scalars.append((name, start))
            elif len(shape) == 1:
                self._vectors.append((name, slice(start, stop)))
            else:  # column-major: the transpose of the row-major reshape (cols, rows)
                self._matrices.append((name, slice(start, stop), (shape[1], shape[0])))
        self._scalar_names = tuple(name for name, _ in scalars)  # gathered with one index
        self._scalar_at = np.array([start for _, start in scalars], dtype=np.intp)
        for s in SIDES:  # look-ups by the string value too, without Side.of per call
            self._evaluate[s.value] = self._evaluate[s]
            self._joint_maps[s.value] = self._joint_maps[s]

    @property
    def flat_size(self) -> int:
        """Length of an ``evaluate`` kernel's flat result (``OutputState.kernel_output``)."""
        return int(self._evaluate[Side.LEFT].offsets[-1])

    @property
    def toe_columns(self) -> tuple[int, ...]:
        """The actuator columns of the stance toes (each side's torque solve fixes one)."""
        return tuple(self._toe.values())

    @classmethod
    def load(
        cls, robot: CassieModel, folder: Path | None = None, opt_level: str = OPT_LEVEL
    ) -> CompiledOutputDynamics:
        """From the cache (``folder``, default :func:`cache_dir`), building it on a miss."""
        library, entry = cached_or_built(robot, folder, opt_level)
        return cls(robot, library, [(name, tuple(shape)) for name, shape in entry["fields"]])

    def evaluate(
        self, q: np.ndarray, v: np.ndarray, stance: Side | str, dynamics: bool = True
    ) -> OutputState:
        """As :meth:`OutputDynamics.evaluate`, plus the CoM velocity and angular momentum."""
        kernel = self._evaluate[stance]
        kernel.inputs[0][:] = q
        kernel.inputs[1][:] = v
        flat = kernel()
        joint_map = self._joint_maps[stance]
        # The dataclass's generated __init__ costs ~16 µs for its 20 frozen fields (measured,
        # 0101); the same attributes are set directly instead.
        state = object.__new__(OutputState)
        fields = state.__dict__
        fields["kernel_output"] = flat  # for the compiled tick arithmetic (compiled_tick)
        fields["free_columns"] = joint_map.free_columns
        fields["joint_map_solver"] = joint_map
        fields.update(zip(self._scalar_names, flat[self._scalar_at].tolist(), strict=True))
        for name, part in self._vectors:
            fields[name] = flat[part]
        for name, part, shape in self._matrices:
            fields[name] = flat[part].reshape(shape).T
        if not dynamics:
            fields["A"] = fields["b"] = None
        return state

    def solve_inputs(
        self,
        out: OutputState,
        ydd_desired: np.ndarray,
        fixed_index: int,
        fixed_value: float,
        reference: np.ndarray | None = None,
        damping: float = 0.0,
    ) -> np.ndarray:
        """As :meth:`OutputDynamics.solve_inputs`; compiled for ``damping`` > 0 with a stance
        toe fixed (the controller's case), else the NumPy solve."""
        kernel = self._solve.get(fixed_index)
        if kernel is None or damping <= 0.0:
            return OutputDynamics.solve_inputs(
                out, ydd_desired, fixed_index, fixed_value, reference, damping
            )
        A, b, ydd, fixed, ref, lam = kernel.inputs
        A[:] = out.A.ravel(order="F")
        b[:] = out.b
        ydd[:] = ydd_desired
        fixed[0] = fixed_value
        ref[:] = 0.0 if reference is None else reference
        lam[0] = damping
        return kernel()  # AᵀA + λ²I is positive definite: no singular case


def make_output_dynamics(
    robot: CassieModel, compiled: bool | None = None, folder: Path | None = None
) -> OutputDynamics | CompiledOutputDynamics:
    """The output dynamics for the controller: compiled if possible.

    Args:
        robot: The design model.
        compiled: ``None``: compiled when a C compiler works, else the NumPy
            :class:`OutputDynamics` with one warning; ``True``: compiled or raise; ``False``:
            NumPy.
        folder: Cache folder (default :func:`cache_dir`).

    Raises:
        KernelBuildError: ``compiled=True`` and the kernels cannot be built or loaded.
    """
    load = lambda: CompiledOutputDynamics.load(robot, folder)  # noqa: E731
    return choose_path(compiled, load, lambda: OutputDynamics(robot), "output dynamics")


def choose_path(compiled: bool | None, load_compiled, build_numpy, what: str):
    """The compiled object from ``load_compiled()``, or the NumPy one from ``build_numpy()``:
    ``compiled`` False → NumPy; True → compiled or :class:`KernelBuildError`; None → compiled,
    else NumPy with one warning naming ``what``."""
    if compiled is False:
        return build_numpy()
    try:
        return load_compiled()
    except KernelBuildError as err:
        if compiled:
            raise
        warnings.warn(f"{err}; using the NumPy {what}", RuntimeWarning, stacklevel=3)
        return build_numpy()
