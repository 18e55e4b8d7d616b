"""One domain of a gait: a continuous phase with one stance foot (``/gaits/<id>/domains/<k>``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from gaitlib.errors import ConfigError
from gaitlib.library import _checks as check
from gaitlib.library.schema import (
    BASE_NQ,
    DOMAIN_DATASETS,
    QUATERNION_NORM_TOLERANCE,
    QUATERNION_SLICE,
    WRENCH_SIZE,
    check_path_name,
)
from gaitlib.side import Side

Stance = Side
"""Which foot is on the ground during a domain (the package's :class:`~gaitlib.side.Side`)."""


@dataclass(frozen=True, eq=False)
class DomainRecord(check.ExactEquality):
    """One continuous phase of a gait (one stance foot), sampled at N instants.

    Attributes:
        stance: The foot on the ground (a :class:`Stance` or its string value).
        contact_frame: Name of the stance-foot contact frame in the model.
        t: Sample times since the start of the gait, strictly increasing, shape ``(N,)`` [s].
        q: Configurations, shape ``(N, nq)``: base position in world [m], base orientation
            quaternion (x, y, z, w) base-to-world, joint positions [rad].
        v: Velocities, shape ``(N, nv)``: base linear [m/s] then angular [rad/s] velocity in
            the base frame (Pinocchio convention), joint velocities [rad/s].
        a: Accelerations, shape ``(N, nv)``, same layout as ``v`` [m/s², rad/s²].
        tau: Actuator torques, shape ``(N, n_actuators)`` [N·m].
        wrench: Contact wrench on the foot, force [N] then moment [N·m] about the contact
            frame origin, both in the contact frame's axes, shape ``(N, 6)``.
        alpha: Bézier coefficients of the outputs, shape ``(n_outputs, degree + 1)``.
        extras: Further named numeric arrays such as ``"alip/L"``; names are ``/``-separated
            safe names whose first segment is not a required dataset name.
    """

    stance: Stance
    contact_frame: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    wrench: np.ndarray
    alpha: np.ndarray
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "stance", check.choice("DomainRecord.stance", self.stance, Stance))
        check.text("DomainRecord.contact_frame", self.contact_frame)
        for name in DOMAIN_DATASETS:
            ndim = 1 if name == "t" else 2
            set_(self, name, check.float_array(f"DomainRecord.{name}", getattr(self, name), ndim))
        n, nq = self.t.shape[0], self.q.shape[1]
        if n < 2 or np.any(np.diff(self.t) <= 0.0):
            raise ConfigError("DomainRecord.t", self.t.shape, "N >= 2 strictly increasing times")
        if nq < BASE_NQ:
            raise ConfigError("DomainRecord.q.shape", self.q.shape, f"(N, nq) with nq >= {BASE_NQ}")
        expected = {
            "q": ((n, nq), "(N, nq)"),
            "v": ((n, nq - 1), "(N, nv) with nv = nq - 1"),
            "a": ((n, nq - 1), "(N, nv) with nv = nq - 1"),
            "tau": ((n, self.tau.shape[1]), "(N, n_actuators)"),
            "wrench": ((n, WRENCH_SIZE), "(N, 6)"),
        }
        for name, (shape, rule) in expected.items():
            found = getattr(self, name).shape
            if found != shape:
                raise ConfigError(f"DomainRecord.{name}.shape", found, f"{rule} = {shape}")
        norms = np.linalg.norm(self.q[:, QUATERNION_SLICE], axis=1)
        worst = float(np.max(np.abs(norms - 1.0)))
        if worst > QUATERNION_NORM_TOLERANCE:
            raise ConfigError(
                "DomainRecord.q[:, 3:7]",
                f"quaternion norm off by {worst:.3g}",
                f"unit quaternions (x, y, z, w) within {QUATERNION_NORM_TOLERANCE:g}",
            )
        if self.alpha.shape[0] < 1 or self.alpha.shape[1] < 2:
            raise ConfigError(
                "DomainRecord.alpha.shape", self.alpha.shape, "(n_outputs >= 1, degree + 1 >= 2)"
            )
        set_(self, "extras", check.frozen(checked_extras(self.extras)))

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return self.t.shape[0]

    @property
    def nq(self) -> int:
        """Width of ``q``."""
        return self.q.shape[1]

    @property
    def n_actuators(self) -> int:
        """Width of ``tau``."""
        return self.tau.shape[1]

    @property
    def n_outputs(self) -> int:
        """Rows of ``alpha``."""
        return self.alpha.shape[0]

    @property
    def bezier_degree(self) -> int:
        """Degree of the Bézier polynomials, ``alpha.shape[1] - 1``."""
        return self.alpha.shape[1] - 1

    def with_extras(self, extras: Mapping[str, np.ndarray]) -> DomainRecord:
        """Returns a copy with ``extras`` added, replacing arrays of the same name."""
        return replace(self, extras={**self.extras, **extras})


def checked_extras(extras: Mapping[str, object]) -> dict[str, np.ndarray]:
    """Validates domain extras: names, numeric arrays, no name doubling as a group of another.

    Raises:
        ConfigError: A name is unsafe, starts with a required dataset name, or is a prefix
            group of another name; or a value is not a numeric array.
    """
    checked = {}
    for name, value in extras.items():
        check_path_name("DomainRecord.extras", name)
        if name.split("/")[0] in DOMAIN_DATASETS:
            allowed = f"a name whose first segment is none of {DOMAIN_DATASETS}"
            raise ConfigError("DomainRecord.extras", name, allowed)
        checked[name] = check.numeric_array(f"DomainRecord.extras[{name!r}]", value)
    for name in checked:
        if any(other.startswith(name + "/") for other in checked):
            allowed = "names that are not also the group of another name"
            raise ConfigError("DomainRecord.extras", name, allowed)
    return checked
