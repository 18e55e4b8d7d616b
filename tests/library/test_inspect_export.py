"""Inspecting, validating, plotting, exporting and editing library files.

Most tests use a small synthetic library (random, physically meaningless gaits of Cassie's
sizes); those that need real physics use the shipped library ``library/paper.h5`` when
it is present.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gaitlib.bezier import evaluate
from gaitlib.errors import ConfigError
from gaitlib.library import GaitLibrary, GaitNotFound, LibraryFileError, write_library
from gaitlib.library.exports import ExportError, export_library
from gaitlib.library.inspect import inspect_library, validate_library
from gaitlib.library.manipulate import edit_gait
from gaitlib.library.plots import plot_library
from gaitlib.library.synthetic import synthetic_gait, synthetic_model

ROOT = Path(__file__).resolve().parents[2]
DEV_LIBRARY = ROOT / "library" / "paper.h5"
needs_dev_library = pytest.mark.skipif(
    not DEV_LIBRARY.is_file(), reason="the shipped library/paper.h5 is missing"
)

POINTS = [(0.0, 0.5), (5.0, 0.5), (5.0, 1.0)]


@pytest.fixture
def synthetic_library(tmp_path) -> Path:
    model = synthetic_model()
    gaits = [synthetic_gait(i, s, model=model, seed=k) for k, (i, s) in enumerate(POINTS)]
    return write_library(tmp_path / "synthetic.h5", model, gaits, provenance={"command": "t"})


def test_inspect_lists_every_gait_with_its_numbers(synthetic_library):
    """One row per gait with incline, speed, step time, verification, solver time, iterations."""
    text = inspect_library(synthetic_library)
    library = GaitLibrary.open(synthetic_library)
    for gait in library:
        row = next(line for line in text.splitlines() if line.startswith(gait.gait_id))
        fields = row.split()
        assert float(fields[1]) == gait.incline_deg and float(fields[2]) == gait.speed_mps
        assert float(fields[3]) == pytest.approx(gait.step_duration_s)
        assert math.isnan(float(fields[4]))  # synthetic actuators: no stance ankle known
        assert fields[5] == "yes" and int(fields[8]) == gait.solver.iterations
    assert "3 gaits" in text.splitlines()[0]


def test_a_corrupt_file_gives_the_library_error(tmp_path):
    """Inspect, validate, plot and export all refuse a damaged file with LibraryFileError."""
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
    for call in (
        inspect_library,
        validate_library,
        lambda p: plot_library(p, out_dir=tmp_path),
        lambda p: export_library(p, "json", tmp_path / "x.json"),
    ):
        with pytest.raises(LibraryFileError, match=r"bad\.h5"):
            call(bad)


def test_validate_refuses_gaits_of_another_model(synthetic_library):
    """Gaits made for another model cannot be re-verified against Cassie: not ok, said so."""
    ok, text = validate_library(synthetic_library)
    assert not ok and "model mismatch" in text


@needs_dev_library
def test_validate_reverifies_the_real_gaits_from_their_samples():
    """Every gait of the development library passes the independent verifier again."""
    ok, text = validate_library(DEV_LIBRARY)
    assert ok, text
    assert text.count("\nok ") == len(GaitLibrary.open(DEV_LIBRARY))


@needs_dev_library
def test_inspect_reports_the_stored_peak_ankle_torque():
    """The ankle column is the stored peak stance-ankle torque of each real gait."""
    library = GaitLibrary.open(DEV_LIBRARY)
    text = inspect_library(DEV_LIBRARY)
    for gait in library:
        row = next(line for line in text.splitlines() if line.startswith(gait.gait_id))
        stored = gait.settings["peak_stance_ankle_torque_Nm"]
        assert float(row.split()[4]) == pytest.approx(stored, abs=0.006)


def test_plots_write_one_png_per_figure(synthetic_library, tmp_path):
    """A gait gives joint, output, torque and force figures as PNG files."""
    paths = plot_library(synthetic_library, "incline_05.0deg_speed_0.50mps", tmp_path / "fig")
    names = sorted(p.name.split("_")[-1] for p in paths)
    assert names == ["grf.png", "joints.png", "outputs.png", "torques.png"]
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(GaitNotFound):
        plot_library(synthetic_library, "no_such_gait", tmp_path)


@needs_dev_library
def test_plots_of_a_real_gait_include_the_stance_ankle_torque(tmp_path):
    """With Cassie's actuators the stance-ankle figure is drawn too."""
    gait_id = GaitLibrary.open(DEV_LIBRARY).gait_ids[0]
    paths = plot_library(DEV_LIBRARY, gait_id, tmp_path)
    assert any(p.name.endswith("_ankle.png") for p in paths) and len(paths) == 5


