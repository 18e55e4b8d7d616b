"""The command line refuses bad input before any work: exit 2, one line, nothing written.

Every sub-command is driven with bad inputs from an empty working directory; each case asserts
the exit code, that stderr is one ``gaitlib …: error:`` line (no traceback) and that the
directory is as it was. The shipped data are named as a user of the installed package names
them (``walking``, ``standing_flat``, ``paper``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import gaitlib
from gaitlib.cli import EXIT_BROKEN_PIPE, EXIT_USAGE, build_parser, main
from gaitlib.cli_parser import CONTROLLERS
from gaitlib.resources import Kind, resolve, shipped

GAIT = "incline_00.0deg_speed_0.50mps"
HUGE_RECIPE = """name = "huge"
[defaults]
step_duration_s = 0.4
[grid]
incline_deg = { start = 0.0, stop = 20.0, step = 1e-9 }
speed_mps = [0.5]
"""

# (id, argv); files named "a_file" and "huge.toml" exist in the working directory.
BAD_INPUTS = [
    ("list-kind", ["list", "gaits"]),
    ("cache-action", ["cache", "empty"]),
    ("generate-gait-id", ["generate", "--gait", "bad/id"]),
    ("generate-out-missing-folder", ["generate", "--out", "missing/x.h5"]),
    ("generate-out-unwritable", ["generate", "--out", "/proc/x.h5"]),
    ("generate-out-directory", ["generate", "--out", "."]),
    ("generate-out-under-a-file", ["generate", "--out", "a_file/x.h5"]),
    ("generate-speed", ["generate", "--speed", "nan"]),
    ("generate-spec", ["generate", "--incline", "90"]),
    ("generate-nodes", ["generate", "--nodes", "0"]),
    ("generate-warm-start", ["generate", "--warm-start", "no_such_library"]),
    ("build-recipe", ["build", "no_such_recipe"]),
    ("build-huge-grid", ["build", "huge.toml"]),
    ("build-scheduler-url", ["build", "paper", "--scheduler", "notaurl"]),
    ("build-scheduler-down", ["build", "paper", "--scheduler", "tcp://127.0.0.1:1"]),
    ("build-workers", ["build", "paper", "--workers", "0"]),
    ("build-out-directory", ["build", "paper", "--out", "."]),
    ("build-out-not-a-library", ["build", "paper", "--out", "a_file"]),
    ("inspect-library", ["inspect", "no_such_library"]),
    ("inspect-not-a-library", ["inspect", "a_file"]),
    ("validate-library", ["validate", "no_such_library"]),
    ("refresh-alip-library", ["refresh-alip", "no_such_library"]),
    ("refresh-alip-not-a-library", ["refresh-alip", "a_file"]),
    ("plot-gait", ["plot", "walking", "--gait", "nope"]),
    ("plot-out-dir-is-a-file", ["plot", "walking", "--out-dir", "a_file"]),
    ("plot-out-dir-unwritable", ["plot", "walking", "--out-dir", "/proc/plots"]),
    ("export-format", ["export", "walking", "--format", "xml"]),
    ("export-out-unwritable", ["export", "walking", "--out", "/proc/x.json"]),
    ("edit-gait", ["edit", "walking", "--gait", "nope", "--new-id", "x"]),
    ("edit-new-id", ["edit", "walking", "--gait", GAIT, "--new-id", "a/b"]),
    ("edit-outputs", ["edit", "walking", "--gait", GAIT, "--new-id", "x", "--outputs", "nose"]),
    ("edit-amount", ["edit", "walking", "--gait", GAIT, "--new-id", "x", "--amount", "2"]),
    ("simulate-scenario", ["simulate", "no_such_scenario"]),
    ("simulate-scenario-not-toml", ["simulate", "a_file"]),
    ("simulate-seed", ["simulate", "standing_flat", "--seed", "-1"]),
    ("simulate-out-dir-is-a-file", ["simulate", "standing_flat", "--out-dir", "a_file"]),
    ("simulate-controller", ["simulate", "standing_flat", "--controller", "running"]),
    ("simulate-library", ["simulate", "standing_flat", "--library", "no_such_library"]),
    (
        "simulate-standing-library",
        ["simulate", "standing_flat", "--controller", "standing", "--library", "walking"],
    ),
    ("simulate-mjcf", ["simulate", "standing_flat", "--mjcf", "no_such.xml"]),
    ("experiments-only", ["experiments", "--only", "bogus"]),
    ("experiments-library", ["experiments", "--library", "no_such_library"]),
    ("experiments-out-dir", ["experiments", "--out-dir", "a_file"]),
    ("experiments-mjcf-missing", ["experiments", "--mjcf", "no_such.xml"]),
    ("simulate-mjcf-not-mjcf", ["simulate", "standing_flat", "--mjcf", "a_file"]),
    ("experiments-mjcf-not-mjcf", ["experiments", "--mjcf", "a_file"]),
    ("experiments-scenarios-missing", ["experiments", "--scenarios", "no_such_folder"]),
    ("experiments-scenarios-lacking", ["experiments", "--scenarios", "."]),
    ("experiments-seeds-zero", ["experiments", "--seeds", "0"]),
    ("experiments-seeds-negative", ["experiments", "--seeds", "-3"]),
    ("experiments-seeds-not-integer", ["experiments", "--seeds", "2.5"]),
    ("experiments-seeds-too-many", ["experiments", "--seeds", "1001"]),
    ("experiments-perturbations-missing", ["experiments", "--seeds", "2", "--perturbations", "x"]),
    ("experiments-perturbations-bad", ["experiments", "--seeds", "2", "--perturbations", "a_file"]),
    ("experiments-workers", ["experiments", "--workers", "0"]),
    ("experiments-scheduler-down", ["experiments", "--scheduler", "tcp://127.0.0.1:1"]),
    (
        "experiments-workers-and-scheduler",
        ["experiments", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
    ),
    ("model-convert-out-dir", ["model", "convert", "--out-dir", "a_file"]),
    ("model-convert-into-package", ["model", "convert", "--out-dir", "PACKAGE/_models/x"]),
]


@pytest.fixture
def empty_cwd(tmp_path, monkeypatch) -> Path:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file").write_text("not a library, scenario or folder\n")
    (tmp_path / "huge.toml").write_text(HUGE_RECIPE)
    return tmp_path


def _tree(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_size for p in folder.rglob("*")}


def _package_tree() -> dict[str, int]:
    return _tree(Path(gaitlib.__file__).resolve().parent)


@pytest.mark.parametrize("argv", [a for _, a in BAD_INPUTS], ids=[i for i, _ in BAD_INPUTS])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(argv, empty_cwd, capsys):
    """Refused before any work: exit code 2, one error line, no traceback, no file created."""
    package = Path(gaitlib.__file__).resolve().parent
    argv = [a.replace("PACKAGE", str(package)) for a in argv]
    before, package_before = _tree(empty_cwd), _package_tree()
    with pytest.raises(SystemExit) as exit_info:  # argparse errors leave through SystemExit
        raise SystemExit(main(argv))
    err = capsys.readouterr().err
    assert exit_info.value.code == EXIT_USAGE, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gaitlib") and ": error: " in lines[0], err
    assert "Traceback" not in err
    assert _tree(empty_cwd) == before
    assert _package_tree() == package_before


def test_every_sub_command_is_driven_with_bad_input():
    """The table above covers each sub-command of the parser."""
    parser = build_parser()
    sub = parser._subparsers._group_actions[0]
    commands = set(sub.choices) - {"model"} | {"model convert"}
    covered = {" ".join(a[:2]) if a[0] == "model" else a[0] for _, a in BAD_INPUTS}
    assert commands <= covered, commands - covered


def test_every_sub_command_has_a_description_and_examples():
    """`gaitlib COMMAND --help` describes the command and shows at least one example."""
    parser = build_parser()
    sub = parser._subparsers._group_actions[0]
    for name, command in sub.choices.items():
        if name == "model":
            command = command._subparsers._group_actions[0].choices["convert"]
        assert command.description and "examples:" in (command.epilog or ""), name


def test_the_controller_choices_are_the_runners():
    """--controller lists exactly the controllers the simulation runner knows."""
    from gaitlib.sim.runner import CONTROLLERS as RUNNER_CONTROLLERS

    assert set(CONTROLLERS) == set(RUNNER_CONTROLLERS)


def test_shipped_names_resolve_to_existing_files():
    """Each kind ships files, and each name `gaitlib list` prints resolves to its file."""
    for kind in Kind:
        files = shipped(kind)
        assert files, kind
        for name, path in files.items():
            assert resolve(kind, name) == path and path.is_file()


def test_a_checkout_path_finds_the_shipped_file_outside_the_checkout(empty_cwd):
    """`recipes/scenarios/X.toml`, as the docs write it, works from any directory."""
    path = resolve(Kind.SCENARIOS, "recipes/scenarios/standing_flat.toml")
    assert path == shipped(Kind.SCENARIOS)["standing_flat"]


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(Path(gaitlib.__file__).resolve().parents[1]))
    return subprocess.run(
        [sys.executable, "-m", "gaitlib.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_a_closed_pipe_is_silent(empty_cwd):
    """`gaitlib inspect walking | head -1`: no traceback, the broken-pipe exit code."""
    env = dict(os.environ, PYTHONPATH=str(Path(gaitlib.__file__).resolve().parents[1]))
    with subprocess.Popen(
        [sys.executable, "-m", "gaitlib.cli", "inspect", "walking"],
        cwd=empty_cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as proc:
        proc.stdout.close()  # the reader goes away before the table is printed
        err = proc.stderr.read().decode()
        code = proc.wait(timeout=120)
    assert err == "" and code == EXIT_BROKEN_PIPE, err


def test_list_prints_the_shipped_scenarios_from_an_empty_folder(empty_cwd):
    """`gaitlib list scenarios` names standing_flat without a checkout in the working dir."""
    result = _run("list", "scenarios", cwd=empty_cwd)
    assert result.returncode == 0 and "standing_flat" in result.stdout.split(), result.stderr


def test_python_dash_m_gaitlib_is_the_same_command_line(empty_cwd):
    """`python -m gaitlib` runs the console script's main(): same output, same exit codes."""
    env = dict(os.environ, PYTHONPATH=str(Path(gaitlib.__file__).resolve().parents[1]))
    ok = subprocess.run(
        [sys.executable, "-m", "gaitlib", "list", "scenarios"],
        cwd=empty_cwd, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert ok.returncode == 0 and "standing_flat" in ok.stdout.split(), ok.stderr
    bad = subprocess.run(
        [sys.executable, "-m", "gaitlib", "list", "no-such-kind"],
        cwd=empty_cwd, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert bad.returncode == EXIT_USAGE and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
