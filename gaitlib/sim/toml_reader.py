"""Typed reading of parsed TOML tables, with errors naming the file and the dotted key.

Used by :mod:`gaitlib.sim.scenario` (and any other gaitlib TOML reader): every problem becomes a
:class:`~gaitlib.sim.errors.ScenarioError` whose key says where it is (``surfaces[1].kind``).
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path

from gaitlib.errors import ConfigError
from gaitlib.sim.errors import ScenarioError
from gaitlib.sim.profile import Profile

__all__ = ["TableReader", "wrap_config_error"]


class TableReader:
    """Typed access to a TOML table that reports errors with the file and the dotted key."""

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.path, key, reason)

    def table(self, data: dict, where: str, allowed: set[str]) -> dict:
        if not isinstance(data, dict):
            raise self.fail(where, f"must be a table, found {type(data).__name__}")
        unknown = sorted(set(data) - allowed)
        if unknown:
            prefix = f"{where}." if where else ""
            raise self.fail(
                prefix + unknown[0],
                f"unknown key {unknown[0]!r}; allowed: {', '.join(sorted(allowed))}",
            )
        return data

    def number(self, data: dict, key: str, where: str, default: float | None = None) -> float:
        if key not in data:
            if default is None:
                raise self.fail(where + key, "missing (a number is required)")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where + key, f"must be a number, found {value!r}")
        return float(value)

    def string(self, data: dict, key: str, where: str, default: str | None = None) -> str:
        if key not in data:
            if default is None:
                raise self.fail(where + key, "missing (a string is required)")
            return default
        value = data[key]
        if not isinstance(value, str):
            raise self.fail(where + key, f"must be a string, found {value!r}")
        return value

    def profile(self, data: dict, key: str, where: str, default: float = 0.0) -> Profile:
        if key not in data:
            return Profile.constant(default)
        raw = data[key]
        if not isinstance(raw, list) or not raw:
            raise self.fail(where + key, f"must be a list of [t, value] pairs, found {raw!r}")
        knots = []
        for i, pair in enumerate(raw):
            if (
                not isinstance(pair, list)
                or len(pair) != 2
                or any(isinstance(v, bool) or not isinstance(v, int | float) for v in pair)
            ):
                raise self.fail(
                    f"{where}{key}[{i}]", f"must be a pair of numbers [t, value], found {pair!r}"
                )
            knots.append((float(pair[0]), float(pair[1])))
        try:
            return Profile(tuple(knots))
        except ConfigError as err:
            raise self.fail(
                f"{where}{key}{err.field}", f"{err.value!r}: expected {err.allowed}"
            ) from err

    def enum(self, data: dict, key: str, where: str, kind: type[Enum], default: Enum | None = None):
        if key not in data and default is not None:
            return default
        text = self.string(data, key, where)
        try:
            return kind(text)
        except ValueError:
            allowed = ", ".join(repr(k.value) for k in kind)
            raise self.fail(where + key, f"{text!r} is not one of {allowed}") from None


def wrap_config_error(reader: TableReader, where: str, build):
    """Call ``build()``, turning a dataclass ConfigError into a ScenarioError naming the key."""
    try:
        return build()
    except ConfigError as err:
        key = err.field if err.field.startswith("robot.") or not where else f"{where}{err.field}"
        raise reader.fail(key, f"{err.value!r} is not allowed: expected {err.allowed}") from err
