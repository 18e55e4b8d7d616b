"""Properties of the HDF5 gait-library format: round trip, refusals, atomic writes, locking."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import h5py
import numpy as np
import pytest

import gaitlib
from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.library import (
    FORMAT_NAME,
    SCHEMA_VERSION,
    DomainRecord,
    GaitLibrary,
    GaitNotFound,
    GaitRecord,
    LibraryFileError,
    LibraryLockedError,
    ModelMismatchError,
    Phase,
    SchemaVersionError,
    Stance,
    default_gait_id,
    write_library,
)
from gaitlib.library import writer as writer_module
from gaitlib.library.synthetic import synthetic_gait, synthetic_model

REPO_ROOT = Path(gaitlib.__file__).resolve().parents[1]
POINTS = [(0.0, 0.5), (5.0, 0.5), (0.0, 1.0)]


@pytest.fixture
def model():
    return synthetic_model()


@pytest.fixture
def gaits(model):
    return [synthetic_gait(i, s, model=model, seed=k) for k, (i, s) in enumerate(POINTS)]


@pytest.fixture
def library_path(tmp_path, model, gaits):
    path = tmp_path / "lib.h5"
    write_library(path, model, gaits, provenance={"recipe_sha256": "ab" * 32, "nodes": 11})
    return path


def snapshot(path: Path) -> tuple[bytes, int]:
    """The file's bytes and modification time, to check that nothing touched it."""
    return path.read_bytes(), path.stat().st_mtime_ns


def edited_copy(path: Path, edit) -> Path:
    """A copy of the library at ``path`` modified in place with h5py by ``edit(h5)``."""
    copy = path.with_name("edited.h5")
    copy.write_bytes(path.read_bytes())
    with h5py.File(copy, "a") as h5:
        edit(h5)
    return copy


# Round trip ------------------------------------------------------------------------------------


def test_round_trip_reads_back_equal_records_with_exact_arrays(library_path, model, gaits):
    """Every record read back equals the one written, arrays bit for bit, dtype float64."""
    library = GaitLibrary.open(library_path)
    assert library.model == model
    assert library.gait_ids == tuple(sorted(g.gait_id for g in gaits))
    for gait in gaits:
        stored = library.gait(gait.gait_id)
        assert stored == gait
        for written, read in zip(gait.domains, stored.domains, strict=True):
            for name in ("t", "q", "v", "a", "tau", "wrench", "alpha"):
                assert getattr(read, name).dtype == np.float64
                assert np.array_equal(getattr(read, name), getattr(written, name))
            assert set(read.extras) == {"alip/theta_c", "alip/L", "alip/r_c"}
        assert stored.tables["foot_placement_table"].attrs["gains_units"] == "s"
        assert stored.verification["periodic"] is True
    assert dict(library.provenance) == {"recipe_sha256": "ab" * 32, "nodes": 11}
    assert library.schema_version == SCHEMA_VERSION
    assert library.gaitlib_version == gaitlib.__version__
    assert datetime.fromisoformat(library.created_utc).utcoffset().total_seconds() == 0
    assert library.path == library_path


def test_round_trip_keeps_optional_items_absent(tmp_path, model):
    """A model without armature and a gait without extras, settings or tables stay that way."""
    bare_model = dataclasses.replace(model, armature=None)
    gait = synthetic_gait(0.0, 0.5, model=bare_model)
    bare = dataclasses.replace(
        gait,
        domains=tuple(dataclasses.replace(d, extras={}) for d in gait.domains),
        settings={},
        tables={},
        verification={"verified": False, "max_dynamics_residual": float("nan")},
    )
    path = write_library(tmp_path / "bare.h5", bare_model, [bare])
    library = GaitLibrary.open(path)
    assert library.model.armature is None
    assert library.gait(bare.gait_id) == bare
    assert np.isnan(library.gait(bare.gait_id).verification["max_dynamics_residual"])


def test_edge_values_survive_the_round_trip(tmp_path, model, gaits):
    """Empty and non-ASCII strings, infinities, negative ints and a long recipe text survive."""
    gait = dataclasses.replace(
        gaits[0],
        settings={"label": "", "unit": "N·m", "offset": -3, "grid": np.arange(4)},
        verification={**gaits[0].verification, "margin_N": float("inf"), "nan_check": np.nan},
    )
    recipe = "incline = 8.0  # °\n" * 5000
    path = write_library(tmp_path / "edge.h5", model, [gait], provenance={"recipe": recipe})
    library = GaitLibrary.open(path)
    assert library.gait(gait.gait_id) == gait
    assert library.provenance["recipe"] == recipe


