"""Checks of the command line's inputs, all made before any work starts.

Each check raises :class:`RefusedInputError` with one line saying what is wrong and what would be
accepted; :func:`gaitlib.cli.main` prints it and exits with code 2. Nothing here creates a file
or a folder: writability is probed with an anonymous temporary file that leaves no trace.
"""

from __future__ import annotations

import math
import os
import socket
import tempfile
import tomllib
from pathlib import Path
from urllib.parse import urlsplit

import gaitlib
from gaitlib.errors import GaitlibError

MAX_RECIPE_GAITS = 10_000  # docs/decisions/0200-cli-input-limits.md
"""Largest recipe grid accepted: 10⁴ gaits are weeks of solves; more is a typo in ``step``."""

SCHEDULER_CONNECT_TIMEOUT_S = 3.0  # docs/decisions/0200-cli-input-limits.md
"""How long ``build --scheduler`` waits for the scheduler's port before refusing [s]."""

MAX_SEEDS = 1000  # docs/decisions/0200-cli-input-limits.md
"""Most runs per row ``experiments --seeds`` accepts: 1000 seeds of the 42 rows are ~4 core-years
at real time; more is a typo."""

_PACKAGE_DIR = Path(gaitlib.__file__).resolve().parent


class RefusedInputError(GaitlibError):
    """An input refused before any work was done (exit code 2)."""


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists():
        path = path.parent
    return path


def _writable_dir(folder: Path) -> bool:
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _check_place(path: Path, what: str) -> None:
    """``path`` (file or folder, maybe missing) can be created by us and is not in the package."""
    resolved = path.resolve()
    if resolved == _PACKAGE_DIR or _PACKAGE_DIR in resolved.parents:
        raise RefusedInputError(
            f"{what} {path} is inside the installed gaitlib package; write somewhere else"
        )
    base = _nearest_existing(path)
    if not base.is_dir():
        raise RefusedInputError(f"{what} {path}: {base} is a file, not a folder")
    if not _writable_dir(base):
        raise RefusedInputError(f"{what} {path}: cannot write in {base}")


def output_file(path: Path | str, what: str, *, parent_must_exist: bool = True) -> Path:
    """An output file: not a folder, its folder exists (or may be created) and is writable."""
    path = Path(path)
    if path.is_dir():
        raise RefusedInputError(f"{what} {path} is a folder; give a file name")
    if parent_must_exist and not path.absolute().parent.is_dir():
        raise RefusedInputError(f"{what} {path}: folder {path.absolute().parent} does not exist")
    _check_place(path, what)
    return path


def output_dir(path: Path | str, what: str) -> Path:
    """An output folder: a folder or missing (created later), in a writable place."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise RefusedInputError(f"{what} {path} is an existing file, not a folder")
    _check_place(path, what)
    return path


def input_file(path: Path | str, what: str) -> Path:
    """An existing, readable file."""
    path = Path(path)
    if not path.is_file():
        raise RefusedInputError(f"{what} {path} does not exist or is not a file")
    if not os.access(path, os.R_OK):
        raise RefusedInputError(f"{what} {path} is not readable")
    return path


def gait_id(text: str, flag: str) -> str:
    """A gait id as the library format allows it (letters, digits, ``_ . -``)."""
    from gaitlib.library.schema import NAME_PATTERN

    if not NAME_PATTERN.fullmatch(text):
        raise RefusedInputError(
            f"{flag} {text!r} is not a gait id: use letters, digits, '_', '.' and '-' only"
        )
    return text


def scheduler_address(text: str) -> str:
    """A Dask scheduler address ``tcp://host:port`` whose port accepts a connection."""
    parts = urlsplit(text)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None:
        raise RefusedInputError(
            f"--scheduler {text!r} is not a scheduler address; expected tcp://HOST:PORT"
        )
    try:
        with socket.create_connection((parts.hostname, port), SCHEDULER_CONNECT_TIMEOUT_S):
            pass
    except OSError as err:
        raise RefusedInputError(
            f"--scheduler {text}: no scheduler answers ({err.strerror or err}); start one with "
            "`dask scheduler` or use --workers"
        ) from None
    return text


def _axis_count(value: object) -> int:
    if isinstance(value, list):
        return len(value)
    if isinstance(value, dict):
        try:
            start, stop, step = (float(value[k]) for k in ("start", "stop", "step"))
        except (KeyError, TypeError, ValueError):
            return 1  # the recipe parser reports the malformed axis
        if step > 0 and stop >= start and math.isfinite((stop - start) / step):
            return math.floor((stop - start) / step + 1e-9) + 1
    return 1


def recipe_size(path: Path) -> None:
    """Refuse a recipe whose grid holds more than :data:`MAX_RECIPE_GAITS` gaits.

    Counted from the TOML before the recipe is parsed (parsing expands the grid).
    """
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return  # the recipe parser reports it, with the line
    grid = table.get("grid")
    if not isinstance(grid, dict):
        return
    count = _axis_count(grid.get("incline_deg")) * _axis_count(grid.get("speed_mps"))
    if count > MAX_RECIPE_GAITS:
        raise RefusedInputError(
            f"recipe {path}: the grid holds {count:.3g} gaits, more than {MAX_RECIPE_GAITS}; "
            "check the grid's step"
        )


def seeds_count(seeds: int) -> int:
    """``--seeds``: at most :data:`MAX_SEEDS` (argparse has checked ``>= 1``)."""
    if seeds > MAX_SEEDS:
        raise RefusedInputError(f"--seeds {seeds} is more than {MAX_SEEDS} runs per row")
    return seeds


def perturbation_ranges(path: str | None) -> Path:
    """``--perturbations``: a ranges file that loads (default: the shipped one)."""
    from gaitlib.sim.experiments import default_perturbations
    from gaitlib.sim.perturbation import load_perturbation_ranges

    chosen = input_file(path, "--perturbations") if path else default_perturbations()
    try:
        load_perturbation_ranges(chosen)
    except GaitlibError as err:
        raise RefusedInputError(f"--perturbations: {err}") from None
    return chosen
