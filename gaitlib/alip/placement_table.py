"""Precomputed lateral foot placement: a trilinear lookup table for the 2 kHz loop.

The numerical procedure of :mod:`gaitlib.alip.foot_placement` costs about a millisecond in
Python. As in the paper, it is tabulated per gait over its three inputs, the time left in the
step ``t_left`` [s], the lateral CoM angle θ_c [rad] and the lateral angular momentum L
[kg·m²/s], on a uniform grid, and queried by trilinear interpolation. Inside the grid the
result is a convex combination of eight exact solutions; outside it the edge cell is
extrapolated linearly (the law is close to linear in θ_c and L), and :meth:`in_domain` tells
which case applies.

Storage: :meth:`FootPlacementTable.to_arrays` gives a flat dict of NumPy arrays and scalars
(schema version :data:`TABLE_SCHEMA_VERSION`) that the library writer stores in the HDF5 file;
:meth:`FootPlacementTable.from_arrays` checks and restores it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gaitlib.alip.foot_placement import LateralFootPlacement, PlacementTarget
from gaitlib.errors import ConfigError, GaitlibError

__all__ = [
    "TABLE_SCHEMA_VERSION",
    "FootPlacementTable",
    "TableFormatError",
    "TableGridSpec",
    "build_placement_table",
]

TABLE_SCHEMA_VERSION = 1
"""Version of the :meth:`FootPlacementTable.to_arrays` layout."""

TABLE_ACCURACY_M = 1.5e-3
"""Documented accuracy of the default 25³ table inside its domain: the largest
|y_table − y_direct| over the synthetic gait (:func:`~gaitlib.alip.nominal.synthetic_gait`) is
below this bound [m] (measured: see ``docs/alip.md``). Other gaits: check with
:meth:`FootPlacementTable.max_error_against`."""

_GRID_UNIFORMITY = 1e-9
"""Relative tolerance for a stored grid to count as uniform."""


class TableFormatError(GaitlibError):
    """Stored table arrays do not follow the schema this code reads.

    Attributes:
        key: The offending key of the arrays dict.
        expected: What was expected there.
        found: What was found.
    """

    def __init__(self, key: str, expected: object, found: object) -> None:
        self.key = key
        self.expected = expected
        self.found = found
        super().__init__(
            f"foot-placement table entry {key!r}: expected {expected}, found {found!r}; rebuild "
            "the table with build_placement_table() or read it with a matching gaitlib version"
        )


@dataclass(frozen=True)
class TableGridSpec:
    """Extent and resolution of a foot-placement table.

    The θ_c and L ranges are the nominal step's range widened by the margins; ``t_left`` spans
    the whole step [0, T].

    Attributes:
        n_time: Grid points in t_left, >= 2.
        n_theta: Grid points in θ_c, >= 2.
        n_L: Grid points in L, >= 2.
        theta_margin_rad: Margin added on both sides of the nominal θ_c range [rad], >= 0.
        L_margin: Margin added on both sides of the nominal L range [kg·m²/s], >= 0.
    """

    n_time: int = 25
    n_theta: int = 25
    n_L: int = 25
    theta_margin_rad: float = 0.05
    L_margin: float = 3.0

    def __post_init__(self) -> None:
        for name in ("n_time", "n_theta", "n_L"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 2 <= value <= 401):
                raise ConfigError(name, value, "an integer in [2, 401]")
        for name in ("theta_margin_rad", "L_margin"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(name, value, "a finite margin >= 0")


class FootPlacementTable:
    """Trilinear lookup of the lateral foothold y_des(t_left, θ_c, L).

    Args:
        t_left_grid_s: Uniform grid of time left in the step, increasing [s].
        theta_grid_rad: Uniform grid of lateral θ_c, increasing [rad].
        L_grid: Uniform grid of lateral L, increasing [kg·m²/s].
        y_des_m: Footholds at the grid nodes, shape (n_time, n_theta, n_L) [m].
        target: The quantity the footholds regulate.
        target_value: L_des [kg·m²/s] or θ_des [rad].
        step_duration_s: Step duration T [s].
        mass_kg: Total mass [kg].
        dt_s: Euler step used to compute the nodes [s].

    Raises:
        ConfigError: A grid is not uniform and increasing, or the shapes do not match.
    """

    def __init__(
        self,
        t_left_grid_s: ArrayLike,
        theta_grid_rad: ArrayLike,
        L_grid: ArrayLike,
        y_des_m: ArrayLike,
        *,
        target: PlacementTarget,
        target_value: float,
        step_duration_s: float,
        mass_kg: float,
        dt_s: float,
    ) -> None:
        grids = []
        for name, values in (
            ("t_left_grid_s", t_left_grid_s),
            ("theta_grid_rad", theta_grid_rad),
            ("L_grid", L_grid),
        ):
            grids.append(_uniform_grid(name, values))
        values = np.array(y_des_m, dtype=float)
        shape = tuple(grid.size for grid in grids)
        if values.shape != shape:
            raise ConfigError("y_des_m.shape", values.shape, f"{shape} to match the grids")
        if not np.all(np.isfinite(values)):
            raise ConfigError("y_des_m", "…", "finite footholds")
        if not isinstance(target, PlacementTarget):
            raise ConfigError("target", target, "a PlacementTarget member")
        values.setflags(write=False)
        self.t_left_grid_s, self.theta_grid_rad, self.L_grid = grids
        self.y_des_m = values
        self.target = target
        self.target_value = float(target_value)
        self.step_duration_s = float(step_duration_s)
        self.mass_kg = float(mass_kg)
        self.dt_s = float(dt_s)
        n_t, n_theta, n_L = shape
        # Flat Python data for query(): scalar float arithmetic beats NumPy calls here.
        self._flat = values.ravel().tolist()
        self._constants = (
            float(grids[0][0]),
            (n_t - 1) / float(grids[0][-1] - grids[0][0]),
            n_t - 2,
            float(grids[1][0]),
            (n_theta - 1) / float(grids[1][-1] - grids[1][0]),
            n_theta - 2,
            float(grids[2][0]),
            (n_L - 1) / float(grids[2][-1] - grids[2][0]),
            n_L - 2,
            n_theta * n_L,
            n_L,
        )

    def query(self, t_left_s: float, theta_rad: float, L: float) -> float:
        """Foothold y_des [m] for one state, by trilinear interpolation (about 1 µs).

        Args:
            t_left_s: Time left in the current step [s].
            theta_rad: Lateral CoM angle θ_c [rad].
            L: Lateral angular momentum about the stance contact [kg·m²/s].

        Returns:
            The stance→swing lateral offset of the next foothold [m]. Outside the grid the edge
            cell is extrapolated linearly.

        Raises:
            ConfigError: An input is NaN or infinite.
        """
        t0, t_scale, t_last, a0, a_scale, a_last, l0, l_scale, l_last, stride_t, stride_a = (
            self._constants
        )
        try:
            x = (t_left_s - t0) * t_scale
            i = int(x)
            y = (theta_rad - a0) * a_scale
            j = int(y)
            z = (L - l0) * l_scale
            k = int(z)
        except (ValueError, OverflowError) as err:
            raise ConfigError(
                "(t_left_s, theta_rad, L)", (t_left_s, theta_rad, L), "numbers"
            ) from err
        i = 0 if i < 0 else (t_last if i > t_last else i)
        j = 0 if j < 0 else (a_last if j > a_last else j)
        k = 0 if k < 0 else (l_last if k > l_last else k)
        fx, fy, fz = x - i, y - j, z - k
        table = self._flat
        base = i * stride_t + j * stride_a + k
        c000, c001 = table[base], table[base + 1]
        c010, c011 = table[base + stride_a], table[base + stride_a + 1]
        base += stride_t
        c100, c101 = table[base], table[base + 1]
        c110, c111 = table[base + stride_a], table[base + stride_a + 1]
        c00 = c000 + fz * (c001 - c000)
        c01 = c010 + fz * (c011 - c010)
        c10 = c100 + fz * (c101 - c100)
        c11 = c110 + fz * (c111 - c110)
        c0 = c00 + fy * (c01 - c00)
        return c0 + fx * (c10 + fy * (c11 - c10) - c0)

    def in_domain(self, t_left_s: float, theta_rad: float, L: float) -> bool:
        """True when the state lies inside the grid (where the stated accuracy holds)."""
        return (
            self.t_left_grid_s[0] <= t_left_s <= self.t_left_grid_s[-1]
            and self.theta_grid_rad[0] <= theta_rad <= self.theta_grid_rad[-1]
            and self.L_grid[0] <= L <= self.L_grid[-1]
        )

    def max_error_against(
        self, placement: LateralFootPlacement, n_samples: int = 200, seed: int = 0
    ) -> float:
        """Largest |query − direct procedure| [m] at seeded uniform random states in the domain.

        Args:
            placement: The direct procedure the table was built from.
            n_samples: Number of random states.
            seed: Seed of the random generator.
        """
        rng = np.random.default_rng(seed)
        worst = 0.0
        for _ in range(n_samples):
            t_left = float(rng.uniform(self.t_left_grid_s[0], self.t_left_grid_s[-1]))
            theta = float(rng.uniform(self.theta_grid_rad[0], self.theta_grid_rad[-1]))
            L = float(rng.uniform(self.L_grid[0], self.L_grid[-1]))
            direct = placement.solve(t_left, theta, L).y_des_m
            worst = max(worst, abs(self.query(t_left, theta, L) - direct))
        return worst

    def to_arrays(self) -> dict[str, NDArray[np.float64] | float | int | str]:
        """The table as a flat dict of arrays and scalars (schema :data:`TABLE_SCHEMA_VERSION`).

        Keys: ``schema_version`` (int), ``t_left_grid_s``, ``theta_grid_rad``, ``L_grid`` (1-D
        arrays), ``y_des_m`` (3-D array, axes t_left, θ_c, L), ``target`` (str, a
        :class:`PlacementTarget` value), ``target_value``, ``step_duration_s``, ``mass_kg``,
        ``dt_s`` (floats).
        """
        return {
            "schema_version": TABLE_SCHEMA_VERSION,
            "t_left_grid_s": self.t_left_grid_s.copy(),
            "theta_grid_rad": self.theta_grid_rad.copy(),
            "L_grid": self.L_grid.copy(),
            "y_des_m": self.y_des_m.copy(),
            "target": self.target.value,
            "target_value": self.target_value,
            "step_duration_s": self.step_duration_s,
            "mass_kg": self.mass_kg,
            "dt_s": self.dt_s,
        }

    @classmethod
    def from_arrays(cls, arrays: dict) -> FootPlacementTable:
        """Restore a table written by :meth:`to_arrays` (e.g. read back from HDF5).

        Raises:
            TableFormatError: A key is missing, the schema version is not
                :data:`TABLE_SCHEMA_VERSION`, or the target is unknown.
            ConfigError: The arrays are inconsistent (grids, shapes, values).
        """
        keys = (
            "schema_version",
            "t_left_grid_s",
            "theta_grid_rad",
            "L_grid",
            "y_des_m",
            "target",
            "target_value",
            "step_duration_s",
            "mass_kg",
            "dt_s",
        )
        for key in keys:
            if key not in arrays:
                raise TableFormatError(key, "a stored value", "nothing")
        version = _scalar(arrays["schema_version"])
        if version != TABLE_SCHEMA_VERSION:
            raise TableFormatError("schema_version", TABLE_SCHEMA_VERSION, version)
        target_name = _scalar(arrays["target"])
        if isinstance(target_name, bytes):
            target_name = target_name.decode()
        try:
            target = PlacementTarget(target_name)
        except ValueError as err:
            allowed = [member.value for member in PlacementTarget]
            raise TableFormatError("target", f"one of {allowed}", target_name) from err
        return cls(
            arrays["t_left_grid_s"],
            arrays["theta_grid_rad"],
            arrays["L_grid"],
            arrays["y_des_m"],
            target=target,
            target_value=float(_scalar(arrays["target_value"])),
            step_duration_s=float(_scalar(arrays["step_duration_s"])),
            mass_kg=float(_scalar(arrays["mass_kg"])),
            dt_s=float(_scalar(arrays["dt_s"])),
        )


def build_placement_table(
    placement: LateralFootPlacement,
    grid: TableGridSpec = TableGridSpec(),
) -> FootPlacementTable:
    """Tabulate a foot-placement law over (t_left, θ_c, L).

    Every node is computed with the direct procedure (:meth:`LateralFootPlacement.solve_batch`,
    one batch per t_left node). The default 25³ grid takes about 0.3 s.

    Args:
        placement: The direct procedure of one gait.
        grid: Extent and resolution.

    Returns:
        The table.
    """
    nominal = placement.nominal
    T = placement.step_duration_s
    t_grid = np.linspace(0.0, T, grid.n_time)
    theta_grid = np.linspace(
        float(nominal.theta_rad.min()) - grid.theta_margin_rad,
        float(nominal.theta_rad.max()) + grid.theta_margin_rad,
        grid.n_theta,
    )
    L_grid = np.linspace(
        float(nominal.L.min()) - grid.L_margin, float(nominal.L.max()) + grid.L_margin, grid.n_L
    )
    theta_nodes, L_nodes = (axis.ravel() for axis in np.meshgrid(theta_grid, L_grid, indexing="ij"))
    y_des = np.empty((grid.n_time, grid.n_theta, grid.n_L))
    for index, t_left in enumerate(t_grid):
        y_des[index] = placement.solve_batch(float(t_left), theta_nodes, L_nodes).reshape(
            grid.n_theta, grid.n_L
        )
    return FootPlacementTable(
        t_grid,
        theta_grid,
        L_grid,
        y_des,
        target=placement.config.target,
        target_value=placement.target_value,
        step_duration_s=T,
        mass_kg=placement.mass_kg,
        dt_s=placement.config.dt_s,
    )


def _uniform_grid(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """A read-only copy of a 1-D, increasing, uniformly spaced grid with >= 2 points."""
    grid = np.array(values, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or not np.all(np.isfinite(grid)):
        raise ConfigError(name, values, "a finite 1-D grid of >= 2 points")
    steps = np.diff(grid)
    if not (np.all(steps > 0.0) and np.ptp(steps) <= _GRID_UNIFORMITY * (grid[-1] - grid[0])):
        raise ConfigError(name, values, "an increasing, uniformly spaced grid")
    grid.setflags(write=False)
    return grid


def _scalar(value: object) -> object:
    """A Python scalar from a 0-d array, a 1-element array or a scalar (as HDF5 gives back)."""
    if isinstance(value, np.ndarray):
        return value.reshape(-1)[0].item() if value.size == 1 else value
    if isinstance(value, np.generic):
        return value.item()
    return value
