"""Smooth random motions through reachable poses (the app's demonstration)."""

from __future__ import annotations

import numpy as np

from ..model.design import Design
from .inverse import reachability
from .jacobian import conditioning

#: Smallest inverse condition number a demonstration pose may have.
MIN_CONDITIONING = 0.05


def demo_box(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (6,) of the demonstration targets around the reset pose (mm and radians)."""
    s = design.stroke
    r = design.outer_radius
    hi = np.array([0.25 * r, 0.25 * r, 1.25 * s, np.radians(12), np.radians(12), np.radians(35)])
    lo = -hi
    lo[2] = 0.75 * s
    return lo, hi


def quintic_blend(n: int) -> np.ndarray:
    """Weights (n,) from 0 to 1 with zero velocity and acceleration at both ends."""
    t = np.linspace(0.0, 1.0, n)
    return t**3 * (10 - 15 * t + 6 * t**2)


def safe_poses(design: Design, poses: np.ndarray) -> np.ndarray:
    """True (N,) where poses are inside every limit and away from singularities."""
    ok = reachability(design, poses).ok
    if ok.any():
        ok[ok] = conditioning(design, poses[ok])[0] >= MIN_CONDITIONING
    return ok


def random_segment(
    design: Design,
    start: np.ndarray,
    rng: np.random.Generator,
    rate: float = 30.0,
    tries: int = 60,
) -> np.ndarray:
    """A smooth path (M, 6) from ``start`` to a random reachable target, sampled at ``rate`` Hz.

    Every sample of the path is checked; targets whose path leaves the limits or nears a
    singularity are drawn again, closer to ``start`` each time.  Returns a path of one
    sample (``start`` itself) if no target works.
    """
    lo, hi = demo_box(design)
    span = hi - lo
    for attempt in range(tries):
        shrink = 1.0 - attempt / tries
        target = np.clip(start + shrink * rng.uniform(-0.5, 0.5, 6) * span, lo, hi)
        # About 1 s per 0.2 r_b of travel or 20 degrees of turn, and at least a second.
        travel = np.max(
            np.abs(target - start)
            / np.concatenate([[0.2 * design.outer_radius] * 3, [np.radians(20)] * 3])
        )
        n = int(rate * max(1.0, travel)) + 1
        path = start + quintic_blend(n)[:, None] * (target - start)
        if safe_poses(design, path).all():
            return path
    return start[None].copy()
