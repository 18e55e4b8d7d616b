"""gaitlib refresh-alip: a library whose ALIP extras are about the sole midpoint (written
before the toe-axis pivot) is refused by the controller, refreshed, then accepted."""

from __future__ import annotations

from dataclasses import replace

import h5py
import numpy as np
import pinocchio as pin
import pytest

from gaitlib.alip import MPCConfig
from gaitlib.alip.reduced_state import reduced_state
from gaitlib.cli import EXIT_OK, main
from gaitlib.control.gaits import ControlGait, LibraryRefusedError
from gaitlib.library import SCHEMA_VERSION, GaitLibrary, write_library
from gaitlib.model.pivot import PIVOT_EXTRA, PIVOT_NAME


def _sole_midpoint_extras(robot, domain) -> dict[str, np.ndarray]:
    """The extras as gaitlib wrote them before: both planes about the contact-frame origin."""
    model = robot.pinocchio
    data = model.createData()
    rows = []
    for q, v in zip(domain.q, domain.v, strict=True):
        pin.framesForwardKinematics(model, data, q)
        p = data.oMf[model.getFrameId(domain.contact_frame)].translation.copy()
        rs = reduced_state(model, data, q, v, p)
        rows.append([getattr(getattr(rs, plane), name) for plane in ("sagittal", "lateral")
                     for name in ("theta_rad", "L", "r_m", "rdot_mps")])  # fmt: skip
    rows = np.array(rows)
    names = [f"alip/{n}_{plane}" for plane in ("sagittal", "lateral")
             for n in ("theta", "L", "r", "rdot")]  # fmt: skip
    return {name: rows[:, i] for i, name in enumerate(names)}


def test_an_old_library_is_refused_then_refreshed_to_the_shipped_extras(
    tmp_path, robot, paper_library_path, capsys
):
    shipped = GaitLibrary.open(paper_library_path)
    gait = shipped.gait("incline_04.0deg_speed_0.50mps")
    old_domains = []
    for domain in gait.domains:
        extras = {k: v for k, v in domain.extras.items() if k != PIVOT_EXTRA}
        extras.update(_sole_midpoint_extras(robot, domain))
        old_domains.append(replace(domain, extras=extras))
    old = replace(gait, domains=tuple(old_domains))
    path = tmp_path / "old.h5"
    write_library(path, shipped.model, [old])
    with h5py.File(path, "r+") as h5:  # as the 1.1 writer left it
        h5.attrs["schema_version"] = "1.1"
    with pytest.raises(LibraryRefusedError, match="refresh-alip"):
        ControlGait.from_gait(GaitLibrary.open(path).gait(old.gait_id), old.gait_id, robot,
                              MPCConfig(), path)  # fmt: skip

    assert main(["refresh-alip", str(path)]) == EXIT_OK
    assert "1 gaits refreshed" in capsys.readouterr().out
    refreshed = GaitLibrary.open(path)
    assert refreshed.provenance["alip_pivot"] == PIVOT_NAME
    assert refreshed.schema_version == SCHEMA_VERSION  # written in this gaitlib's format
    again = refreshed.gait(old.gait_id)
    for before, after in zip(gait.domains, again.domains, strict=True):
        np.testing.assert_array_equal(after.q, before.q)  # the gait itself is untouched
        np.testing.assert_array_equal(after.tau, before.tau)
        for name, value in before.extras.items():
            np.testing.assert_allclose(after.extras[name], value, atol=1e-12, err_msg=name)
    ControlGait.from_gait(again, old.gait_id, robot, MPCConfig(), path)
