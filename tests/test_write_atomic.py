"""gaitlib.cache.write_atomic: all or nothing, with the permissions of an ordinary file."""

import os

import pytest

from gaitlib.cache import write_atomic


def test_the_file_gets_the_permissions_of_an_ordinary_open(tmp_path):
    """Not mkstemp's 0o600: results and records are read by other users and tools."""
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    atomic = tmp_path / "atomic.txt"
    write_atomic(atomic, lambda f: f.write(b"x"))
    assert atomic.read_bytes() == b"x"
    assert oct(atomic.stat().st_mode & 0o777) == oct(plain.stat().st_mode & 0o777)


def test_a_failed_write_leaves_neither_the_file_nor_a_temporary(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")

    def fail(f):
        f.write(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(target, fail)
    assert target.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["out.json"]
