"""The optimizer's errors (importable without CasADi, e.g. by a build that reports failures)."""

from __future__ import annotations

from gaitlib.errors import GaitlibError


class GaitSolveError(GaitlibError):
    """IPOPT did not converge.

    Attributes:
        status: IPOPT's return status.
        worst_group: Constraint group with the largest violation at the last iterate.
        worst_violation: That violation.
        iterations: Iterations done.
    """

    def __init__(self, status: str, worst_group: str, worst_violation: float, iterations: int):
        self.status = status
        self.worst_group = worst_group
        self.worst_violation = worst_violation
        self.iterations = iterations
        super().__init__(
            f"IPOPT stopped with status {status} after {iterations} iterations; the largest "
            f"constraint violation is {worst_violation:.2e} in group '{worst_group}'. Try a warm "
            "start from a nearby gait (--warm-start), more nodes, or looser bounds on that group"
        )
