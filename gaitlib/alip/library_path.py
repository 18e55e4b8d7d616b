"""Finding the gait-library file the notebooks, figures and tests compare against."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from gaitlib.errors import GaitlibError

LIBRARY_CANDIDATES: tuple[str, ...] = ("library/paper.h5",)
"""Library files the notebooks and tests use, in order of preference (relative to the repo)."""


class LibraryNotFoundError(GaitlibError, FileNotFoundError):
    """None of the candidate gait-library files exists.

    Attributes:
        tried: The paths that were looked for.
    """

    def __init__(self, tried: Sequence[Path]) -> None:
        self.tried = tuple(tried)
        names = ", ".join(str(p) for p in self.tried)
        super().__init__(
            f"no gait library found (looked for {names}): generate one with `gaitlib generate` "
            "or pass the path explicitly"
        )


def find_library(
    preferred: Path | str | None = None,
    *,
    root: Path | str | None = None,
    candidates: Sequence[str] = LIBRARY_CANDIDATES,
) -> Path:
    """The gait-library file to use: ``preferred`` if it exists, else the first candidate.

    Args:
        preferred: A path to try first (relative to the working directory), e.g. the
            notebooks' ``LIBRARY`` variable.
        root: Directory the candidates are relative to (default: the repository that holds
            this package, two levels above ``gaitlib/alip``).
        candidates: Relative paths in order of preference (default ``library/paper.h5``, the
            shipped library).

    Raises:
        LibraryNotFoundError: None of them exists.
    """
    base = Path(root) if root is not None else Path(__file__).resolve().parents[2]
    tried = [] if preferred is None else [Path(preferred)]
    tried += [base / name for name in candidates]
    for path in tried:
        if path.is_file():
            return path
    raise LibraryNotFoundError(tried)
