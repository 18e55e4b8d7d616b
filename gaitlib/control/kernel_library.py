"""Shared libraries of CasADi functions: generated C, the system compiler, a checked cache.

What :mod:`gaitlib.control.compiled` (the output dynamics) and
:mod:`gaitlib.control.compiled_tick` (the tick's arithmetic) share: finding the C compiler
(``$CC``, else ``cc``), compiling a set of CasADi functions into one library and writing it to
the cache with its manifest (temp file + rename, the manifest last, so a concurrent process
sees a whole entry or none), loading an entry only if its digest matches, and calling a
generated C function through :mod:`ctypes` with preallocated buffers (:class:`Kernel`).
Measurements behind the choices: ``docs/decisions/0101-compiled-tick.md``.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.metadata
import importlib.util
import json
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from gaitlib.cache import cache_root
from gaitlib.errors import GaitlibError

__all__ = [
    "Kernel",
    "KernelBuildError",
    "cache_dir",
    "cached_library",
    "casadi_version",
    "compile_functions",
    "digest",
    "find_compiler",
    "start_build",
]

_P = ctypes.POINTER(ctypes.c_double)


class KernelBuildError(GaitlibError):
    """The compiled kernels cannot be built or loaded.

    Attributes:
        reason: What failed, and how to fix it.
        compiler: The compiler command tried (``None`` if none was found).
        path: The file concerned, if any.
    """

    def __init__(self, reason: str, compiler: str | None = None, path: Path | None = None):
        self.reason, self.compiler, self.path = reason, compiler, path
        super().__init__(f"compiled kernels unavailable: {reason}")


def cache_dir() -> Path:
    """The kernels' folder of the user cache (:func:`gaitlib.cache.cache_root`, not created)."""
    return cache_root() / "kernels"


def find_compiler() -> str | None:
    """Path of the C compiler (``$CC``, else ``cc``), or ``None`` if there is none."""
    return shutil.which(os.environ.get("CC") or "cc")


def casadi_version() -> str:
    try:
        return importlib.metadata.version("casadi")
    except importlib.metadata.PackageNotFoundError:
        return "absent"  # a cold build then fails with a KernelBuildError


def library_key(sources: tuple[str, ...], parts: dict, opt_level: str) -> str:
    """The cache key of a kernel library: ``parts`` (what its functions are built from) with
    the hashes of its ``sources`` (module names, read without importing them), CasADi's
    version, the machine and the compiler flags (24 hex digits)."""
    key = {
        **parts,
        "sources": [
            hashlib.sha256(Path(importlib.util.find_spec(m).origin).read_bytes()).hexdigest()
            for m in sources
        ],
        "casadi": casadi_version(),
        "machine": platform.machine(),
        "flags": [*opt_level.split(), "-shared", "-fPIC"],
    }
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:24]


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cached_library(folder: Path, stem: str) -> tuple[Path, dict] | None:
    """The cached library ``stem`` and its manifest if the manifest and digest agree."""
    manifest = folder / f"{stem}.json"
    try:
        entry = json.loads(manifest.read_text())
        library = folder / entry["library"]
        if digest(library) == entry["sha256"]:
            return library, entry
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


def start_build(folder: Path, key: str) -> tuple[str, Path]:
    """``(compiler, work folder)`` for a build into ``folder``: the compiler found, CasADi
    importable, a temporary folder made in ``folder``.

    Raises:
        KernelBuildError: no compiler, no CasADi or the folder cannot be written.
    """
    compiler = find_compiler()
    if compiler is None:
        raise KernelBuildError(
            f"no C compiler ({os.environ.get('CC') or 'cc'!r} not found); install one "
            "(e.g. apt-get install gcc) or set CC",
            compiler=os.environ.get("CC") or "cc",
        )
    try:
        import casadi  # noqa: F401
    except ImportError as err:
        raise KernelBuildError(f"CasADi is not importable ({err})", compiler) from err
    try:
        folder.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=f"build-{key}-", dir=folder))
    except OSError as err:
        raise KernelBuildError(
            f"cannot write the cache folder ({err}); set GAITLIB_CACHE_DIR", compiler, folder
        ) from err
    return compiler, work


