"""In-memory records of a gait library: gaits, their solver statistics and tables.

The records mirror the HDF5 layout one to one (see ``docs/library-format.md``). They are frozen
dataclasses validated on construction; arrays are stored as read-only copies and mappings as
read-only views. ``==`` compares arrays exactly. The model and the domains live in
:mod:`gaitlib.library.model_info` and :mod:`gaitlib.library.domain`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import Enum
from functools import partial

import numpy as np

from gaitlib.errors import ConfigError
from gaitlib.library import _checks as check
from gaitlib.library.domain import DomainRecord
from gaitlib.library.model_info import ModelInfo
from gaitlib.library.schema import check_name

POINT_TOLERANCE = 1e-9
"""Gaits whose incline [deg] and speed [m/s] both differ by at most this share a point."""

VERIFIED = "verified"
MAX_DYNAMICS_RESIDUAL = "max_dynamics_residual"


class Phase(Enum):
    """What the Bézier phase variable is computed from."""

    TIME = "time"
    """Elapsed time in the domain over the step duration."""
    STATE = "state"
    """A monotonic function of the robot state, e.g. the stance-leg angle."""


@dataclass(frozen=True, eq=False)
class SolverStats(check.ExactEquality):
    """How the optimization that produced a gait ended.

    Attributes:
        status: Solver return status, e.g. ``"Solve_Succeeded"``.
        iterations: Number of solver iterations, >= 0.
        wall_time_s: Wall-clock solve time [s], >= 0.
        objective: Final objective value [problem units].
        max_constraint_violation: Largest constraint violation at the solution, >= 0.
    """

    status: str
    iterations: int
    wall_time_s: float
    objective: float
    max_constraint_violation: float

    def __post_init__(self) -> None:
        set_ = partial(object.__setattr__, self)
        check.text("SolverStats.status", self.status)
        set_("iterations", check.integer("SolverStats.iterations", self.iterations, low=0))
        set_("wall_time_s", check.real("SolverStats.wall_time_s", self.wall_time_s, low=0.0))
        set_("objective", check.real("SolverStats.objective", self.objective))
        name, value = "max_constraint_violation", self.max_constraint_violation
        set_(name, check.real(f"SolverStats.{name}", value, low=0.0))


@dataclass(frozen=True, eq=False)
class Table(check.ExactEquality, Mapping[str, np.ndarray]):
    """Named arrays plus scalar attributes, e.g. a foot-placement table; reads as a mapping.

    Attributes:
        arrays: Named numeric arrays (safe names, any shape, bool/int/float dtype kept).
        attrs: Scalar attributes (str, bool, int, float) describing the arrays, e.g. units.
    """

    arrays: Mapping[str, np.ndarray]
    attrs: Mapping[str, check.ScalarValue] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = {
            check_name("Table.arrays", key): check.numeric_array(f"Table.arrays[{key!r}]", value)
            for key, value in self.arrays.items()
        }
        attrs = {
            check_name("Table.attrs", key): check.scalar(f"Table.attrs[{key!r}]", value)
            for key, value in self.attrs.items()
        }
        object.__setattr__(self, "arrays", check.frozen(arrays))
        object.__setattr__(self, "attrs", check.frozen(attrs))

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.arrays)

    def __len__(self) -> int:
        return len(self.arrays)


@dataclass(frozen=True, eq=False)
class GaitRecord(check.ExactEquality):
    """One periodic gait at one (incline, speed) operating point.

    Attributes:
        gait_id: Safe HDF5 name, see :func:`~gaitlib.library.schema.default_gait_id`.
        incline_deg: Ground incline, positive uphill, in [-90, 90] [deg].
        speed_mps: Average forward speed [m/s].
        step_duration_s: Duration of one step (one domain) [s], > 0.
        bezier_degree: Degree of the output polynomials, >= 1.
        phase: What the phase variable is computed from (a :class:`Phase` or its value).
        friction_coefficient: Coulomb friction coefficient of the contact constraints, > 0.
        domains: The domains in time order.
        solver: How the optimization ended.
        verification: ``"verified"`` (bool) and ``"max_dynamics_residual"`` (>= 0, or NaN if
            not computed) plus further named floats (NaN and infinities allowed) or bools
            reported by the verifier.
        settings: Free-form settings of the generating run: str, bool, int, float or numeric
            arrays under safe names (flatten nested settings into dotted keys).
        tables: Named :class:`Table` objects; a plain mapping of arrays is converted.
    """

    gait_id: str
    incline_deg: float
    speed_mps: float
    step_duration_s: float
    bezier_degree: int
    phase: Phase
    friction_coefficient: float
    domains: tuple[DomainRecord, ...]
    solver: SolverStats
    verification: Mapping[str, float | bool]
    settings: Mapping[str, object] = field(default_factory=dict)
    tables: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = partial(object.__setattr__, self)
        check_name("GaitRecord.gait_id", self.gait_id)
        set_(
            "incline_deg", check.real("GaitRecord.incline_deg", self.incline_deg, low=-90, high=90)
        )
        set_("speed_mps", check.real("GaitRecord.speed_mps", self.speed_mps))
        set_("step_duration_s", check.positive("GaitRecord.step_duration_s", self.step_duration_s))
        set_("bezier_degree", check.integer("GaitRecord.bezier_degree", self.bezier_degree, low=1))
        set_("phase", check.choice("GaitRecord.phase", self.phase, Phase))
        mu = check.positive("GaitRecord.friction_coefficient", self.friction_coefficient)
        set_("friction_coefficient", mu)
        if not isinstance(self.solver, SolverStats):
            raise ConfigError("GaitRecord.solver", type(self.solver).__name__, "a SolverStats")
        set_("domains", self._checked_domains())
        set_("verification", check.frozen(_checked_verification(self.verification)))
        settings = {
            check_name("GaitRecord.settings", key): check.setting(
                f"GaitRecord.settings[{key!r}]", value
            )
            for key, value in self.settings.items()
        }
        set_("settings", check.frozen(settings))
        tables = {
            check_name("GaitRecord.tables", name): value
            if isinstance(value, Table)
            else Table(value)
            for name, value in self.tables.items()
        }
        set_("tables", check.frozen(tables))

    def _checked_domains(self) -> tuple[DomainRecord, ...]:
        domains = tuple(self.domains)
        if not domains or not all(isinstance(d, DomainRecord) for d in domains):
            found = [type(d).__name__ for d in domains]
            raise ConfigError("GaitRecord.domains", found, "a non-empty tuple of DomainRecord")
        for k, domain in enumerate(domains):
            if domain.bezier_degree != self.bezier_degree:
                raise ConfigError(
                    f"GaitRecord.domains[{k}].alpha.shape",
                    domain.alpha.shape,
                    f"(n_outputs, bezier_degree + 1) = (n_outputs, {self.bezier_degree + 1})",
                )
            for size in ("nq", "n_actuators", "n_outputs"):
                found, wanted = getattr(domain, size), getattr(domains[0], size)
                if found != wanted:
                    raise ConfigError(f"GaitRecord.domains[{k}].{size}", found, f"{wanted}")
            if k > 0 and domain.t[0] < domains[k - 1].t[-1] - POINT_TOLERANCE:
                raise ConfigError(
                    f"GaitRecord.domains[{k}].t[0]",
                    float(domain.t[0]),
                    f">= domains[{k - 1}].t[-1] = {domains[k - 1].t[-1]:g} (time order)",
                )
        return domains

    @property
    def point(self) -> tuple[float, float]:
        """The operating point ``(incline_deg, speed_mps)``."""
        return (self.incline_deg, self.speed_mps)

    @property
    def verified(self) -> bool:
        """Whether an independent verifier accepted the gait."""
        return bool(self.verification[VERIFIED])

    def with_table(
        self,
        name: str,
        arrays: Mapping[str, np.ndarray],
        attrs: Mapping[str, check.ScalarValue] | None = None,
    ) -> GaitRecord:
        """Returns a copy with the table ``name`` added or replaced."""
        return replace(self, tables={**self.tables, name: Table(arrays, attrs or {})})


def _checked_verification(verification: Mapping[str, object]) -> dict[str, float | bool]:
    name = "GaitRecord.verification"
    required = (VERIFIED, MAX_DYNAMICS_RESIDUAL)
    if not isinstance(verification, Mapping) or any(key not in verification for key in required):
        raise ConfigError(name, verification, f"a mapping with entries {required}")
    if not isinstance(verification[VERIFIED], bool | np.bool_):
        raise ConfigError(f"{name}[{VERIFIED!r}]", verification[VERIFIED], "a bool")
    checked: dict[str, float | bool] = {}
    for key, value in verification.items():
        check_name(name, key)
        if isinstance(value, bool | np.bool_):
            checked[key] = bool(value)
        elif key == MAX_DYNAMICS_RESIDUAL:
            checked[key] = check.non_negative_or_nan(f"{name}[{key!r}]", value)
        else:
            checked[key] = check.any_float(f"{name}[{key!r}]", value)
    if isinstance(checked[MAX_DYNAMICS_RESIDUAL], bool):
        raise ConfigError(f"{name}[{MAX_DYNAMICS_RESIDUAL!r}]", True, "a float >= 0 or NaN")
    return checked


def check_gait_matches_model(model: ModelInfo, gait: GaitRecord) -> None:
    """Checks that the array widths of ``gait`` match ``model``.

    Raises:
        ConfigError: ``q``, ``tau`` or ``alpha`` has a width the model does not have.
    """
    wanted = {
        "nq": (model.nq, "7 + len(joint_names)"),
        "n_actuators": (len(model.actuator_names), "len(actuator_names)"),
        "n_outputs": (len(model.output_names), "len(output_names)"),
    }
    for k, domain in enumerate(gait.domains):
        for size, (value, rule) in wanted.items():
            if getattr(domain, size) != value:
                where = f"{gait.gait_id}.domains[{k}].{size}"
                raise ConfigError(where, getattr(domain, size), f"{rule} = {value} of the model")


def check_library_gaits(model: ModelInfo, gaits: Sequence[GaitRecord]) -> None:
    """Checks gaits destined for one library: distinct ids, distinct points, matching model.

    Raises:
        ConfigError: Two gaits share an id or an (incline, speed) point, or a gait does not
            match ``model``.
    """
    seen: dict[str, GaitRecord] = {}
    for gait in gaits:
        if not isinstance(gait, GaitRecord):
            raise ConfigError("gaits", type(gait).__name__, "GaitRecord items")
        if gait.gait_id in seen:
            raise ConfigError("gaits", gait.gait_id, "distinct gait ids")
        check_gait_matches_model(model, gait)
        for other in seen.values():
            if np.all(np.abs(np.subtract(gait.point, other.point)) <= POINT_TOLERANCE):
                raise ConfigError(
                    "gaits",
                    f"{other.gait_id} and {gait.gait_id} both at {gait.point}",
                    "one gait per (incline_deg, speed_mps) point",
                )
        seen[gait.gait_id] = gait
