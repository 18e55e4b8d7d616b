"""Errors raised by the simulation package.

Both derive from :class:`gaitlib.errors.GaitlibError` and carry what is needed to act on them.
"""

from __future__ import annotations

from pathlib import Path

from gaitlib.errors import GaitlibError


class ScenarioError(GaitlibError, ValueError):
    """A scenario file is missing, is not TOML, or has a bad or unknown key.

    Attributes:
        path: The scenario file (``None`` for a scenario built in code).
        key: The offending key, dotted with list indices (``surfaces[1].belt_speed_profile``).
        reason: What is wrong and what is allowed.
    """

    def __init__(self, path: Path | str | None, key: str | None, reason: str) -> None:
        self.path = Path(path) if path is not None else None
        self.key = key
        self.reason = reason
        where = str(self.path) if self.path is not None else "scenario"
        if key:
            where += f" [{key}]"
        super().__init__(f"{where}: {reason}")


class SimulationError(GaitlibError):
    """A simulation cannot be set up or run (unknown controller, bad option, failed step)."""
