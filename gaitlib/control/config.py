"""Settings of the walking controller: one section per collaborator, frozen and validated.

:class:`WalkingConfig` holds a section per collaborator of
:class:`~gaitlib.control.walking.WalkingController`; each section is a frozen dataclass whose
every field is declared with its type, range and unit (:mod:`gaitlib.control.settings`), so a
bad value is refused on construction with a :class:`~gaitlib.errors.ConfigError` naming the
field (``touchdown.max_phase``), the value and what is allowed. A configuration can be read from
a TOML file with a table per section (:meth:`WalkingConfig.from_toml`); the defaults are tabled
in ``docs/controller.md`` (:func:`settings_table` writes that table, and a test keeps it true).

Example TOML::

    [gait_selection]
    nearest_incline = true

    [ankle.mpc]
    horizon_steps = 2
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from gaitlib.control import settings as s
from gaitlib.control.ankle import AnkleConfig
from gaitlib.control.gait_selection import GaitBand, GaitSelectionConfig
from gaitlib.control.heading import HeadingConfig
from gaitlib.control.launch import LaunchConfig
from gaitlib.control.placement import PlacementConfig
from gaitlib.control.speed_tracking import SpeedTrackingConfig
from gaitlib.control.step_up import StepUpConfig
from gaitlib.control.surface_watch import SurfaceConfig
from gaitlib.control.touchdown import TouchdownConfig
from gaitlib.control.tracking import Tracking, TrackingConfig
from gaitlib.errors import ConfigError

__all__ = [
    "AnkleConfig",
    "GaitBand",
    "GaitSelectionConfig",
    "HeadingConfig",
    "LaunchConfig",
    "PlacementConfig",
    "SpeedTrackingConfig",
    "StepUpConfig",
    "SurfaceConfig",
    "TouchdownConfig",
    "Tracking",
    "TrackingConfig",
    "WalkingConfig",
    "settings_table",
]


@dataclass(frozen=True)
class WalkingConfig:
    """Settings of :class:`~gaitlib.control.walking.WalkingController`, by collaborator."""

    tracking: TrackingConfig = s.section(TrackingConfig, "output tracking and torque limits")
    touchdown: TouchdownConfig = s.section(TouchdownConfig, "touchdown detection")
    step_up: StepUpConfig = s.section(StepUpConfig, "lifting a swing foot caught on an edge")
    gait_selection: GaitSelectionConfig = s.section(
        GaitSelectionConfig, "gaits, bands, speed ladder, incline estimate"
    )
    speed: SpeedTrackingConfig = s.section(SpeedTrackingConfig, "the speed integral")
    surface: SurfaceConfig = s.section(SurfaceConfig, "moving surfaces and boarding steps")
    heading: HeadingConfig = s.section(HeadingConfig, "the heading correction")
    placement: PlacementConfig = s.section(PlacementConfig, "footholds and swing height")
    ankle: AnkleConfig = s.section(AnkleConfig, "the stance ankle and its MPC")
    launch: LaunchConfig = s.section(LaunchConfig, "the weight shift before the first step")

    def __post_init__(self) -> None:
        s.validate(self)

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> WalkingConfig:
        """From nested tables of settings (unknown sections or keys are refused)."""
        return s.from_mapping(cls, mapping)

    @classmethod
    def from_toml(cls, path: Path | str) -> WalkingConfig:
        """From a TOML file with a table per section (see the module docstring).

        Raises:
            ConfigError: the file cannot be read or parsed, or a setting is refused.
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise ConfigError("path", str(path), f"a readable TOML file ({err})") from err
        return cls.from_mapping(data)

    def to_mapping(self) -> dict[str, Any]:
        """The settings as nested plain values (what :meth:`from_mapping` reads back)."""
        return s.to_mapping(self)

    def replace(self, **sections: dict[str, Any]) -> WalkingConfig:
        """A copy with some settings changed, e.g. ``replace(ankle={"use_mpc": False})``."""
        merged = self.to_mapping()
        for name, changes in sections.items():
            if name not in merged:
                raise ConfigError(name, changes, "a section: " + ", ".join(merged))
            if not isinstance(changes, dict):
                raise ConfigError(name, changes, "a table of settings")
            merged[name] = {**merged[name], **changes}
        return WalkingConfig.from_mapping(merged)


def settings_table() -> str:
    """The Markdown table of every setting with its default (in ``docs/controller.md``)."""
    lines = ["| setting | default | allowed | what |", "| --- | --- | --- | --- |"]
    for section in fields(WalkingConfig):
        lines.extend(
            f"| `{section.name}.{name}` | `{default}` | {allowed} | {doc} |"
            for name, default, allowed, doc in s.rows(section.default_factory)  # type: ignore[misc]
        )
    return "\n".join(lines)
