"""GaitBank and GaitSelector on synthetic two-gait libraries: bands, the speed ladder."""

from __future__ import annotations

import dataclasses

import pytest
from synthetic_gaits import standing_gait

from gaitlib.control.gait_selection import GaitBank, GaitSelectionConfig, GaitSelector
from gaitlib.errors import ConfigError
from gaitlib.library import GaitLibrary, write_library


def _two_gait_library(robot, path, a: dict, b: dict) -> GaitLibrary:
    info, gait = standing_gait(robot)
    gaits = [
        dataclasses.replace(gait, gait_id=f"g{i}", **changes) for i, changes in enumerate((a, b))
    ]
    write_library(path, info, gaits)
    return GaitLibrary.open(path)


def _selector(robot, library, **settings) -> GaitSelector:
    config = GaitSelectionConfig(**settings)
    return GaitSelector(config, GaitBank(library, None, robot, config, _mpc()))


def _mpc():
    from gaitlib.alip import MPCConfig

    return MPCConfig()


@pytest.fixture(scope="module")
def inclines(robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("selection") / "two.h5"
    return _two_gait_library(robot, path, {"incline_deg": 0.0}, {"incline_deg": 8.0})


@pytest.fixture(scope="module")
def speeds(robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("selection") / "speeds.h5"
    return _two_gait_library(robot, path, {"speed_mps": 0.0}, {"speed_mps": 1.0})


def test_nearest_incline_bands_sit_halfway_between_the_stored_inclines(robot, inclines):
    selector = _selector(robot, inclines, nearest_incline=True)
    assert [(b.from_incline_deg, b.gait_incline_deg) for b in selector.bands] == [
        (-90.0, 0.0),
        (4.0, 8.0),
    ]
    start = selector.start_gait
    assert selector.select(3.9, None, None, start).gait.incline_deg == 0.0
    assert selector.select(4.1, None, None, start).gait.incline_deg == 8.0
    paper = _selector(robot, inclines)  # the paper's bands: the flat gait up to 7.5°
    assert paper.select(6.0, None, None, start).gait.incline_deg == 0.0
    above = paper.select(16.0, None, None, start)  # the 15° band: no such gait here
    assert above.gait.incline_deg == 8.0 and "no gait at 15.0" in above.missing


def test_the_speed_ladder_follows_the_command_but_stays_near_the_measured_speed(robot, speeds):
    """Rungs every 0.1 m/s between a 0 and a 1 m/s gait: at most speed_ladder_max_rungs per
    step, never more than speed_ladder_window_mps above the last step's mean speed, never up
    and away from the command for a robot far faster than it (off a walkway), and no switch
    for a target between two rungs (hysteresis)."""
    selector = _selector(robot, speeds)
    cfg = selector.config
    ladder = selector.bank.ladders[0.0]
    assert [round(g.speed_mps, 2) for g in ladder] == [round(0.1 * k, 2) for k in range(11)]
    chosen = selector.select(0.0, 1.0, None, ladder[0]).gait
    assert chosen.speed_mps == pytest.approx(0.1 * cfg.speed_ladder_max_rungs)
    chosen = selector.select(0.0, 1.0, 0.1, ladder[5]).gait  # far behind: near the state
    half_rung = 0.5 * cfg.speed_ladder_step_mps
    assert chosen.speed_mps <= 0.1 + cfg.speed_ladder_window_mps + half_rung + 1e-9
    assert selector.select(0.0, chosen.speed_mps + 0.05, None, chosen).gait is chosen
    assert selector.select(0.0, 0.3, 0.9, ladder[3]).gait is ladder[3]  # 0.6 m/s too fast
    assert selector.select(0.0, 0.3, 0.9, ladder[6]).gait.speed_mps <= 0.6 + 1e-9


def test_the_speed_beyond_the_library_is_measured_from_its_nearest_speed(robot, speeds):
    bank = _selector(robot, speeds).bank
    gait = bank.gaits["g1"]
    assert bank.speed_beyond(gait, 1.4) == pytest.approx(0.4)
    assert bank.speed_beyond(gait, 0.6) == 0.0
    assert bank.speed_beyond(gait, -0.2) == pytest.approx(-0.2)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("speed_ladder_max_rungs", 0),
        ("speed_ladder_window_mps", 0.0),
        ("interpolation_step_deg", float("nan")),
        ("bands", ()),
        ("bands", ((5.0, 8.0), (0.0, 0.0))),
        ("nearest_incline", "yes"),
    ],
)
def test_bad_selection_settings_are_refused_naming_the_field(field, value):
    with pytest.raises(ConfigError, match=f"gait_selection.{field}"):
        GaitSelectionConfig(**{field: value})