def test_file_layout_is_the_documented_one(library_path, model, gaits):
    """Plain h5py finds the documented groups, attributes, dtypes and shapes."""
    gait = gaits[0]
    with h5py.File(library_path, "r") as h5:
        assert h5.attrs["format"].decode() == FORMAT_NAME  # fixed-length UTF-8 strings
        assert h5.attrs["schema_version"].decode() == str(SCHEMA_VERSION)
        assert list(h5["model/joint_names"].asstr()[()]) == list(model.joint_names)
        assert h5["model/armature"].shape == (26,)
        g = h5[f"gaits/{gait.gait_id}"]
        assert g.attrs["phase"].decode() == "time"
        assert g.attrs["bezier_degree"] == 5 and g.attrs["bezier_degree"].dtype == np.int64
        assert bool(g.attrs["verified"]) is True
        assert g.attrs["solver_status"].decode() == "Solve_Succeeded"
        domain = g["domains/1"]
        assert domain.attrs["stance"].decode() == "left"
        shapes = {"t": (11,), "q": (11, 27), "v": (11, 26), "a": (11, 26), "tau": (11, 10)}
        shapes |= {"wrench": (11, 6), "alpha": (9, 6), "alip/L": (11,)}
        for name, shape in shapes.items():
            assert domain[name].shape == shape and domain[name].dtype == np.float64
        assert g["tables/foot_placement_table/gains"].shape == (2, 3)
        assert g["verification"].attrs["max_foot_slip_m"] == 1e-5
        assert h5["provenance"].attrs["nodes"] == 11


# Reader refusals -------------------------------------------------------------------------------


def first_gait(h5):
    return h5["gaits"][next(iter(h5["gaits"]))]


def _set_root_attr(name, value):
    return lambda h5: h5.attrs.__setitem__(name, value)


def _reshape_q(h5):
    domain = first_gait(h5)["domains/0"]
    q = domain["q"][()]
    del domain["q"]
    domain["q"] = q[:, :-1]


MALFORMED = {
    "wrong format": (_set_root_attr("format", "someone.else"), "/@format", "format"),
    "no format": (lambda h5: h5.attrs.__delitem__("format"), "/@format", "format"),
    "bad version": (_set_root_attr("schema_version", "one"), "/@schema_version", "MAJOR"),
    "no model": (lambda h5: h5.__delitem__("model"), "/model", "missing"),
    "no dataset": (
        lambda h5: first_gait(h5)["domains/0"].__delitem__("tau"),
        "/domains/0/tau",
        "missing required dataset",
    ),
    "wrong shape": (_reshape_q, "/domains/0/q", "(N, nq) = (11, 27)"),
    "no attribute": (
        lambda h5: first_gait(h5).attrs.__delitem__("incline_deg"),
        "@incline_deg",
        "missing required attribute",
    ),
    "bad phase": (
        lambda h5: first_gait(h5).attrs.__setitem__("phase", "sometimes"),
        "/gaits/",
        "'time' or 'state'",
    ),
}


@pytest.mark.parametrize("case", MALFORMED, ids=list(MALFORMED))
def test_reader_refuses_malformed_file_naming_file_and_item(library_path, case):
    """A missing or bad item raises LibraryFileError with the path and the item; no change."""
    edit, item, words = MALFORMED[case]
    path = edited_copy(library_path, edit)
    before = snapshot(path)
    with pytest.raises(LibraryFileError) as excinfo:
        GaitLibrary.open(path)
    assert excinfo.type is LibraryFileError
    assert excinfo.value.path == path and str(path) in str(excinfo.value)
    assert item in (excinfo.value.item or "") and words in str(excinfo.value)
    assert snapshot(path) == before


def test_reader_refuses_newer_major_version_saying_to_upgrade(library_path):
    """schema_version 3.0 raises SchemaVersionError with expected and found versions."""
    path = edited_copy(library_path, _set_root_attr("schema_version", "3.0"))
    before = snapshot(path)
    with pytest.raises(SchemaVersionError) as excinfo:
        GaitLibrary.open(path)
    error = excinfo.value
    assert (error.expected, error.found) == (str(SCHEMA_VERSION), "3.0")
    assert "upgrade gaitlib" in str(error) and str(path) in str(error)
    assert snapshot(path) == before


