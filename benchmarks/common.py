"""Helpers shared by the benchmark scripts: timing and the random-pose box."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from hybridpm import Design


def best_of(fn: Callable[[], object], repeat: int = 3) -> float:
    """Shortest wall time (s) of ``repeat`` calls of ``fn``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def pose_box(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (6,) of the random benchmark poses: a box around the reset pose."""
    s = design.stroke
    hi = np.array([0.3 * s, 0.3 * s, 1.3 * s, 0.35, 0.35, 0.8])
    lo = -hi
    lo[2] = 0.7 * s
    return lo, hi
