"""The inputs of a workspace box: a grid of ``Points per axis``³ positions on a cube of
``Box size`` about the current position (the Tolerances tab's task, a design task's
workspace)."""

from __future__ import annotations

import math


class BoxInputs:
    """``Box size (mm)`` and ``Points per axis`` boxes, added to the GUI folder being built.

    Parameters
    ----------
    gui : viser GUI API
    size : float
        Initial edge of the cube (mm).
    points : int
        Initial grid points along each edge; ``most`` is the largest accepted.
    hint : str
        Hint of the points box.
    """

    def __init__(self, gui, size: float, points: int, most: int, hint: str):
        self.most = most
        self.size = gui.add_number(
            "Box size (mm)", size, min=0.0, step=10.0, hint="edge of the cube"
        )
        self.points = gui.add_number("Points per axis", points, min=1, max=most, step=1, hint=hint)

    def values(self) -> tuple[float, int]:
        """(edge in mm, points per axis); ValueError naming the box whose value is not valid."""
        size, points = float(self.size.value), self.points.value
        if not (math.isfinite(size) and size >= 0):
            raise ValueError(f"Box size must be a finite number >= 0 mm, got {size:g}")
        if not (float(points).is_integer() and 1 <= points <= self.most):
            raise ValueError(
                f"Points per axis must be a whole number in 1..{self.most}, got {points!r}"
            )
        return size, int(points)
