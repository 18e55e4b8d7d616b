"""Named, validated Bézier curves: the virtual constraints of one gait, one row per output."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.bezier._validate import control_points
from gaitlib.bezier.curve import elevate_degree, evaluate
from gaitlib.bezier.manipulate import hold_start, mirror
from gaitlib.errors import ConfigError

__all__ = ["BezierCurves"]


@dataclass(frozen=True, eq=False)
class BezierCurves:
    """Bézier curves of a common degree over the phase s ∈ [0, 1], one per named output.

    The control points are copied into a read-only float array at construction, so an instance
    never changes. Equality is identity (compare ``alpha`` arrays to compare values).

    Attributes:
        alpha: Control points, shape (n_out, M + 1), in each output's units ([rad] for joint
            angles, [m] for positions); finite.
        output_names: One distinct, non-empty name per row of ``alpha``.

    Raises:
        ConfigError: On construction, if ``alpha`` is not a finite 2-D array or the names are
            not distinct non-empty strings, one per row.
    """

    alpha: NDArray[np.float64]
    output_names: tuple[str, ...]

    def __post_init__(self) -> None:
        alpha = np.array(control_points(self.alpha, finite=True), dtype=float)
        if alpha.ndim != 2:
            raise ConfigError("alpha.shape", alpha.shape, "(n_out, M + 1), a 2-D array")
        alpha.flags.writeable = False
        object.__setattr__(self, "alpha", alpha)

        if isinstance(self.output_names, str) or not isinstance(self.output_names, Sequence):
            raise ConfigError("output_names", self.output_names, "a sequence of names")
        names = tuple(self.output_names)
        for position, name in enumerate(names):
            if not isinstance(name, str) or not name:
                raise ConfigError(f"output_names[{position}]", name, "a non-empty string")
        if len(names) != alpha.shape[0]:
            raise ConfigError(
                "output_names", names, f"{alpha.shape[0]} names, one per row of alpha"
            )
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ConfigError("output_names", names, f"distinct names (repeated: {repeated})")
        object.__setattr__(self, "output_names", names)

    @property
    def degree(self) -> int:
        """Polynomial degree M of the curves."""
        return self.alpha.shape[1] - 1

    @property
    def n_outputs(self) -> int:
        """Number of outputs (rows)."""
        return self.alpha.shape[0]

    def __call__(
        self, s: ArrayLike, derivative: int = 0, *, extrapolate: bool = False
    ) -> NDArray[np.float64]:
        """Evaluate all outputs (or their phase derivative) at phase s; see :func:`evaluate`.

        Returns:
            Shape (n_out,) for a scalar ``s``, (n_out, len(s)) for a 1-D array.
        """
        return evaluate(self.alpha, s, derivative, extrapolate=extrapolate)

    def index(self, name: str) -> int:
        """Row index of the output called ``name``.

        Raises:
            ConfigError: No output has that name.
        """
        try:
            return self.output_names.index(name)
        except ValueError as err:
            raise ConfigError("name", name, f"one of {list(self.output_names)}") from err

    def row(self, name: str) -> NDArray[np.float64]:
        """Control points of the output called ``name``, shape (M + 1,), read-only.

        Raises:
            ConfigError: No output has that name.
        """
        return self.alpha[self.index(name)]

    def mirror(self, signs: Sequence[float]) -> BezierCurves:
        """Curves for the other stance leg; see :func:`gaitlib.bezier.mirror`."""
        return BezierCurves(mirror(self.alpha, signs), self.output_names)

    def hold_start(
        self, names: Sequence[str], amount: float, n_points: int | None = None
    ) -> BezierCurves:
        """Curves whose named outputs linger near their start; see :func:`hold_start`."""
        if isinstance(names, str):
            names = [names]
        rows = [self.index(name) for name in names]
        return BezierCurves(hold_start(self.alpha, rows, amount, n_points), self.output_names)

    def elevate_degree(self, times: int = 1) -> BezierCurves:
        """The same curves written with ``times`` more control points per output."""
        return BezierCurves(elevate_degree(self.alpha, times), self.output_names)