def test_reader_accepts_newer_minor_version_and_ignores_unknown_items(library_path, gaits):
    """schema_version 2.7 with items this gaitlib does not know reads as usual."""

    def newer_minor(h5):
        h5.attrs["schema_version"] = "2.7"
        h5.attrs["added_in_2_7"] = 3.0
        h5.create_group("added_group").create_dataset("x", data=np.zeros(3))
        h5[f"gaits/{gaits[0].gait_id}"].attrs["added_gait_attr"] = "new"

    library = GaitLibrary.open(edited_copy(library_path, newer_minor))
    assert library.schema_version == (2, 7)
    assert library.gait(gaits[0].gait_id) == gaits[0]


def test_reader_refuses_truncated_file_with_chained_cause(library_path):
    """A file cut in half raises LibraryFileError (not an h5py error), cause chained."""
    data = library_path.read_bytes()
    library_path.write_bytes(data[: len(data) // 2])
    before = snapshot(library_path)
    with pytest.raises(LibraryFileError) as excinfo:
        GaitLibrary.open(library_path)
    assert str(library_path) in str(excinfo.value)
    assert excinfo.value.__cause__ is not None
    assert snapshot(library_path) == before


@pytest.mark.parametrize("content", [b"", b"not hdf5 at all\n" * 100], ids=["empty", "text"])
def test_reader_refuses_non_hdf5_file(tmp_path, content):
    """An empty or text file raises LibraryFileError naming it, and stays unchanged."""
    path = tmp_path / "notes.h5"
    path.write_bytes(content)
    before = snapshot(path)
    with pytest.raises(LibraryFileError, match="not a readable HDF5 file") as excinfo:
        GaitLibrary.open(path)
    assert excinfo.value.path == path and str(path) in str(excinfo.value)
    assert snapshot(path) == before


def test_reader_refuses_missing_file_and_directory(tmp_path):
    """A missing path or a directory raises LibraryFileError naming it; nothing is created."""
    missing = tmp_path / "missing.h5"
    with pytest.raises(LibraryFileError, match="no such file") as excinfo:
        GaitLibrary.open(missing)
    assert excinfo.value.path == missing and not missing.exists()
    with pytest.raises(LibraryFileError, match="not a regular file"):
        GaitLibrary.open(tmp_path)


def test_any_single_corrupted_byte_is_detected_or_harmless(library_path):
    """Flipping one byte anywhere raises LibraryFileError or reads back identical records.

    Metadata checksums (HDF5 1.10 format), Fletcher-32 on every array and fixed-length strings
    leave no silent corruption and no crash of the HDF5 library.
    """
    reference = GaitLibrary.open(library_path)
    data = library_path.read_bytes()
    corrupt = library_path.with_name("corrupt.h5")
    rng = np.random.default_rng(0)
    detected = 0
    for position in rng.choice(len(data), size=100, replace=False):
        flipped = bytearray(data)
        flipped[position] ^= 0xFF
        corrupt.write_bytes(bytes(flipped))
        try:
            library = GaitLibrary.open(corrupt)
        except LibraryFileError:
            detected += 1
            continue
        assert library.model == reference.model and library.gaits == reference.gaits
    assert detected > 0


def test_successful_read_leaves_bytes_and_mtime_unchanged(library_path):
    """Reading opens the file read-only: its bytes and modification time do not change."""
    before = snapshot(library_path)
    GaitLibrary.open(library_path)
    assert snapshot(library_path) == before


# Atomic writes ---------------------------------------------------------------------------------


def _failing_after(monkeypatch, count, exception):
    original = writer_module._write_gait
    calls = []

    def write_gait(group, gait):
        calls.append(gait.gait_id)
        if len(calls) > count:
            raise exception
        original(group, gait)

    monkeypatch.setattr(writer_module, "_write_gait", write_gait)


@pytest.mark.parametrize("exception", [RuntimeError("boom"), KeyboardInterrupt()])
def test_exception_mid_write_leaves_previous_file_identical_and_no_temp(
    library_path, model, gaits, monkeypatch, exception
):
    """An error while writing the second gait keeps the old file byte-identical, no temp."""
    before = library_path.read_bytes()
    _failing_after(monkeypatch, 1, exception)
    with pytest.raises(type(exception)):
        write_library(library_path, model, gaits[:2], mode="update")
    assert library_path.read_bytes() == before
    assert sorted(p.name for p in library_path.parent.iterdir()) == ["lib.h5", "lib.h5.lock"]


def test_exception_during_first_write_leaves_no_file(tmp_path, model, gaits, monkeypatch):
    """A failed write of a new library leaves neither the library nor a temporary file."""
    _failing_after(monkeypatch, 0, RuntimeError("boom"))
    with pytest.raises(RuntimeError):
        write_library(tmp_path / "new.h5", model, gaits)
    assert [p.name for p in tmp_path.iterdir()] == ["new.h5.lock"]


def test_failed_replace_is_reported_as_library_file_error(library_path, model, gaits, monkeypatch):
    """An OSError at the final rename becomes LibraryFileError; old file and directory intact."""
    before = library_path.read_bytes()

    def refuse(src, dst):
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(writer_module.os, "replace", refuse)
    with pytest.raises(LibraryFileError, match="could not write") as excinfo:
        write_library(library_path, model, gaits[:1])
    assert isinstance(excinfo.value.__cause__, PermissionError)
    assert library_path.read_bytes() == before
    assert sorted(p.name for p in library_path.parent.iterdir()) == ["lib.h5", "lib.h5.lock"]


def test_write_into_missing_directory_is_refused(tmp_path, model, gaits):
    """Writing into a directory that does not exist raises LibraryFileError naming the file."""
    with pytest.raises(LibraryFileError, match="does not exist"):
        write_library(tmp_path / "nowhere" / "lib.h5", model, gaits)


# Update mode and locking -----------------------------------------------------------------------


def test_update_mode_keeps_other_gaits_and_replaces_same_ids(library_path, model, gaits):
    """Update keeps gaits not given, replaces those with the same id, keeps created_utc."""
    created = GaitLibrary.open(library_path).created_utc
    replacement = synthetic_gait(*POINTS[1], model=model, seed=99)
    added = synthetic_gait(5.0, 1.0, model=model, seed=7)
    write_library(library_path, model, [replacement, added], mode="update", provenance={"n": 1})
    library = GaitLibrary.open(library_path)
    assert len(library) == 4 and added.gait_id in library
    assert library.gait(gaits[0].gait_id) == gaits[0]
    assert library.gait(replacement.gait_id) == replacement != gaits[1]
    assert library.created_utc == created
    assert library.provenance["n"] == 1 and library.provenance["nodes"] == 11


def test_replace_mode_holds_exactly_the_given_gaits(library_path, model, gaits):
    """Replace (the default) drops the gaits that are not given."""
    write_library(library_path, model, gaits[:1])
    assert GaitLibrary.open(library_path).gait_ids == (gaits[0].gait_id,)


def test_update_refuses_gaits_for_another_model(library_path, model, gaits):
    """Mixing in gaits whose model urdf_sha256 differs raises ModelMismatchError; no change."""
    other = dataclasses.replace(model, urdf_sha256="f" * 64)
    before = snapshot(library_path)
    with pytest.raises(ModelMismatchError) as excinfo:
        write_library(library_path, other, [synthetic_gait(9.0, 0.5, model=other)], mode="update")
    assert excinfo.value.field == "urdf_sha256"
    assert snapshot(library_path) == before


def test_update_refuses_file_with_newer_minor_schema(library_path, model, gaits):
    """Rewriting a 2.9 file would drop what this gaitlib does not know: it is refused."""
    path = edited_copy(library_path, _set_root_attr("schema_version", "2.9"))
    with pytest.raises(SchemaVersionError, match="mode='replace'"):
        write_library(path, model, gaits[:1], mode="update")


def test_a_1x_file_reads_but_update_refuses_it_naming_refresh_alip(library_path, model, gaits):
    """1.x files are read (major 1 is kept); updating one would mix pivots, so it is refused."""
    path = edited_copy(library_path, _set_root_attr("schema_version", "1.1"))
    library = GaitLibrary.open(path)
    assert library.schema_version == (1, 1)
    assert library.gait(gaits[0].gait_id) == gaits[0]
    before = snapshot(path)
    with pytest.raises(SchemaVersionError, match="refresh-alip") as excinfo:
        write_library(path, model, gaits[:1], mode="update")
    assert (excinfo.value.expected, excinfo.value.found) == (str(SCHEMA_VERSION), "1.1")
    assert snapshot(path) == before


def test_second_concurrent_writer_refuses_with_library_locked_error(library_path, model, gaits):
    """While another process holds the lock, a writer raises LibraryLockedError, no change."""
    script = (
        "import sys\n"
        "from gaitlib.library.lock import library_lock\n"
        "with library_lock(sys.argv[1]):\n"
        "    print('locked', flush=True)\n"
        "    sys.stdin.readline()\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), *sys.path])}
    before = snapshot(library_path)
    holder = subprocess.Popen(
        [sys.executable, "-c", script, str(library_path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(LibraryLockedError) as excinfo:
            write_library(library_path, model, gaits[:1])
        assert excinfo.value.holder == f"pid {holder.pid}"
        assert excinfo.value.lock_path == library_path.with_name("lib.h5.lock")
        assert snapshot(library_path) == before
    finally:
        holder.communicate("\n", timeout=60)
    write_library(library_path, model, gaits[:1])  # the lock is free again
    assert len(GaitLibrary.open(library_path)) == 1


# Records and library API -----------------------------------------------------------------------


def test_domain_record_refuses_inconsistent_shapes_naming_the_field(gaits):
    """A velocity array one column short raises ConfigError naming DomainRecord.v.shape."""
    domain = gaits[0].domains[0]
    with pytest.raises(ConfigError) as excinfo:
        dataclasses.replace(domain, v=domain.v[:, :-1])
    assert excinfo.value.field == "DomainRecord.v.shape" and "(11, 26)" in str(excinfo.value)
    with pytest.raises(ConfigError, match="quaternion"):
        dataclasses.replace(domain, q=np.zeros_like(domain.q))


def test_gait_record_validates_ids_ranges_and_choices(gaits):
    """Unsafe ids, non-positive durations and unknown phases are refused with the field."""
    gait = gaits[0]
    bad = {
        "gait_id": "has/slash",
        "step_duration_s": 0.0,
        "phase": "sometimes",
        "incline_deg": 120.0,
        "bezier_degree": 4,
    }
    for name, value in bad.items():
        with pytest.raises(ConfigError) as excinfo:
            dataclasses.replace(gait, **{name: value})
        assert name in str(excinfo.value)
    assert dataclasses.replace(gait, phase="state").phase is Phase.STATE
    assert gait.domains[0].stance is Stance.RIGHT


def test_records_are_immutable(gaits):
    """Record fields cannot be reassigned and their arrays and mappings are read-only."""
    gait = gaits[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        gait.speed_mps = 2.0
    with pytest.raises(ValueError, match="read-only"):
        gait.domains[0].q[0, 0] = 1.0
    with pytest.raises(TypeError):
        gait.settings["solver"] = "other"


def test_write_refuses_gaits_that_do_not_fit_the_model_or_collide(tmp_path, model, gaits):
    """Wrong actuator count, repeated ids or repeated points are refused before writing."""
    small = dataclasses.replace(model, actuator_names=model.actuator_names[:-1])
    with pytest.raises(ConfigError, match="n_actuators"):
        write_library(tmp_path / "a.h5", small, gaits)
    with pytest.raises(ConfigError, match="distinct gait ids"):
        write_library(tmp_path / "b.h5", model, [gaits[0], gaits[0]])
    twin = dataclasses.replace(gaits[0], gait_id="twin")
    with pytest.raises(ConfigError, match="one gait per"):
        write_library(tmp_path / "c.h5", model, [gaits[0], twin])
    assert list(tmp_path.iterdir()) == []


def test_default_gait_id_is_readable_and_safe():
    """Default ids spell incline and speed with fixed precision and are valid gait ids."""
    assert default_gait_id(8.0, 0.5) == "incline_08.0deg_speed_0.50mps"
    assert default_gait_id(-2.5, 1.25) == "incline_-02.5deg_speed_1.25mps"
    assert default_gait_id(12.0, 0.0) == "incline_12.0deg_speed_0.00mps"


def test_library_lists_gaits_and_missing_gait_names_the_available_ones(library_path, gaits):
    """gait() of an unknown id raises GaitNotFound (a GaitlibError and KeyError) with the ids."""
    library = GaitLibrary.open(library_path)
    assert len(library) == 3 and gaits[1].gait_id in library and "nope" not in library
    with pytest.raises(GaitNotFound) as excinfo:
        library.gait("nope")
    assert isinstance(excinfo.value, GaitlibError | KeyError)
    assert all(g.gait_id in str(excinfo.value) for g in gaits)
    assert str(library_path) in str(excinfo.value)


def test_table_api_stores_and_retrieves_named_arrays(tmp_path, model, gaits):
    """with_table and with_extras add named arrays that survive a round trip."""
    gait = gaits[0].with_table("capture", {"x_m": np.linspace(0, 1, 4)}, {"frame": "world"})
    domain = gait.domains[0].with_extras({"alip/extra_gain": np.eye(2)})
    gait = dataclasses.replace(gait, domains=(domain, gait.domains[1]))
    assert isinstance(gait, GaitRecord) and isinstance(domain, DomainRecord)
    path = write_library(tmp_path / "t.h5", model, [gait])
    stored = GaitLibrary.open(path).gait(gait.gait_id)
    assert np.array_equal(stored.tables["capture"]["x_m"], np.linspace(0, 1, 4))
    assert stored.tables["capture"].attrs == {"frame": "world"}
    assert np.array_equal(stored.domains[0].extras["alip/extra_gain"], np.eye(2))
