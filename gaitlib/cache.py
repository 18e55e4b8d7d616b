"""The user cache: where gaitlib keeps what it can rebuild but should not rebuild every run.

The folder is ``$GAITLIB_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/gaitlib``, else
``~/.cache/gaitlib`` (the platformdirs convention on Linux). Each kind of entry has its own
sub-folder; entries are named by a hash of everything they depend on, written atomically
(a temporary file renamed into place) so that a concurrent process never reads half a file,
and a reader that cannot use an entry rebuilds it. Deleting the folder is always safe.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

__all__ = ["cache_dir", "digest", "write_atomic"]


def cache_dir(kind: str) -> Path:
    """The cache folder for entries of ``kind`` (created)."""
    root = os.environ.get("GAITLIB_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "gaitlib"
    folder = base / kind
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def digest(*parts: bytes | str) -> str:
    """A hex SHA-256 of ``parts`` (strings UTF-8 encoded), each length-prefixed."""
    h = hashlib.sha256()
    for part in parts:
        data = part.encode() if isinstance(part, str) else bytes(part)
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def write_atomic(path: Path, write) -> None:
    """Write ``path`` by calling ``write(file)`` on a temporary file renamed into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
