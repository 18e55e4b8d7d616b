"""Validation and comparison helpers shared by the library records (private)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from enum import Enum
from types import MappingProxyType
from typing import Any, TypeVar

import numpy as np

from gaitlib.errors import ConfigError

E = TypeVar("E", bound=Enum)

ScalarValue = str | bool | int | float
"""Values allowed in attribute-only mappings (provenance, table attributes)."""


class ExactEquality:
    """Mixin for frozen records: ``==`` compares every field exactly (see :func:`same`)."""

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return same(self, other)

    __hash__ = None  # type: ignore[assignment]


def float_array(field: str, value: object, ndim: int) -> np.ndarray:
    """Returns a read-only float64 copy of ``value`` with ``ndim`` dimensions and finite entries.

    Raises:
        ConfigError: ``value`` is not numeric, has another number of dimensions, or holds NaN
            or infinity.
    """
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, type(value).__name__, "a numeric array") from err
    if array.ndim != ndim:
        raise ConfigError(f"{field}.shape", array.shape, f"an array with {ndim} dimension(s)")
    if not np.all(np.isfinite(array)):
        raise ConfigError(field, "array with NaN or inf", "finite values only")
    array.flags.writeable = False
    return array


def numeric_array(field: str, value: object) -> np.ndarray:
    """Returns a read-only copy of ``value`` keeping its bool, integer or float dtype.

    Raises:
        ConfigError: ``value`` is not an array of booleans, integers or real floats.
    """
    array = np.array(value)
    if array.dtype.kind not in "biuf":
        raise ConfigError(field, f"dtype {array.dtype}", "a bool, integer or float array")
    array.flags.writeable = False
    return array


def real(field: str, value: object, *, low: float = -math.inf, high: float = math.inf) -> float:
    """Returns ``value`` as a float after checking that ``low <= value <= high``.

    NaN is refused; so are infinities unless a bound is infinite and ``value`` equals it.

    Raises:
        ConfigError: ``value`` is not a real number in ``[low, high]``.
    """
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ConfigError(field, value, f"a real number in [{low:g}, {high:g}]")
    number = float(value)
    if not (low <= number <= high) or not math.isfinite(number):
        raise ConfigError(field, value, f"a finite real number in [{low:g}, {high:g}]")
    return number


def positive(field: str, value: object) -> float:
    """Returns ``value`` as a float after checking it is finite and strictly positive.

    Raises:
        ConfigError: ``value`` is not a finite number greater than 0.
    """
    number = real(field, value)
    if number <= 0.0:
        raise ConfigError(field, value, "a finite number greater than 0")
    return number


def non_negative_or_nan(field: str, value: object) -> float:
    """Returns ``value`` as a float; it must be >= 0 (infinity allowed), or NaN (not computed).

    Raises:
        ConfigError: ``value`` is negative or not a real number.
    """
    number = any_float(field, value)
    if number < 0.0:
        raise ConfigError(field, value, "a number >= 0, or NaN when not computed")
    return number


def any_float(field: str, value: object) -> float:
    """Returns ``value`` as a float; NaN and infinities are allowed (verifier results).

    Raises:
        ConfigError: ``value`` is not a real number (booleans are refused).
    """
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ConfigError(field, value, "a real number")
    return float(value)


def integer(field: str, value: object, *, low: int) -> int:
    """Returns ``value`` as an int after checking ``value >= low``.

    Raises:
        ConfigError: ``value`` is not an integer (booleans are refused) or is below ``low``.
    """
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < low:
        raise ConfigError(field, value, f"an integer >= {low}")
    return int(value)


def text(field: str, value: object) -> str:
    """Returns ``value`` after checking it is a non-empty string.

    Raises:
        ConfigError: ``value`` is not a non-empty string.
    """
    if not isinstance(value, str) or not value:
        raise ConfigError(field, value, "a non-empty string")
    return value


def names(field: str, value: object) -> tuple[str, ...]:
    """Returns ``value`` as a tuple of distinct non-empty strings.

    Raises:
        ConfigError: ``value`` is a bare string, or holds an empty, non-string or repeated item.
    """
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise ConfigError(field, value, "a sequence of strings")
    items = tuple(value)  # type: ignore[call-overload]
    for index, item in enumerate(items):
        text(f"{field}[{index}]", item)
    if len(set(items)) != len(items):
        repeated = sorted({item for item in items if items.count(item) > 1})
        raise ConfigError(field, repeated, "distinct names")
    return items


def choice(field: str, value: object, enum: type[E]) -> E:
    """Returns ``value`` as a member of ``enum``, accepting the member or its string value.

    Raises:
        ConfigError: ``value`` is neither a member nor the value of one.
    """
    try:
        return enum(value)
    except ValueError as err:
        allowed = " or ".join(repr(member.value) for member in enum)
        raise ConfigError(field, value, allowed) from err


def scalar(field: str, value: object) -> ScalarValue:
    """Returns ``value`` as a plain Python str, bool, int or float.

    Raises:
        ConfigError: ``value`` is of another type, or is a float that is NaN or infinite.
    """
    if isinstance(value, str | bool | np.bool_):
        return value if isinstance(value, str) else bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real) and math.isfinite(value):
        return float(value)
    raise ConfigError(field, value, "a str, bool, int or finite float")


def setting(field: str, value: object) -> ScalarValue | np.ndarray:
    """Returns a settings value: a scalar (see :func:`scalar`) or a read-only numeric array.

    Raises:
        ConfigError: ``value`` is neither; nested mappings should be flattened to dotted keys.
    """
    if isinstance(value, np.ndarray | list | tuple):
        return numeric_array(field, value)
    try:
        return scalar(field, value)
    except ConfigError as err:
        raise ConfigError(
            field,
            value,
            "a str, bool, int, float or numeric array (flatten nested settings "
            "into dotted keys such as 'collocation.nodes')",
        ) from err


def frozen(mapping: Mapping[str, Any]) -> Mapping[str, Any]:
    """Returns a read-only copy of ``mapping`` that keeps its insertion order."""
    return MappingProxyType(dict(mapping))


def same(a: object, b: object) -> bool:
    """Deep equality for records: arrays must match exactly (shape, dtype kind, values, NaNs).

    Records (dataclasses), mappings (ignoring key order), tuples and floats are compared member
    by member, with NaN equal to NaN.
    """
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
            return False
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    if is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return False
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))
    if isinstance(a, Mapping):
        if not isinstance(b, Mapping) or set(a) != set(b):
            return False
        return all(same(a[key], b[key]) for key in a)
    if isinstance(a, tuple):
        if not isinstance(b, tuple) or len(a) != len(b):
            return False
        return all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and bool(a == b)
