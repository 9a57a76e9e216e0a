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


#: Rounds a latency benchmark's samples are split into, in order.
ROUNDS = 5


def best_round_median(values, rounds: int = ROUNDS) -> float:
    """The smallest of the medians of ``values`` taken in ``rounds`` consecutive rounds.

    The other work sharing this machine's two cores comes and goes within seconds, and
    only ever slows a round down: the best round is what the code costs on the quiet
    machine, the overall median what it cost in this run.
    """
    return float(min(np.median(part) for part in np.array_split(np.asarray(values), rounds)))


def pose_box(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (6,) of the random benchmark poses: a box around the reset pose."""
    s = design.stroke
    hi = np.array([0.3 * s, 0.3 * s, 1.3 * s, 0.35, 0.35, 0.8])
    lo = -hi
    lo[2] = 0.7 * s
    return lo, hi
