"""Compare generated text files that may differ in the last digits of their numbers.

The model files are written from floating-point sums and products whose last bits depend on
the NumPy / BLAS build: regenerated with numpy 2.4.6, two inertia entries of cassie.urdf moved
from 1.05212630941e-07 to 1.05212630969e-07 (2.8e-17 absolute). The text around the numbers
must be identical; the numbers must agree to ``rel`` (relative to the largest magnitude in the
file, so that a tiny entry computed as a difference of large ones is held to that scale).
"""

from __future__ import annotations

import math
import re

NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def assert_same_up_to_rounding(
    generated: str, shipped: str, rel: float = 1e-12, skip: str | None = None, name: str = ""
) -> None:
    """Raise AssertionError naming the first difference beyond rounding.

    Args:
        generated, shipped: The two texts.
        rel: Allowed difference of each number, relative to the largest |number| in ``shipped``.
        skip: Lines matching this regular expression are left out of both (e.g. a hash of
            the other file, which any last-digit change alters).
        name: For the messages.
    """
    if skip is not None:
        pattern = re.compile(skip)
        generated = "\n".join(line for line in generated.splitlines() if not pattern.search(line))
        shipped = "\n".join(line for line in shipped.splitlines() if not pattern.search(line))
    text_g, text_s = NUMBER.split(generated), NUMBER.split(shipped)
    assert text_g == text_s, f"{name}: the text around the numbers differs"
    values_g = [float(x) for x in NUMBER.findall(generated)]
    values_s = [float(x) for x in NUMBER.findall(shipped)]
    scale = max((abs(v) for v in values_s if math.isfinite(v)), default=1.0)
    for k, (a, b) in enumerate(zip(values_g, values_s, strict=True)):
        if a == b:  # also the same infinity
            continue
        assert abs(a - b) <= rel * scale, f"{name}: number {k} is {a!r}, shipped {b!r}"
