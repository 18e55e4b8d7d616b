"""gaitlib cache info | clear: what the user cache holds, and clearing it."""

from __future__ import annotations

import pytest

from gaitlib.cli import EXIT_OK, main


def test_cache_info_lists_each_kind_and_clear_removes_everything(tmp_path, monkeypatch, capsys):
    root = tmp_path / "cache"
    monkeypatch.setenv("GAITLIB_CACHE_DIR", str(root))
    assert main(["cache", "info"]) == EXIT_OK
    assert "(empty)" in capsys.readouterr().out
    (root / "kernels").mkdir(parents=True)
    (root / "kernels" / "k.so").write_bytes(b"x" * 2000)
    (root / "placement_tables").mkdir()
    for k in range(3):
        (root / "placement_tables" / f"{k}.npz").write_bytes(b"y" * 10)
    assert main(["cache", "info"]) == EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    assert any(line.split()[:2] == ["kernels", "1"] for line in lines)
    assert any(line.split()[:2] == ["placement_tables", "3"] for line in lines)
    assert main(["cache", "clear"]) == EXIT_OK
    assert not root.exists()
    assert "cleared" in capsys.readouterr().out


def test_cache_refuses_an_unknown_action(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["cache", "empty"])
    assert exc.value.code == 2
