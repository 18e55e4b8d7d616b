"""The errors of building gaits into library files (importable without the optimizer)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from gaitlib.errors import GaitlibError

if TYPE_CHECKING:
    from gaitlib.verification import VerificationReport


class UnverifiedGaitError(GaitlibError):
    """A gait failed its independent verification and is not exported.

    Attributes:
        failures: The failed checks.
    """

    def __init__(self, report: VerificationReport) -> None:
        self.failures = report.failures()
        names = ", ".join(f"{c.name} = {c.value:.3g} (limit {c.limit:.3g})" for c in self.failures)
        super().__init__(f"the gait failed verification and was not written: {names}")
