"""Checked arguments shared by the analyses: orientations, positions, counts, progress."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..model.design import Design

#: A progress callback: called with (done, total).
Progress = Callable[[int, int], None]


def orientation_arg(orientation) -> np.ndarray:
    """(roll, pitch, yaw) as an array (3,); ValueError unless 3 finite angles."""
    rpy = np.asarray(orientation, dtype=float)
    if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
        raise ValueError(
            f"orientation must be 3 finite angles (roll, pitch, yaw), got {orientation!r}"
        )
    return rpy


def position_arg(design: Design, position) -> np.ndarray:
    """A position (3,); None is the reset position (0, 0, stroke)."""
    if position is None:
        return design.reset_pose[:3]
    pos = np.asarray(position, dtype=float)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise ValueError(f"position must be 3 finite coordinates, got {position!r}")
    return pos


def count_arg(name: str, value, minimum: int, maximum: int | None = None) -> int:
    """An integer in [``minimum``, ``maximum``] (not a bool); ValueError naming ``name``
    otherwise."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < minimum
        or (maximum is not None and value > maximum)
    ):
        bound = f">= {minimum}" if maximum is None else f"from {minimum} to {maximum:,}"
        raise ValueError(f"{name} must be an integer {bound}, got {value!r}")
    return int(value)
