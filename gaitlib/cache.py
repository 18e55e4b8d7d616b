"""The user cache: where gaitlib keeps what it can rebuild but should not rebuild every run.

The folder is ``$GAITLIB_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/gaitlib``, else
``~/.cache/gaitlib`` (the platformdirs convention on Linux). Each kind of entry has its own
sub-folder; entries are named by a hash of everything they depend on, written atomically
(a temporary file renamed into place) so that a concurrent process never reads half a file,
and a reader that cannot use an entry rebuilds it. Deleting the folder is always safe.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["cache_dir", "cache_root", "clear", "digest", "entries", "write_atomic"]


def cache_root() -> Path:
    """The cache folder (not created): ``$GAITLIB_CACHE_DIR``, else ``$XDG_CACHE_HOME/gaitlib``,
    else ``~/.cache/gaitlib``."""
    root = os.environ.get("GAITLIB_CACHE_DIR")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "gaitlib"


def cache_dir(kind: str) -> Path:
    """The cache folder for entries of ``kind`` (created)."""
    folder = cache_root() / kind
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def entries() -> dict[str, tuple[int, int]]:
    """Per kind of entry: (files, bytes) under :func:`cache_root` (empty if there is none)."""
    root = cache_root()
    if not root.is_dir():
        return {}
    out = {}
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        files = [f for f in folder.rglob("*") if f.is_file()]
        out[folder.name] = (len(files), sum(f.stat().st_size for f in files))
    return out


def clear() -> int:
    """Delete every entry (the whole cache folder); returns the bytes freed."""
    root = cache_root()
    if not root.is_dir():
        return 0
    freed = sum(f.stat().st_size for f in root.rglob("*") if f.is_file())
    shutil.rmtree(root)
    return freed


def digest(*parts: bytes | str) -> str:
    """A hex SHA-256 of ``parts`` (strings UTF-8 encoded), each length-prefixed."""
    h = hashlib.sha256()
    for part in parts:
        data = part.encode() if isinstance(part, str) else bytes(part)
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def write_atomic(path: Path, write) -> None:
    """Write ``path`` by calling ``write(file)`` on a temporary file renamed into place.

    The file gets the permissions an ordinary ``open(path, "w")`` would give (``0o666`` less the
    umask), not ``mkstemp``'s private ``0o600``: results are meant to be read by others.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, _file_mode())
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@functools.cache
def _file_mode() -> int:
    """``0o666`` less the process's umask (read once: setting it back is not thread-safe)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask
