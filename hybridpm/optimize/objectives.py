"""The objectives a task may choose: a registry of name -> how to compute it, direction.

Each :class:`Objective` has a *reference*: its value (and the task pose that gives it) for
one design, from a :class:`~hybridpm.optimize.check.DesignCheck`, i.e. the ordinary core
functions.  Objectives the batch evaluation of :mod:`hybridpm.optimize.batch` knows also
name their *fast* measure there; the others are computed design by design through the
reference, so a new objective is one entry in :data:`OBJECTIVES`, e.g.::

    Objective("volume", "max", "m^3", "workspace volume", lambda c: (c.volume, None))
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.units import length_scale
from .check import DesignCheck


@dataclass(frozen=True)
class Objective:
    """One objective.

    Attributes
    ----------
    name : str
        Its name in task files.
    direction : str
        ``"min"`` or ``"max"``.
    unit, label : str
        For tables and plots.
    reference : callable(DesignCheck) -> (value, pose index or None)
        The value by the ordinary core functions, with the task pose where it is attained
        (None for a property of the design alone).
    fast : str or None
        Name of the batch measure that gives the same value (see
        :data:`hybridpm.optimize.batch.MEASURES`), None to use ``reference``.
    """

    name: str
    direction: str
    unit: str
    label: str
    reference: Callable[[DesignCheck], tuple[float, int | None]]
    fast: str | None = None

    def __post_init__(self) -> None:
        if self.direction not in ("min", "max"):
            raise ValueError(f"direction must be 'min' or 'max', got {self.direction!r}")

    @property
    def sign(self) -> float:
        """+1 to minimise, -1 to maximise: the search minimises sign * value."""
        return 1.0 if self.direction == "min" else -1.0


def worst_of(values: np.ndarray, direction: str) -> tuple[float, int]:
    """The worst of per-pose values (the largest for ``"max"``) and its index."""
    index = int(np.argmax(values) if direction == "max" else np.argmin(values))
    return float(values[index]), index


def _footprint(check: DesignCheck) -> tuple[float, None]:
    base = check.design.base_points
    return float(np.max(np.hypot(base[:, 0], base[:, 1]))), None


def _peak(columns: slice) -> Callable[[DesignCheck], tuple[float, int]]:
    def peak(check: DesignCheck) -> tuple[float, int]:
        return worst_of(np.max(np.abs(check.efforts[:, columns]), axis=1), "max")

    return peak


def _stiffness(check: DesignCheck) -> tuple[float, int]:
    return worst_of(check.translational_stiffness * length_scale("mm"), "min")


def _orientation_error(check: DesignCheck) -> tuple[float, int]:
    value, index = worst_of(check.ellipsoid.orientation_axes[:, 0], "max")
    return math.degrees(value), index


#: The objectives by name.
OBJECTIVES: dict[str, Objective] = {
    o.name: o
    for o in (
        Objective("footprint", "min", "mm", "outer base radius", _footprint, "footprint"),
        Objective(
            "conditioning",
            "max",
            "",
            "worst inverse condition number",
            lambda c: worst_of(c.inverse_condition, "min"),
            "conditioning",
        ),
        Objective(
            "peak_torque", "min", "N m", "peak motor torque", _peak(slice(0, 3)), "peak_torque"
        ),
        Objective("peak_force", "min", "N", "peak piston force", _peak(slice(3, 6)), "peak_force"),
        Objective(
            "position_error",
            "min",
            "mm",
            "worst 1-sigma position error",
            lambda c: worst_of(c.ellipsoid.position_axes[:, 0], "max"),
            "position_error",
        ),
        Objective(
            "orientation_error",
            "min",
            "deg",
            "worst 1-sigma orientation error",
            _orientation_error,
            "orientation_error",
        ),
        Objective(
            "stiffness",
            "max",
            "N/mm",
            "weakest translational stiffness",
            _stiffness,
            "stiffness",
        ),
        Objective(
            "workspace_volume",
            "max",
            "m^3",
            "constant-orientation workspace volume",
            lambda c: (c.volume, None),
        ),
    )
}
