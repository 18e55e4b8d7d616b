"""The one exception tree of gaitlib.

Every error raised on purpose by gaitlib derives from :class:`GaitlibError`. Each subclass
carries the data a user needs to act on it (a file path, a field name, a solver status) and its
message says how to fix the problem. Library code chains the original cause with
``raise ... from err`` so that nothing is hidden.
"""

from __future__ import annotations

from pathlib import Path


class GaitlibError(Exception):
    """Root of every error raised on purpose by gaitlib."""


class ConfigError(GaitlibError, ValueError):
    """A configuration value is outside its allowed range or of the wrong kind.

    Attributes:
        field: Name of the offending field.
        value: The value that was given.
        allowed: Human-readable description of what is allowed.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed: expected {allowed}")


class ModelError(GaitlibError):
    """A robot description file is missing, unreadable or inconsistent.

    Attributes:
        path: The file concerned (``None`` when the problem is not tied to one file).
        field: The element, key or joint name concerned, if any.
    """

    def __init__(self, message: str, path: Path | str | None = None, field: str | None = None):
        self.path = Path(path) if path is not None else None
        self.field = field
        where = f"{self.path}" if self.path is not None else ""
        if field is not None:
            where = f"{where} [{field}]" if where else f"[{field}]"
        super().__init__(f"{where}: {message}" if where else message)


class UnknownNameError(ModelError, KeyError):
    """A joint, frame or actuator name does not exist in the model."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return Exception.__str__(self)
