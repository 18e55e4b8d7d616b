"""Declared, validated settings: the machinery behind every ``*Config`` of the controller.

A setting is a dataclass field declared with one of :func:`number`, :func:`integer`,
:func:`flag`, :func:`choice`, :func:`numbers` or :func:`section`; its type, range and one-line
description live in the field's metadata. :func:`validate` (called from each config's
``__post_init__``) checks every declared field and normalizes it (ints to floats, lists to
tuples, enum values to members), raising :class:`~gaitlib.errors.ConfigError` that names the
field, the value and what is allowed. :func:`from_mapping` builds a config from nested
mappings (a parsed TOML file) and refuses unknown keys; :func:`rows` lists every setting with
its default for the documentation table.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from gaitlib.errors import ConfigError

__all__ = [
    "choice",
    "flag",
    "from_mapping",
    "integer",
    "number",
    "numbers",
    "rows",
    "section",
    "to_mapping",
    "validate",
]

_KIND = "gaitlib.setting"


def _interval(low: float, high: float, low_open: bool, high_open: bool) -> str:
    if math.isinf(low) and math.isinf(high):
        return "a finite number"
    if math.isinf(high):
        return f"{'>' if low_open else '>='} {low:g}"
    if math.isinf(low):
        return f"{'<' if high_open else '<='} {high:g}"
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def _inside(value: float, low: float, high: float, low_open: bool, high_open: bool) -> bool:
    if not math.isfinite(value):
        return False
    above = value > low if low_open else value >= low
    below = value < high if high_open else value <= high
    return above and below


def number(
    default: float,
    doc: str,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
) -> Any:
    """A finite float in [low, high] (ends open as asked)."""
    allowed = _interval(low, high, low_open, high_open)

    def check(name: str, value: object) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(name, value, f"a number, {allowed}")
        if not _inside(float(value), low, high, low_open, high_open):
            raise ConfigError(name, value, allowed)
        return float(value)

    return dataclasses.field(default=default, metadata={_KIND: (check, allowed, doc)})


def integer(default: int, doc: str, *, low: int, high: int | None = None) -> Any:
    """An int (not a bool) in [low, high]."""
    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"

    def check(name: str, value: object) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(name, value, allowed)
        if value < low or (high is not None and value > high):
            raise ConfigError(name, value, allowed)
        return value

    return dataclasses.field(default=default, metadata={_KIND: (check, allowed, doc)})


def flag(default: bool, doc: str) -> Any:
    """A bool."""

    def check(name: str, value: object) -> bool:
        if not isinstance(value, bool):
            raise ConfigError(name, value, "true or false")
        return value

    return dataclasses.field(default=default, metadata={_KIND: (check, "true or false", doc)})


def choice(default: enum.Enum, doc: str) -> Any:
    """A member of ``type(default)`` (or its value, e.g. from a TOML file)."""
    kind = type(default)
    allowed = "one of " + ", ".join(repr(m.value) for m in kind)

    def check(name: str, value: object) -> enum.Enum:
        if isinstance(value, kind):
            return value
        try:
            return kind(value)
        except ValueError:
            raise ConfigError(name, value, allowed) from None

    return dataclasses.field(default=default, metadata={_KIND: (check, allowed, doc)})


def numbers(
    default: tuple[float, ...],
    doc: str,
    *,
    length: int,
    low: float = -math.inf,
    high: float = math.inf,
) -> Any:
    """A tuple of ``length`` finite floats, each in [low, high]."""
    each = _interval(low, high, False, False)
    allowed = f"{length} numbers, each {each}"

    def check(name: str, value: object) -> tuple[float, ...]:
        try:
            items = tuple(value)  # type: ignore[arg-type]
        except TypeError:
            raise ConfigError(name, value, allowed) from None
        if len(items) != length or any(
            isinstance(x, bool) or not isinstance(x, int | float) for x in items
        ):
            raise ConfigError(name, value, allowed)
        if not all(_inside(float(x), low, high, False, False) for x in items):
            raise ConfigError(name, value, allowed)
        return tuple(float(x) for x in items)

    return dataclasses.field(default=tuple(default), metadata={_KIND: (check, allowed, doc)})


def section(factory: Callable[[], Any], doc: str) -> Any:
    """A nested config of type ``factory`` (itself validated on construction)."""

    def check(name: str, value: object) -> object:
        kind = type(factory())
        if isinstance(value, kind):
            return value
        if isinstance(value, Mapping):
            return from_mapping(kind, value, prefix=f"{name}.")
        raise ConfigError(name, value, f"a {kind.__name__} or a table of its settings")

    return dataclasses.field(
        default_factory=factory, metadata={_KIND: (check, "a table", doc), "section": True}
    )


def custom(default: Any, doc: str, check: Callable[[str, object], object], allowed: str) -> Any:
    """A setting with its own check (returns the normalized value or raises ConfigError)."""
    if callable(default) and not isinstance(default, tuple):
        return dataclasses.field(default_factory=default, metadata={_KIND: (check, allowed, doc)})
    return dataclasses.field(default=default, metadata={_KIND: (check, allowed, doc)})


def _declared(config_type: type) -> Iterator[dataclasses.Field]:
    for f in dataclasses.fields(config_type):
        if _KIND not in f.metadata:
            raise TypeError(f"{config_type.__name__}.{f.name} is not a declared setting")
        yield f


def validate(config: object) -> None:
    """Check and normalize every declared field of a frozen config (from ``__post_init__``)."""
    prefix = getattr(type(config), "SECTION", "")
    for f in _declared(type(config)):
        check = f.metadata[_KIND][0]
        name = f"{prefix}.{f.name}" if prefix else f.name
        object.__setattr__(config, f.name, check(name, getattr(config, f.name)))


def from_mapping(config_type: type, mapping: Mapping[str, Any], prefix: str = "") -> Any:
    """``config_type`` from a (nested) mapping of its settings; unknown keys are refused."""
    if not isinstance(mapping, Mapping):
        raise ConfigError(prefix.rstrip(".") or config_type.__name__, mapping, "a table")
    known = {f.name for f in dataclasses.fields(config_type)}
    for key in mapping:
        if key not in known:
            raise ConfigError(
                f"{prefix}{key}",
                mapping[key],
                f"a setting of {config_type.__name__}: " + ", ".join(sorted(known)),
            )
    return config_type(**dict(mapping))


def to_mapping(config: object) -> dict[str, Any]:
    """The settings of ``config`` as nested plain values (the inverse of :func:`from_mapping`)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):  # type: ignore[arg-type]
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = to_mapping(value)
        elif isinstance(value, enum.Enum):
            out[f.name] = value.value
        elif isinstance(value, tuple):
            out[f.name] = [to_mapping(x) if dataclasses.is_dataclass(x) else x for x in value]
        else:
            out[f.name] = value
    return out


def rows(config_type: type, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """``(name, default, allowed, description)`` of every setting, sections flattened."""
    default = config_type()
    out = []
    for f in dataclasses.fields(config_type):
        _, allowed, doc = f.metadata[_KIND]
        value = getattr(default, f.name)
        name = f"{prefix}{f.name}"
        if f.metadata.get("section") and hasattr(type(value), "__dataclass_fields__"):
            if all(_KIND in g.metadata for g in dataclasses.fields(value)):
                out.extend(rows(type(value), prefix=f"{name}."))
                continue
            text = ", ".join(f"{k}={v!r}" for k, v in to_mapping(value).items())
            out.append((name, text, allowed, doc))
            continue
        if isinstance(value, enum.Enum):
            shown = repr(value.value)
        elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            shown = "; ".join(", ".join(f"{v:g}" for v in to_mapping(x).values()) for x in value)
        else:
            shown = repr(value)
        out.append((name, shown, allowed, doc))
    return out
