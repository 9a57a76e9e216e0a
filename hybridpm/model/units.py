"""Units at the boundary: SI for statics and dynamics, degrees for people.

The core works in radians and in the length unit of the design's radii.  Two conversions
leave that system, and both live here:

- **SI** (metres): statics and dynamics convert the design (its SI twin,
  :func:`si_design`) and the linear parts of poses, twists and their rates
  (:func:`si_linear`), so every Jacobian they use maps rad/s and m/s to m/s and rad/s.
- **Display** (degrees): the app, the command line and the ``.ikd`` format show angles in
  degrees and lengths in the design unit (millimetres in the app).  Poses are
  (x, y, z, roll, pitch, yaw) and actuator vectors (motors 1-3, pistons 1-3); the helpers
  below convert whole vectors or one entry, so no caller tests which entry is an angle.
"""

from __future__ import annotations

import math

import numpy as np

from .design import Design

#: Named length units and their size in metres.
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
#: The default length unit of a design: millimetres, as in iMIDAS.
DEFAULT_LENGTH_UNIT = 1e-3

#: Display units of the pose entries and of the actuator entries (app and files in mm).
POSE_UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")
ACTUATOR_UNITS = ("deg", "deg", "deg", "mm", "mm", "mm")
#: Which entries are angles, for poses (the last three) and actuators (the first three).
POSE_ANGLES = np.array([False, False, False, True, True, True])
ACTUATOR_ANGLES = POSE_ANGLES[::-1].copy()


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
    """The same design with every length expressed in metres (kept with its derived data)."""
    return design.derived.si_twin(design, length_scale(length_unit))


def si_linear(values, length_unit: float | str = DEFAULT_LENGTH_UNIT) -> np.ndarray:
    """Poses, pose rates, twists or twist rates (..., 6) with their linear part in metres.

    The first three components are multiplied by the length scale; the angular ones are kept.
    """
    out = np.array(values, dtype=float)
    out[..., :3] *= length_scale(length_unit)
    return out


# The angle entries as slices: cheaper than boolean masks on the app's per-pose path.
_POSE_ANGLES, _ACTUATOR_ANGLES = slice(3, 6), slice(0, 3)


def _converted(values, angles, convert) -> np.ndarray:
    out = np.array(values, dtype=float)
    out[..., angles] = convert(out[..., angles])
    return out


def flagged_to_display(values, angles) -> np.ndarray:
    """Values (..., n) with the entries where ``angles`` (n,) is True in degrees."""
    return _converted(values, np.asarray(angles, dtype=bool), np.degrees)


def flagged_from_display(values, angles) -> np.ndarray:
    """Values (..., n) from values whose entries where ``angles`` is True are degrees."""
    return _converted(values, np.asarray(angles, dtype=bool), np.radians)


def pose_to_display(poses) -> np.ndarray:
    """Poses (..., 6) with roll, pitch, yaw in degrees (lengths unchanged)."""
    return _converted(poses, _POSE_ANGLES, np.degrees)


def pose_from_display(values) -> np.ndarray:
    """Poses (..., 6) from values with roll, pitch, yaw in degrees."""
    return _converted(values, _POSE_ANGLES, np.radians)


def actuators_to_display(actuators) -> np.ndarray:
    """Actuator vectors (..., 6) with the motors in degrees (pistons unchanged)."""
    return _converted(actuators, _ACTUATOR_ANGLES, np.degrees)


def actuators_from_display(values) -> np.ndarray:
    """Actuator vectors (..., 6) from values with the motors in degrees."""
    return _converted(values, _ACTUATOR_ANGLES, np.radians)


def actuator_to_display(k: int, value: float) -> float:
    """Actuator ``k`` (0..5) as shown: a motor angle (rad) in degrees, a piston unchanged."""
    return math.degrees(value) if ACTUATOR_ANGLES[k] else float(value)


def actuator_from_display(k: int, value: float) -> float:
    """Actuator ``k`` (0..5) from its shown value (degrees for a motor)."""
    return math.radians(value) if ACTUATOR_ANGLES[k] else float(value)
