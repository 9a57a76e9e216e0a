"""Dot and cross products of 3-vectors along the last axis, broadcasting like numpy, and
the quotient by a length that may be 0.

Written out by component: on large batches of 3-vectors they run several times faster than
``np.sum(a * b, axis=-1)`` and ``np.cross``, which dominate the inverse-dynamics cost.
"""

from __future__ import annotations

import numpy as np


def dot(a: np.ndarray, b: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """a . b over the last axis (length 3); keeps it as length 1 if ``keepdims``."""
    out = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]
    return out[..., None] if keepdims else out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (length 3)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def over_length(num: np.ndarray, length: np.ndarray) -> np.ndarray:
    """num / length (broadcast), NaN where ``length`` is not positive: a direction or an
    angle of a leg of zero length is undefined, and must not pass a limit check."""
    num, length = np.broadcast_arrays(np.asarray(num, dtype=float), length)
    return np.divide(num, length, out=np.full(num.shape, np.nan), where=length > 0)
