"""Construction parameters of the hybrid manipulator and its anchor points.

Leg numbering follows the thesis: legs v = 1, 3, 5 sit at the inner radius and are driven
by the rotary motors 1, 2, 3; legs v = 2, 4, 6 sit at the outer radius and are driven by
the pistons 1, 2, 3.  Leg pairs (1, 2), (3, 4), (5, 6) share the branch angles 90, 210 and
330 degrees.  Arrays over legs are indexed 0..5 for v = 1..6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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
#: Unit radial axis (c_v, s_v, 0) of every leg, shape (6, 3).
RADIAL_AXES = np.stack([_COS, _SIN, np.zeros(6)], axis=1)
#: Unit tangential direction (s_v, -c_v, 0) of every leg, shape (6, 3).
TANGENT_AXES = np.stack([_SIN, -_COS, np.zeros(6)], axis=1)


def _ring(inner: float, outer: float) -> np.ndarray:
    radii = np.array([inner, outer, inner, outer, inner, outer])
    return RADIAL_AXES * radii[:, None]


@dataclass(frozen=True)
class Design:
    """Construction parameters of one manipulator (lengths in one unit, angles in radians).

    Parameters
    ----------
    inner_radius, outer_radius : float
        Base radii r_a of the motor legs and r_b of the piston legs; r_b > r_a > 0.
    stroke : float
        Maximum stroke S of the pistons; the reset pose is (0, 0, S, 0, 0, 0).
    platform_inner_radius, platform_outer_radius : float or None
        Radii of the platform anchors; None means equal to the base radii (thesis design).
    motor_range : (float, float)
        Allowed motor angle theta (radians); default 15 to 165 degrees, which keeps every
        motor leg above the base plane and away from its radial axis.
    piston_range : (float, float)
        Allowed piston length; default (0.5 S, 1.5 S): a travel equal to the stroke,
        centred on the reset length S.
    leg_length_range : (float, float) or None
        Allowed length of the passive sliding joint of the motor legs; None means the
        piston range (the same telescopic leg body).
    ujoint_range : (float, float)
        Allowed U-joint angle a24 between the radial axis and the leg; default 30 to 150
        degrees.
    sphere_cone : float
        Half-angle of the spherical-joint cone, measured between the leg and the platform
        normal; default 60 degrees.
    """

    inner_radius: float
    outer_radius: float
    stroke: float = 2000.0
    platform_inner_radius: float | None = None
    platform_outer_radius: float | None = None
    motor_range: tuple[float, float] = (math.radians(15.0), math.radians(165.0))
    piston_range: tuple[float, float] | None = None
    leg_length_range: tuple[float, float] | None = None
    ujoint_range: tuple[float, float] = (math.radians(30.0), math.radians(150.0))
    sphere_cone: float = math.radians(60.0)
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("inner_radius", "outer_radius", "stroke"):
            _positive(name, getattr(self, name))
        for name in ("platform_inner_radius", "platform_outer_radius"):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name))
        if not self.outer_radius > self.inner_radius:
            raise ValueError(
                f"outer_radius ({self.outer_radius:g}) must be greater than "
                f"inner_radius ({self.inner_radius:g})"
            )
        if not self.platform_outer > self.platform_inner:
            raise ValueError(
                f"platform_outer_radius ({self.platform_outer:g}) must be greater than "
                f"platform_inner_radius ({self.platform_inner:g})"
            )
        if self.piston_range is None:
            object.__setattr__(self, "piston_range", (0.5 * self.stroke, 1.5 * self.stroke))
        if self.leg_length_range is None:
            object.__setattr__(self, "leg_length_range", tuple(self.piston_range))
        _interval("motor_range", self.motor_range, -math.pi, math.pi)
        _interval("piston_range", self.piston_range, 0.0, math.inf)
        _interval("leg_length_range", self.leg_length_range, 0.0, math.inf)
        _interval("ujoint_range", self.ujoint_range, 0.0, math.pi)
        if not (math.isfinite(self.sphere_cone) and 0.0 < self.sphere_cone <= math.pi):
            raise ValueError(f"sphere_cone must lie in (0, pi], got {self.sphere_cone!r}")

    @property
    def platform_inner(self) -> float:
        """Radius of the motor-leg anchors on the platform."""
        r = self.platform_inner_radius
        return self.inner_radius if r is None else r

    @property
    def platform_outer(self) -> float:
        """Radius of the piston-leg anchors on the platform."""
        r = self.platform_outer_radius
        return self.outer_radius if r is None else r

    @property
    def characteristic_length(self) -> float:
        """Length that makes the Jacobians homogeneous: the outer platform radius.

        Rotations are weighted by it, so a rotation rate of 1 rad/s counts as the speed of
        the outer anchors about the platform centre.
        """
        return self.platform_outer

    @property
    def base_points(self) -> np.ndarray:
        """Universal-joint centres B_v in the base frame, shape (6, 3)."""
        if "B" not in self._cache:
            self._cache["B"] = _ring(self.inner_radius, self.outer_radius)
        return self._cache["B"]

    @property
    def platform_points(self) -> np.ndarray:
        """Spherical-joint centres p_v in the platform frame, shape (6, 3)."""
        if "p" not in self._cache:
            self._cache["p"] = _ring(self.platform_inner, self.platform_outer)
        return self._cache["p"]

    @property
    def reset_pose(self) -> np.ndarray:
        """The reset pose (0, 0, stroke, 0, 0, 0), shape (6,)."""
        return np.array([0.0, 0.0, self.stroke, 0.0, 0.0, 0.0])

    def with_changes(self, **changes) -> Design:
        """A copy with some fields changed (validated like a new design)."""
        fields = {
            name: getattr(self, name)
            for name in self.__dataclass_fields__
            if not name.startswith("_")
        }
        if "stroke" in changes:
            # Ranges derived from the stroke follow it unless given explicitly.
            fields["piston_range"] = None
            fields["leg_length_range"] = None
        fields.update(changes)
        return Design(**fields)


def _positive(name: str, value: float) -> None:
    if not isinstance(value, (int, float, np.floating, np.integer)) or isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value!r}")


def _interval(name: str, bounds, low: float, high: float) -> None:
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (min, max), got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{name} must be finite, got {bounds!r}")
    if not lo < hi:
        raise ValueError(f"{name} is empty: min {lo:g} is not below max {hi:g}")
    if lo < low or hi > high:
        raise ValueError(f"{name} must lie within [{low:g}, {high:g}], got {bounds!r}")
