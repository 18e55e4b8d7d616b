"""The write lock of a library file: an exclusive ``flock`` on the sidecar ``FILE.lock``.

Only writers lock. Readers never need to, because writers replace the file atomically: a reader
sees either the previous complete file or the new complete file. The sidecar file is left in
place after use (deleting it would let two writers lock two different inodes); it is empty apart
from the pid of the last holder. The operating system releases the lock when the holding
process exits, so a crash never leaves a stale lock behind.

Locking relies on POSIX ``fcntl.flock`` (Linux, macOS). The lock is not re-entrant: holding
:func:`library_lock` and calling :func:`~gaitlib.library.writer.write_library` on the same file
from inside it raises :class:`~gaitlib.library.errors.LibraryLockedError`.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from gaitlib.library.errors import LibraryFileError, LibraryLockedError

LOCK_SUFFIX = ".lock"


def lock_path_for(path: Path | str) -> Path:
    """Returns the sidecar lock file of the library at ``path`` (``lib.h5`` → ``lib.h5.lock``)."""
    path = Path(path)
    return path.with_name(path.name + LOCK_SUFFIX)


@contextmanager
def library_lock(path: Path | str) -> Iterator[Path]:
    """Holds the exclusive write lock of the library at ``path``; never waits.

    Args:
        path: The library file (it need not exist yet; its directory must).

    Yields:
        The sidecar lock file.

    Raises:
        LibraryLockedError: Another writer (process or open lock) holds the lock.
        LibraryFileError: The lock file cannot be created, e.g. the directory is missing or
            read-only.
    """
    path = Path(path)
    lock_path = lock_path_for(path)
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as err:
        raise LibraryFileError(path, f"cannot create the lock file {lock_path}: {err}") from err
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as err:
            raise LibraryLockedError(path, lock_path, _holder(fd)) from err
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()}\n".encode())
            yield lock_path
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _holder(fd: int) -> str | None:
    """Returns what the current holder wrote in the lock file, if it can be read."""
    try:
        text = os.pread(fd, 64, 0).decode("ascii", errors="replace").strip()
    except OSError:
        return None
    return text or None
