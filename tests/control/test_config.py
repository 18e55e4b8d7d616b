"""WalkingConfig: every setting validated and named on refusal, TOML in and out, docs true."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from gaitlib.control.config import WalkingConfig, settings_table
from gaitlib.control.tracking import Tracking
from gaitlib.errors import ConfigError

DOC = Path(__file__).resolve().parents[2] / "docs" / "controller.md"


@pytest.mark.parametrize(
    ("section", "field", "value"),
    [
        ("tracking", "kp_per_s2", (1.0, 2.0)),
        ("tracking", "law", "no-such-law"),
        ("tracking", "torque_scale_limit", 0.0),
        ("touchdown", "max_phase", 3.0),
        ("touchdown", "load_spring_rad", 0.0),
        ("touchdown", "stalled_height_m", float("nan")),
        ("touchdown", "late_descent_mps", -1.0),
        ("speed", "integral_gain", 1.5),
        ("speed", "max_bias_mps", -0.1),
        ("speed", "integral_persist_steps", True),
        ("surface", "boarding_speed_mps", -0.1),
        ("surface", "boarding_window_s", float("nan")),
        ("surface", "boarding_latest_s", 0.01),
        ("surface", "overspeed_mps", -0.5),
        ("heading", "gain", "1"),
        ("placement", "lateral_range_m", (0.3, 0.1)),
        ("placement", "freeze_phase", 0.0),
        ("ankle", "mpc_period_ticks", 0),
        ("launch", "com_offset_m", 0.5),
    ],
)
def test_a_bad_setting_is_refused_naming_its_section_and_field(section, field, value):
    with pytest.raises(ConfigError, match=re.escape(f"{section}.{field}")):
        WalkingConfig.from_mapping({section: {field: value}})


def test_unknown_sections_and_settings_are_refused_with_the_known_ones():
    with pytest.raises(ConfigError, match=r"touchdwn.*ankle, gait_selection"):
        WalkingConfig.from_mapping({"touchdwn": {}})
    with pytest.raises(ConfigError, match=r"touchdown\.min_phse"):
        WalkingConfig.from_mapping({"touchdown": {"min_phse": 0.5}})


def test_a_toml_file_round_trips_and_values_are_normalized(tmp_path):
    """Integers become floats, lists tuples, strings enum members; what to_mapping writes,
    from_mapping reads back to an equal config."""
    path = tmp_path / "walk.toml"
    path.write_text(
        '[tracking]\nlaw = "joint_pd"\n[touchdown]\nmax_phase = 1\n'
        "[gait_selection]\nbands = [[-90, 0], [10, 8]]\n[ankle.mpc]\nhorizon_steps = 2\n",
        encoding="utf-8",
    )
    config = WalkingConfig.from_toml(path)
    assert config.tracking.law is Tracking.JOINT_PD
    assert config.touchdown.max_phase == 1.0 and isinstance(config.touchdown.max_phase, float)
    assert config.gait_selection.bands[1].from_incline_deg == 10.0
    assert config.ankle.mpc.horizon_steps == 2
    assert WalkingConfig.from_mapping(config.to_mapping()) == config
    assert config.replace(heading={"gain": 0.5}).heading.gain == 0.5
    assert dataclasses.replace(config).touchdown == config.touchdown


def test_an_unreadable_toml_file_is_a_config_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[touchdown\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="path"):
        WalkingConfig.from_toml(path)
    with pytest.raises(ConfigError, match="path"):
        WalkingConfig.from_toml(tmp_path / "missing.toml")


def test_the_settings_table_in_the_docs_is_the_code_s():
    """docs/controller.md holds settings_table() between its markers."""
    text = DOC.read_text(encoding="utf-8")
    start, end = "<!-- settings-table:start -->", "<!-- settings-table:end -->"
    assert start in text and end in text
    documented = text.split(start, 1)[1].split(end, 1)[0].strip()
    assert documented == settings_table().strip()
