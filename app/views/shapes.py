"""The enlargement of a small ellipsoid (an accuracy or compliance ellipsoid) to a visible
size."""

from __future__ import annotations

import math


def exaggeration(largest: float, target: float) -> float:
    """The largest factor of the 1-2-5 series (..., 0.5, 1, 2, 5, 10, ...) that keeps
    ``factor * largest`` at or below ``target`` (both positive)."""
    raw = target / largest
    decade = 10.0 ** math.floor(math.log10(raw))
    return next(m * decade for m in (5.0, 2.0, 1.0) if m * decade <= raw * (1 + 1e-12))
