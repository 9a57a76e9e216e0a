"""Leg numbering of the hybrid manipulator and the thesis design's circles.

Legs v = 1, 3, 5 sit at the inner radius and are driven by the rotary motors 1, 2, 3; legs
v = 2, 4, 6 sit at the outer radius and are driven by the pistons 1, 2, 3.  Leg pairs (1, 2),
(3, 4), (5, 6) share the branch angles 90, 210 and 330 degrees.  Arrays over legs are indexed
0..5 for v = 1..6; actuator vectors hold the motors 1..3, then the pistons 1..3.
"""

from __future__ import annotations

import numpy as np

#: Branch angle beta_v of each leg v = 1..6 (radians).
BRANCH_ANGLES = np.radians([90.0, 90.0, 210.0, 210.0, 330.0, 330.0])
#: Indices (0-based) of the motor legs 1, 3, 5 and of the piston legs 2, 4, 6.
MOTOR_LEGS = np.array([0, 2, 4])
PISTON_LEGS = np.array([1, 3, 5])
#: Names of the six actuators in the order of an actuator vector (motors, then pistons).
ACTUATOR_NAMES = ("Motor 1", "Motor 2", "Motor 3", "Piston 1", "Piston 2", "Piston 3")
#: Leg index (0-based) driven by each actuator of an actuator vector.
ACTUATOR_LEGS = np.concatenate([MOTOR_LEGS, PISTON_LEGS])

_COS = np.cos(BRANCH_ANGLES)
_SIN = np.sin(BRANCH_ANGLES)
#: Unit radial axis (c_v, s_v, 0) of every leg, shape (6, 3): the thesis's first U-joint axes.
RADIAL_AXES = np.stack([_COS, _SIN, np.zeros(6)], axis=1)


def ring_points(inner: float, outer: float) -> np.ndarray:
    """Points r_v (c_v, s_v, 0) on the two circles of the thesis design, shape (6, 3)."""
    radii = np.array([inner, outer, inner, outer, inner, outer])
    return RADIAL_AXES * radii[:, None]