def compile_functions(
    functions, compiler: str, folder: Path, work: Path, stem: str, entry: dict, opt_level: str
) -> tuple[Path, dict]:
    """C code of the CasADi ``functions``, compiled (one object file each, in parallel) and
    linked into ``folder/<stem>-<digest>.so`` with the manifest ``folder/<stem>.json``
    (``entry`` plus the library's name and sha256), both by temp file + rename; ``work``
    (a temporary folder in ``folder``) is removed."""
    import casadi as ca

    try:
        jobs = []
        for function in functions:  # one file each, compiled in parallel
            name = function.name()
            generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            generator.add(function)
            generator.generate(f"{work}/")
            command = [compiler, *opt_level.split(), "-fPIC", "-c", f"{name}.c", "-o", f"{name}.o"]
            jobs.append(subprocess.Popen(command, cwd=work, stderr=subprocess.PIPE, text=True))
        objects = [f"{f.name()}.o" for f in functions]
        errors = [job.communicate()[1] for job in jobs]
        for job, err in zip(jobs, errors, strict=True):
            if job.returncode != 0:
                raise KernelBuildError(f"{' '.join(job.args)} failed: {err[-2000:]}", compiler)
        link = [compiler, "-shared", "-o", "kernels.so", *objects, "-lm"]
        done = subprocess.run(link, cwd=work, stderr=subprocess.PIPE, text=True, check=False)
        if done.returncode != 0:
            raise KernelBuildError(f"{' '.join(link)} failed: {done.stderr[-2000:]}", compiler)
        sha256 = digest(work / "kernels.so")
        library = folder / f"{stem}-{sha256[:16]}.so"
        os.replace(work / "kernels.so", library)
        manifest = work / "manifest.json"
        entry = {"library": library.name, "sha256": sha256, **entry}
        manifest.write_text(json.dumps(entry))
        os.replace(manifest, folder / f"{stem}.json")  # the entry exists from here on
    except OSError as err:
        raise KernelBuildError(f"{err}", compiler, folder) from err
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return library, json.loads(json.dumps(entry))


class Kernel:
    """One generated C function called through ctypes with preallocated buffers.

    Args:
        library: The loaded shared library.
        name: The function's name.
        inputs: Sizes of its inputs; outputs: sizes of its outputs (doubles).
    """

    def __init__(self, library: ctypes.PyDLL, name: str, inputs: list[int], outputs: list[int]):
        function, work = getattr(library, name), getattr(library, f"{name}_work")
        sizes = [ctypes.c_longlong() for _ in range(4)]
        work(*(ctypes.byref(s) for s in sizes))
        n_arg, n_res, n_iw, n_w = (int(s.value) for s in sizes)
        if n_arg < len(inputs) or n_res < len(outputs):
            raise KernelBuildError(f"{name} in the library does not have the expected signature")
        self.inputs = [np.zeros(n) for n in inputs]
        self.offsets = np.concatenate([[0], np.cumsum(outputs)]).astype(int)
        self.output = np.zeros(int(self.offsets[-1]))
        self._iw = np.zeros(max(n_iw, 1), dtype=np.int64)
        self._w = np.zeros(max(n_w, 1))
        args = [x.ctypes.data_as(_P) for x in self.inputs] + [None] * (n_arg - len(inputs))
        base = self.output.ctypes.data
        res = [ctypes.cast(base + 8 * int(o), _P) for o in self.offsets[:-1]]
        res += [None] * (n_res - len(res))
        self._args, self._res = (_P * n_arg)(*args), (_P * n_res)(*res)
        function.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        function.restype = ctypes.c_int
        self._call = function
        self._pointers = (
            ctypes.addressof(self._args),
            ctypes.addressof(self._res),
            self._iw.ctypes.data,
            self._w.ctypes.data,
            0,
        )

    def __call__(self) -> np.ndarray:
        """Runs on the current :attr:`inputs`; returns a copy of the flat outputs."""
        if self._call(*self._pointers) != 0:
            raise KernelBuildError("a compiled kernel reported an error")
        return self.output.copy()