def test_json_export_loads_back_with_the_coefficients(synthetic_library, tmp_path):
    """The JSON holds every gait's alpha, step time, phase definition and ALIP samples."""
    path = export_library(synthetic_library, "json", tmp_path / "lib.json")
    data = json.loads(path.read_text())
    library = GaitLibrary.open(synthetic_library)
    assert data["output_names"] == list(library.model.output_names)
    assert [g["id"] for g in data["gaits"]] == list(library.gait_ids)
    for exported, gait in zip(data["gaits"], library, strict=True):
        assert exported["step_duration_s"] == gait.step_duration_s
        assert exported["phase_definition"].startswith("s = (t - t_domain_start)")
        for d_exp, domain in zip(exported["domains"], gait.domains, strict=True):
            np.testing.assert_array_equal(np.array(d_exp["alpha"]), domain.alpha)
            np.testing.assert_array_equal(d_exp["alip"]["L"], domain.extras["alip/L"])


def test_mat_export_loads_back_with_scipy(synthetic_library, tmp_path):
    """The .mat file loads with scipy.io.loadmat; alpha is [gait, domain, output, coefficient]."""
    from scipy.io import loadmat

    path = export_library(synthetic_library, "mat", tmp_path / "lib.mat")
    mat = loadmat(path, squeeze_me=True, simplify_cells=True)
    library = GaitLibrary.open(synthetic_library)
    assert mat["alpha"].shape == (3, 2, 9, 6)
    for g, gait in enumerate(library):
        assert mat["gait_ids"][g] == gait.gait_id
        assert mat["step_duration_s"][g] == gait.step_duration_s
        np.testing.assert_array_equal(mat["alpha"][g, 1], gait.domains[1].alpha)
        n = mat["alip_n_samples"][g, 0]
        np.testing.assert_array_equal(
            mat["alip"]["r_c"][g, 0, :n], gait.domains[0].extras["alip/r_c"]
        )


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_c_header_compiles_and_holds_the_exact_coefficients(synthetic_library, tmp_path):
    """The header compiles (-Wall -Werror) and a C program reads back every alpha bit-exactly."""
    header = export_library(synthetic_library, "c-header", tmp_path / "gaits.h")
    subprocess.run(["cc", "-fsyntax-only", "-Wall", "-Werror", "-x", "c", str(header)], check=True)
    program = tmp_path / "dump.c"
    program.write_text(
        '#include <stdio.h>\n#include "gaits.h"\nint main(void) {\n'
        "  for (int g = 0; g < GAITLIB_N_GAITS; ++g)\n"
        "    for (int d = 0; d < GAITLIB_N_DOMAINS; ++d)\n"
        "      for (int i = 0; i < GAITLIB_N_OUTPUTS; ++i)\n"
        "        for (int k = 0; k < GAITLIB_N_COEFFICIENTS; ++k)\n"
        '          printf("%.17g\\n", gaitlib_alpha[g][d][i][k]);\n'
        '  printf("%s\\n", gaitlib_gait_ids[GAITLIB_N_GAITS - 1]);\n  return 0;\n}\n'
    )
    binary = tmp_path / "dump"
    subprocess.run(["cc", "-Wall", "-Werror", "-o", str(binary), str(program)], check=True)
    lines = subprocess.run([str(binary)], check=True, capture_output=True, text=True).stdout
    lines = lines.split()
    library = GaitLibrary.open(synthetic_library)
    expected = np.array([[d.alpha for d in g.domains] for g in library]).ravel()
    np.testing.assert_array_equal(np.array(lines[:-1], dtype=float), expected)
    assert lines[-1] == library.gait_ids[-1]


