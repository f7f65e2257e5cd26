"""The one rounding rule of both links: half away from zero, as C's ``round()``."""

from __future__ import annotations

import math

__all__ = ["round_half_away"]


def round_half_away(x: float) -> int:
    """Round to the nearest integer, halves away from zero: C's ``round()``, exactly."""
    t = math.trunc(x)
    if abs(x - t) >= 0.5:  # x - trunc(x) is exact in binary floating point
        t += 1 if x > 0 else -1
    return int(t)
