"""Left and right: the one name for a leg, a stance foot or a swing foot in the whole package."""

from __future__ import annotations

from enum import Enum

__all__ = ["SIDES", "Side"]


class Side(Enum):
    """A leg of the robot. The value is the prefix of its joint names (``left-knee``)."""

    LEFT = "left"
    RIGHT = "right"

    # Members are singletons compared by identity: the identity hash (C) instead of Enum's
    # Python-level hash of the name, which the 2 kHz tick paid ~10 times per tick in dict
    # look-ups by side (docs/decisions/0102-tick-and-step-loop.md).
    __hash__ = object.__hash__

    @property
    def other(self) -> Side:
        """The opposite leg."""
        return Side.RIGHT if self is Side.LEFT else Side.LEFT

    def joint(self, name: str) -> str:
        """The name of this leg's joint, actuator or frame ``name`` (``left-knee``)."""
        return f"{self.value}-{name}"

    @classmethod
    def of(cls, value: Side | str) -> Side:
        """``value`` as a :class:`Side` (a member or its string value)."""
        return value if isinstance(value, Side) else cls(value)


SIDES = (Side.LEFT, Side.RIGHT)
"""Both legs, left first (the order of the model's joints and actuators)."""