def test_array_exports_refuse_gaits_of_different_degree(tmp_path):
    """A library mixing Bézier degrees cannot fill one array: ExportError says use json."""
    model = synthetic_model()
    gaits = [synthetic_gait(0, 0.5, model=model), synthetic_gait(5, 0.5, model=model, degree=4)]
    path = write_library(tmp_path / "mixed.h5", model, gaits)
    with pytest.raises(ExportError, match="json"):
        export_library(path, "c-header", tmp_path / "x.h")
    assert export_library(path, "json", tmp_path / "x.json").is_file()
    with pytest.raises(ExportError, match="unknown export format"):
        export_library(path, "yaml")


def test_edit_gait_keeps_endpoints_and_writes_an_unverified_new_id(synthetic_library, tmp_path):
    """hold_start on row 5 (swing_foot_x): endpoints kept, interior moved, others untouched."""
    model = synthetic_model(n_outputs=9)
    model_names = list(model.output_names)
    out = tmp_path / "edited.h5"
    edit_gait(synthetic_library, "incline_00.0deg_speed_0.50mps", "stair_step",
              outputs=["output_5"], amount=0.8, out=out)  # fmt: skip
    source = GaitLibrary.open(synthetic_library).gait("incline_00.0deg_speed_0.50mps")
    edited = GaitLibrary.open(out).gait("stair_step")
    row = model_names.index("output_5")
    for before, after in zip(source.domains, edited.domains, strict=True):
        assert after.alpha[row, 0] == before.alpha[row, 0]
        assert after.alpha[row, -1] == before.alpha[row, -1]
        assert not np.allclose(after.alpha[row, 1:-1], before.alpha[row, 1:-1])
        others = [r for r in range(9) if r != row]
        np.testing.assert_array_equal(after.alpha[others], before.alpha[others])
        s = np.array([0.0, 1.0])
        np.testing.assert_allclose(evaluate(after.alpha, s), evaluate(before.alpha, s))
    assert edited.verified is False and math.isnan(edited.verification["max_dynamics_residual"])
    assert edited.settings["edit.source_gait_id"] == source.gait_id
    assert not edited.settings["edit.reoptimized"]
    assert edited.point == source.point
    with pytest.raises(ConfigError, match="another file"):
        edit_gait(synthetic_library, source.gait_id, "again", out=synthetic_library)


@needs_dev_library
def test_edit_of_a_real_gait_defaults_to_the_swing_foot_x_row(tmp_path):
    """Without outputs, edit_gait holds swing_foot_x back: its curve never gets further ahead."""
    library = GaitLibrary.open(DEV_LIBRARY)
    gait = next(g for g in library if g.speed_mps > 0)
    out = edit_gait(DEV_LIBRARY, gait.gait_id, "held", amount=1.0, out=tmp_path / "held.h5")
    edited = GaitLibrary.open(out).gait("held")
    row = library.model.output_names.index("swing_foot_x")
    s = np.linspace(0, 1, 41)
    for before, after in zip(gait.domains, edited.domains, strict=True):
        b, a = evaluate(before.alpha[row], s), evaluate(after.alpha[row], s)
        assert a[0] == pytest.approx(b[0]) and a[-1] == pytest.approx(b[-1])
        assert np.all(np.abs(a - a[0]) <= np.abs(b - b[0]) + 1e-12)
