"""Conversion from the design's length unit to SI (metres) for statics and dynamics.

A design, its poses and its actuator lengths share one length unit (the app and the command
line use millimetres).  Statics and dynamics work in SI: they convert the design and the
linear parts of poses, twists and their rates with these helpers, so every Jacobian they use
maps rad/s and m/s to m/s and rad/s.
"""

from __future__ import annotations

import math

import numpy as np

from .design import Design

#: Named length units and their size in metres.
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
#: The default length unit of a design: millimetres, as in iMIDAS.
DEFAULT_LENGTH_UNIT = 1e-3


def length_scale(length_unit: float | str = DEFAULT_LENGTH_UNIT) -> float:
    """Metres per design length unit: a name of ``LENGTH_UNITS`` or a positive number."""
    if isinstance(length_unit, str):
        try:
            return LENGTH_UNITS[length_unit]
        except KeyError:
            names = ", ".join(LENGTH_UNITS)
            raise ValueError(f"unknown length unit {length_unit!r}; use one of {names}") from None
    if isinstance(length_unit, bool) or not isinstance(length_unit, (int, float, np.number)):
        raise ValueError(f"length_unit must be a unit name or a number, got {length_unit!r}")
    if not (math.isfinite(length_unit) and length_unit > 0):
        raise ValueError(f"length_unit must be positive and finite, got {length_unit!r}")
    return float(length_unit)


def si_design(design: Design, length_unit: float | str = DEFAULT_LENGTH_UNIT) -> Design:
    """The same design with every length expressed in metres."""
    s = length_scale(length_unit)
    key = ("si_design", s)
    # Kept with the design: a new Design is validated and builds its points again.
    if key not in design._cache:
        design._cache[key] = _scaled_design(design, s)
    return design._cache[key]


def _scaled_design(design: Design, s: float) -> Design:
    def scaled(value):
        return None if value is None else value * s

    return design.with_changes(
        inner_radius=design.inner_radius * s,
        outer_radius=design.outer_radius * s,
        stroke=design.stroke * s,
        platform_inner_radius=scaled(design.platform_inner_radius),
        platform_outer_radius=scaled(design.platform_outer_radius),
        piston_range=tuple(v * s for v in design.piston_range),
        leg_length_range=tuple(v * s for v in design.leg_length_range),
    )


def si_linear(values, length_unit: float | str = DEFAULT_LENGTH_UNIT) -> np.ndarray:
    """Poses, pose rates, twists or twist rates (..., 6) with their linear part in metres.

    The first three components are multiplied by the length scale; the angular ones are kept.
    """
    out = np.array(values, dtype=float)
    out[..., :3] *= length_scale(length_unit)
    return out
