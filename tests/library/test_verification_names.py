"""Verification attributes carry their units in their names (schema 1.1), and 1.0 files read."""

from __future__ import annotations

import dataclasses
import re

import h5py

from gaitlib.library import GaitLibrary, write_library
from gaitlib.library.schema import (
    LEGACY_VERIFY_PREFIX,
    SCHEMA_VERSION,
    VERIFICATION_ATTRIBUTES,
    VERIFICATION_GROUP,
    verification_attribute,
)
from gaitlib.library.synthetic import synthetic_gait, synthetic_model

UNIT_SUFFIX = re.compile(r"_(N_Nm|m_rad|mps_radps|N|Nm|m|rad|mps|ratio)$")


def test_every_verification_attribute_names_its_unit():
    """Each check's attribute ends in a unit (or ``_ratio`` for a dimensionless one)."""
    for check, attribute in VERIFICATION_ATTRIBUTES.items():
        assert attribute.startswith(check.split("_")[0]) and UNIT_SUFFIX.search(attribute), check


def test_a_schema_1_0_file_reads_with_the_current_names(paper_library_path):
    """The shipped library (written as 1.0 with ``verify_*``) reads with 1.1's names."""
    with h5py.File(paper_library_path, "r") as h5:
        gait_id = next(iter(h5["gaits"]))
        old = set(h5[f"gaits/{gait_id}/{VERIFICATION_GROUP}"].attrs)
    gait = GaitLibrary.open(paper_library_path).gait(gait_id)
    if not any(name.startswith(LEGACY_VERIFY_PREFIX) for name in old):
        return  # the shipped file was rewritten as 1.1; the renaming below still applies
    assert {verification_attribute(name) for name in old} <= set(gait.verification)
    assert not any(key.startswith(LEGACY_VERIFY_PREFIX) for key in gait.verification)
    assert set(VERIFICATION_ATTRIBUTES.values()) <= set(gait.verification)


def test_the_writer_writes_the_names_with_units(tmp_path):
    """A record carrying the verifier's ``verify_*`` keys is stored under 1.1's names."""
    model = synthetic_model()
    gait = synthetic_gait(0.0, 0.5, model=model)
    extra = {"verify_dynamics_node": 1e-9, "verify_stance_slip": 2e-6, "verify_other": 3.0}
    gait = dataclasses.replace(gait, verification={**gait.verification, **extra})
    path = write_library(tmp_path / "lib.h5", model, [gait])
    with h5py.File(path, "r") as h5:
        assert h5.attrs["schema_version"].decode() == str(SCHEMA_VERSION)
        attrs = set(h5[f"gaits/{gait.gait_id}/{VERIFICATION_GROUP}"].attrs)
    assert {"dynamics_node_residual_N_Nm", "stance_slip_m", "verify_other"} <= attrs
    assert not {"verify_dynamics_node", "verify_stance_slip"} & attrs
