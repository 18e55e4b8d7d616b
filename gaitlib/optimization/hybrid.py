"""The hybrid system of a gait as data: a directed cycle of contact domains and impacts.

A walking gait is ``right stance → left-foot impact → left stance → right-foot impact → …``.
Other cycles (marching in place is the same cycle at speed 0; a future double-support or stair
domain) are new :class:`HybridSystem` values, not new code: the transcription in
:mod:`gaitlib.optimization.problem` loops over ``domains`` and ``impacts``.
"""

from __future__ import annotations

from dataclasses import dataclass

from gaitlib.errors import ConfigError
from gaitlib.side import Side


@dataclass(frozen=True)
class Domain:
    """A continuous phase with one foot in contact (line contact, 5 constraints)."""

    name: str
    stance: Side


@dataclass(frozen=True)
class Impact:
    """A rigid, plastic impact at ``new_stance``'s foot; the other foot lifts off."""

    name: str
    new_stance: Side


@dataclass(frozen=True)
class HybridSystem:
    """A directed cycle: ``domains[i]`` is followed by ``impacts[i]`` then ``domains[i+1]``.

    The last impact leads back to ``domains[0]`` of the next cycle, translated by the cycle's
    displacement (the periodicity condition).
    """

    domains: tuple[Domain, ...]
    impacts: tuple[Impact, ...]

    def __post_init__(self) -> None:
        if not self.domains or len(self.domains) != len(self.impacts):
            raise ConfigError(
                "impacts", len(self.impacts), f"one impact per domain ({len(self.domains)})"
            )
        for i, impact in enumerate(self.impacts):
            nxt = self.domains[(i + 1) % len(self.domains)]
            if impact.new_stance is not nxt.stance:
                raise ConfigError(
                    f"impacts[{i}].new_stance",
                    impact.new_stance.value,
                    f"the stance of the next domain {nxt.name!r} ({nxt.stance.value})",
                )
            if impact.new_stance is self.domains[i].stance:
                raise ConfigError(
                    f"impacts[{i}].new_stance",
                    impact.new_stance.value,
                    "the swing foot of the domain it ends",
                )


def walking_cycle() -> HybridSystem:
    """The two-step periodic walking (or marching) cycle, starting in right stance."""
    return HybridSystem(
        domains=(Domain("right_stance", Side.RIGHT), Domain("left_stance", Side.LEFT)),
        impacts=(Impact("left_impact", Side.LEFT), Impact("right_impact", Side.RIGHT)),
    )
