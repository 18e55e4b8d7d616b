"""Today's controller returns the recorded torques for the recorded states, tick by tick.

The recording (``tests/walk_recording.py``) is 2 s of the walking controller on flat
ground: the double-support launch, then three steps with their touchdowns and MPC solves. The
tick's speed-ups (record 0102) must leave every torque where it was: 1e-9 N·m (motor side)
at every tick, the same number of steps, the same gait and the same fallbacks. Both paths of
the output dynamics are replayed: the compiled one (the default, if a compiler works) and the
NumPy reference.
"""

from __future__ import annotations

import numpy as np
import pytest
from walk_recording import LIBRARY, RECORDING, library_digest, replay

from gaitlib.control.config import WalkingConfig
from gaitlib.control.walking import WalkingController

TOLERANCE_NM = 1e-9


@pytest.fixture(scope="module")
def recording():
    data = dict(np.load(RECORDING))
    if str(data["library_sha256"]) != library_digest():
        pytest.fail(
            "library/walking.h5 changed since the walk was recorded; re-record with "
            "`PYTHONPATH=. python tests/walk_recording.py` if that is intended"
        )
    return data


@pytest.mark.parametrize("kernel", ["auto", "numpy"])
def test_the_recorded_walk_gives_the_recorded_torques(recording, kernel):
    if kernel == "auto":
        pytest.importorskip("casadi")
    config = WalkingConfig().replace(tracking={"kernel": kernel})
    controller = WalkingController(LIBRARY, config=config)
    torques, _ = replay(controller, recording)
    expected = recording["torques_Nm"]
    worst = np.abs(torques - expected).max(axis=1)
    first = int(np.argmax(worst > TOLERANCE_NM)) if (worst > TOLERANCE_NM).any() else None
    assert first is None, (
        f"tick {first} (t = {recording['t'][first]:.4f} s): torques differ by "
        f"{worst[first]:.3g} N·m; max over the walk {worst.max():.3g}"
    )
    status = controller.status
    assert status.steps == int(recording["steps"]) >= 3
    assert status.gait_id == str(recording["gait_id"])
    assert repr(sorted(status.fallbacks.items())) == str(recording["fallbacks"])
