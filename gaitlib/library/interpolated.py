"""Gaits at arbitrary (incline, speed) points, blended from stored ones: :func:`gait_at`.

What is blended, with the weights of :func:`~gaitlib.library.interpolation.stencil`:

- ``alpha`` of every domain and ``step_duration_s``: always (weighted sums);
- the samples ``t, q, v, a, tau, wrench`` of a domain: when every source has the same shapes,
  else they are left out (``None``); the base quaternions are sign-aligned to the first source
  before the sum and renormalised after it;
- domain extras and table arrays: float arrays present in every source with one shape are
  blended, other arrays are kept only when identical in every source;
- ``friction_coefficient``: the smallest of the sources (the conservative choice).

The sources must share the phase, the Bézier degree, the number of domains and, per domain,
the stance, the contact frame and the ``alpha`` shape. An interpolated gait is never verified.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from gaitlib.library import _checks as check
from gaitlib.library.domain import DomainRecord, Stance
from gaitlib.library.errors import IncompatibleGaitsError
from gaitlib.library.interpolation import InterpolationMethod, Stencil, stencil
from gaitlib.library.records import GaitRecord, Phase, Table
from gaitlib.library.schema import QUATERNION_SLICE, SAMPLE_DATASETS


@dataclass(frozen=True, eq=False)
class InterpolatedDomain(check.ExactEquality):
    """A domain of an :class:`InterpolatedGait`; samples are ``None`` when not blendable.

    Attributes have the meaning and units of :class:`~gaitlib.library.domain.DomainRecord`.
    """

    stance: Stance
    contact_frame: str
    alpha: np.ndarray
    t: np.ndarray | None = None
    q: np.ndarray | None = None
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    tau: np.ndarray | None = None
    wrench: np.ndarray | None = None
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_record(cls, domain: DomainRecord) -> InterpolatedDomain:
        """The stored domain as it is."""
        samples = {name: getattr(domain, name) for name in SAMPLE_DATASETS}
        return cls(
            domain.stance, domain.contact_frame, domain.alpha, extras=domain.extras, **samples
        )

    @property
    def has_samples(self) -> bool:
        """Whether the sample arrays ``t, q, v, a, tau, wrench`` are available."""
        return self.t is not None

    @property
    def bezier_degree(self) -> int:
        """Degree of the Bézier polynomials."""
        return self.alpha.shape[1] - 1


@dataclass(frozen=True, eq=False)
class InterpolatedGait(check.ExactEquality):
    """A gait for one (incline, speed) point, stored or blended from stored gaits.

    Attributes:
        incline_deg: Incline the gait is for, after clamping [deg].
        speed_mps: Speed the gait is for, after clamping [m/s].
        requested_incline_deg: Incline that was asked for [deg].
        requested_speed_mps: Speed that was asked for [m/s].
        clamped: Whether the request was outside the library and moved to the nearest point.
        method: How the weights were found (``EXACT`` when a stored gait is returned).
        source_ids: Ids of the stored gaits blended.
        weights: Their weights, non-negative, summing to 1.
        step_duration_s: Duration of one step [s].
        bezier_degree: Degree of the output polynomials.
        phase: What the phase variable is computed from.
        friction_coefficient: Smallest friction coefficient of the sources.
        domains: The domains in time order.
        verified: True only for a stored gait that was verified; blends are never verified.
        tables: Tables blended like domain extras (the stored ones for an exact match).
    """

    incline_deg: float
    speed_mps: float
    requested_incline_deg: float
    requested_speed_mps: float
    clamped: bool
    method: InterpolationMethod
    source_ids: tuple[str, ...]
    weights: np.ndarray
    step_duration_s: float
    bezier_degree: int
    phase: Phase
    friction_coefficient: float
    domains: tuple[InterpolatedDomain, ...]
    verified: bool
    tables: Mapping[str, Table] = field(default_factory=dict)

    @property
    def is_stored(self) -> bool:
        """Whether this is a stored gait rather than a blend."""
        return self.method is InterpolationMethod.EXACT


def gait_at(
    gaits: Sequence[GaitRecord], incline_deg: float, speed_mps: float, *, clamp: bool = False
) -> InterpolatedGait:
    """Returns the gait at (incline, speed): the stored one, or a blend of its neighbours.

    Args:
        gaits: Stored gaits with distinct (incline, speed) points.
        incline_deg: Requested incline [deg].
        speed_mps: Requested speed [m/s].
        clamp: Outside the library, use the nearest covered point instead of raising.

    Raises:
        OutsideLibraryRange: The point is not covered and ``clamp`` is false.
        IncompatibleGaitsError: The neighbouring gaits differ in structure.
    """
    gaits = tuple(gaits)
    points = np.array([gait.point for gait in gaits], dtype=np.float64).reshape(-1, 2)
    found = stencil(points, incline_deg, speed_mps, clamp=clamp)
    return blend_gaits([gaits[i] for i in found.indices], found, incline_deg, speed_mps)


def blend_gaits(
    sources: Sequence[GaitRecord],
    found: Stencil,
    requested_incline_deg: float,
    requested_speed_mps: float,
) -> InterpolatedGait:
    """Blends ``sources`` with the weights of ``found`` (see the module doc for what is blended).

    Raises:
        IncompatibleGaitsError: The sources differ in structure.
    """
    weights = found.weights
    ids = [gait.gait_id for gait in sources]
    _require_same(ids, "phase", [gait.phase for gait in sources])
    _require_same(ids, "bezier_degree", [gait.bezier_degree for gait in sources])
    _require_same(ids, "number of domains", [len(gait.domains) for gait in sources])
    if found.method is InterpolationMethod.EXACT:
        domains = tuple(InterpolatedDomain.from_record(d) for d in sources[0].domains)
        tables = sources[0].tables
    else:
        domains = tuple(
            _blend_domain(ids, k, [gait.domains[k] for gait in sources], weights)
            for k in range(len(sources[0].domains))
        )
        tables = _blend_tables([gait.tables for gait in sources], weights)
    return InterpolatedGait(
        incline_deg=found.incline_deg,
        speed_mps=found.speed_mps,
        requested_incline_deg=float(requested_incline_deg),
        requested_speed_mps=float(requested_speed_mps),
        clamped=found.clamped,
        method=found.method,
        source_ids=tuple(ids),
        weights=weights,
        step_duration_s=float(
            sum(w * g.step_duration_s for w, g in zip(weights, sources, strict=True))
        ),
        bezier_degree=sources[0].bezier_degree,
        phase=sources[0].phase,
        friction_coefficient=min(gait.friction_coefficient for gait in sources),
        domains=domains,
        verified=found.method is InterpolationMethod.EXACT and sources[0].verified,
        tables=check.frozen(tables),
    )


def _require_same(ids: Sequence[str], what: str, values: Sequence[object]) -> None:
    if any(value != values[0] for value in values):
        raise IncompatibleGaitsError(ids, what, values)


def _weighted(arrays: Sequence[np.ndarray], weights: np.ndarray) -> np.ndarray:
    total = sum(w * np.asarray(a, dtype=np.float64) for w, a in zip(weights, arrays, strict=True))
    result = np.array(total, dtype=np.float64)
    result.flags.writeable = False
    return result


def _blend_domain(
    ids: Sequence[str], k: int, domains: Sequence[DomainRecord], weights: np.ndarray
) -> InterpolatedDomain:
    _require_same(ids, f"domains[{k}].stance", [d.stance for d in domains])
    _require_same(ids, f"domains[{k}].contact_frame", [d.contact_frame for d in domains])
    _require_same(ids, f"domains[{k}].alpha.shape", [d.alpha.shape for d in domains])
    samples: dict[str, np.ndarray] = {}
    if all(
        getattr(d, n).shape == getattr(domains[0], n).shape
        for d in domains
        for n in SAMPLE_DATASETS
    ):
        samples = {n: _weighted([getattr(d, n) for d in domains], weights) for n in SAMPLE_DATASETS}
        samples["q"] = _blend_configurations([d.q for d in domains], weights)
    return InterpolatedDomain(
        stance=domains[0].stance,
        contact_frame=domains[0].contact_frame,
        alpha=_weighted([d.alpha for d in domains], weights),
        extras=check.frozen(_blend_named([d.extras for d in domains], weights)),
        **samples,
    )


def _blend_configurations(qs: Sequence[np.ndarray], weights: np.ndarray) -> np.ndarray:
    """Weighted sum of configurations with sign-aligned, renormalised base quaternions."""
    reference = qs[0][:, QUATERNION_SLICE]
    aligned = []
    for q in qs:
        q = np.array(q)
        sign = np.where(np.sum(q[:, QUATERNION_SLICE] * reference, axis=1) < 0.0, -1.0, 1.0)
        q[:, QUATERNION_SLICE] *= sign[:, np.newaxis]
        aligned.append(q)
    blended = np.array(_weighted(aligned, weights))
    quaternions = blended[:, QUATERNION_SLICE]
    blended[:, QUATERNION_SLICE] = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
    blended.flags.writeable = False
    return blended


def _blend_named(
    mappings: Sequence[Mapping[str, np.ndarray]], weights: np.ndarray
) -> dict[str, np.ndarray]:
    """Blends float arrays common to all mappings with one shape; keeps identical others."""
    blended = {}
    for name, first in mappings[0].items():
        arrays = [mapping.get(name) for mapping in mappings]
        if any(array is None or array.shape != first.shape for array in arrays):
            continue
        if all(array.dtype.kind == "f" for array in arrays):
            blended[name] = _weighted(arrays, weights)
        elif all(check.same(array, first) for array in arrays):
            blended[name] = first
    return blended


def _blend_tables(tables: Sequence[Mapping[str, Table]], weights: np.ndarray) -> dict[str, Table]:
    """Blends tables present in every source; attributes are kept when equal in all."""
    blended = {}
    for name, first in tables[0].items():
        if not all(name in source for source in tables):
            continue
        group = [source[name] for source in tables]
        attrs = {
            key: value
            for key, value in first.attrs.items()
            if all(key in t.attrs and check.same(t.attrs[key], value) for t in group)
        }
        blended[name] = Table(_blend_named([t.arrays for t in group], weights), attrs)
    return blended
