"""The data gaitlib ships: scenarios, recipes and gait libraries, found by name or by path.

In an installed wheel they live inside the package (``gaitlib/_data/``, put there by the
``force-include`` table of ``pyproject.toml``) and are found with :mod:`importlib.resources`; in a
source checkout (editable install or ``PYTHONPATH``) they are the repository's own folders:

=============  ===============================  ======================
kind           checkout folder                  files
=============  ===============================  ======================
``scenarios``  ``recipes/scenarios/`` (and its  ``*.toml``, sub-folders
               sub-folders)                     give ``folder/name``
``recipes``    ``recipes/``                     ``*.toml``
``libraries``  ``library/``                     ``*.h5``
=============  ===============================  ======================

A *shipped name* is the file's path below its folder without the suffix
(``treadmill_flat_0.5mps``, ``paper/…``); a bare stem also finds a file in a sub-folder when
only one file has it, and a checkout path (``recipes/scenarios/x.toml``) finds the shipped file
when the working directory is not a checkout. :func:`resolve` takes a name or a path and
returns an existing file.
"""

from __future__ import annotations

import enum
import importlib.resources
from collections.abc import Sequence
from pathlib import Path

from gaitlib.errors import GaitlibError

__all__ = [
    "Kind",
    "ResourceNotFoundError",
    "data_dir",
    "resolve",
    "shipped",
]


class Kind(enum.Enum):
    """A kind of shipped file: its folder (relative to the checkout) and its suffix."""

    SCENARIOS = "scenarios"
    RECIPES = "recipes"
    LIBRARIES = "libraries"

    @property
    def folder(self) -> str:
        return _FOLDERS[self]

    @property
    def suffix(self) -> str:
        return ".h5" if self is Kind.LIBRARIES else ".toml"

    @property
    def noun(self) -> str:
        return {Kind.SCENARIOS: "scenario", Kind.RECIPES: "recipe", Kind.LIBRARIES: "library"}[self]


_FOLDERS = {
    Kind.SCENARIOS: "recipes/scenarios",
    Kind.RECIPES: "recipes",
    Kind.LIBRARIES: "library",
}
_PACKAGED = "_data"  # gaitlib/_data/<checkout folder> in a wheel


class ResourceNotFoundError(GaitlibError, FileNotFoundError):
    """Neither a file at that path nor a shipped name.

    Attributes:
        kind: What was looked for.
        name: The name or path given.
        available: The shipped names of that kind.
        ambiguous: Shipped names that share the stem given (more than one matched).
    """

    def __init__(
        self, kind: Kind, name: str, available: Sequence[str], ambiguous: Sequence[str] = ()
    ) -> None:
        self.kind = kind
        self.name = name
        self.available = tuple(available)
        self.ambiguous = tuple(ambiguous)
        if ambiguous:
            message = f"{kind.noun} {name!r} is ambiguous: it may be " + ", ".join(ambiguous)
        else:
            shown = ", ".join(self.available[:6]) if self.available else "none"
            if len(self.available) > 6:
                shown += f", … ({len(self.available)} in all)"
            message = (
                f"{kind.noun} {name!r}: no such file and no shipped {kind.noun} of that name "
                f"(shipped: {shown}; `gaitlib list {kind.value}`)"
            )
        super().__init__(message)


def data_dir(kind: Kind | str) -> Path:
    """The folder holding the shipped files of ``kind`` (inside the package, else the checkout).

    Raises:
        ResourceNotFoundError: neither exists (a broken install).
    """
    kind = Kind(kind)
    packaged = importlib.resources.files("gaitlib") / _PACKAGED / kind.folder
    # Wheels are installed as files, so the traversable is a real directory.
    candidates = [Path(str(packaged)), Path(__file__).resolve().parent.parent / kind.folder]
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    raise ResourceNotFoundError(kind, kind.folder, ())


def _files(kind: Kind) -> dict[str, Path]:
    folder = data_dir(kind)
    pattern = f"**/*{kind.suffix}" if kind is Kind.SCENARIOS else f"*{kind.suffix}"
    found = {}
    for path in sorted(folder.glob(pattern)):
        found[path.relative_to(folder).with_suffix("").as_posix()] = path
    return found


def shipped(kind: Kind | str) -> dict[str, Path]:
    """Shipped name → file, sorted by name."""
    return _files(Kind(kind))


def resolve(kind: Kind | str, name_or_path: Path | str) -> Path:
    """An existing file: ``name_or_path`` if it is a file, else the shipped file of that name.

    Args:
        kind: What to look for.
        name_or_path: A path (absolute or relative to the working directory) or a shipped name,
            with or without the suffix.

    Raises:
        ResourceNotFoundError: no such file and no (unique) shipped name; the error lists the
            shipped names.
    """
    kind = Kind(kind)
    given = Path(name_or_path)
    if given.is_file():
        return given
    files = _files(kind)
    text = str(name_or_path).replace("\\", "/")
    key = text[: -len(kind.suffix)] if text.endswith(kind.suffix) else text
    if key in files:
        return files[key]
    stem = Path(key).name
    matches = [name for name in files if Path(name).name == stem]
    # A bare stem, or a checkout path (recipes/scenarios/x.toml) used outside the checkout.
    if len(matches) == 1 and (key == stem or key.endswith(f"{kind.folder}/{matches[0]}")):
        return files[matches[0]]
    if len(matches) > 1 and key == stem:
        raise ResourceNotFoundError(kind, str(name_or_path), list(files), matches)
    raise ResourceNotFoundError(kind, str(name_or_path), list(files))
