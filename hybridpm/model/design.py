"""Construction parameters of the hybrid manipulator (leg numbering: :mod:`.legs`).

A :class:`Design` is the thesis design built from its radii unless it carries a
:class:`LegGeometry`: the built machine's own base points, platform anchors, first U-joint
axes and actuator offsets, leg by leg.  Everything derived from a design once (anchor
arrays, leg frames, inverse-kinematics weights, limit bounds) is its read-only
:attr:`Design.derived` (:class:`hybridpm.model.derived.DerivedData`).

Lengths have documented ranges, in whatever unit the design uses, so that everything
computed from a design (squares of lengths, Jacobians, workspace volumes, the SI twin of a
millimetre design) stays finite and meaningful: every radius and the stroke lie in
``LENGTH_RANGE`` = [1e-9, 1e9]; the largest of them is at most ``MAX_LENGTH_RATIO`` = 1e6
times the smallest; the piston and leg-length ranges, the coordinates of a leg geometry's
points and the piston offsets are at most ``MAX_LENGTH_RATIO`` times the largest radius
in size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from .derived import DerivedData

#: Smallest and largest radius or stroke of a design, in its own length unit.
LENGTH_RANGE = (1e-9, 1e9)
#: Largest ratio between the lengths of one design (see the module docstring).
MAX_LENGTH_RATIO = 1e6


@dataclass(frozen=True)
class LegGeometry:
    """The geometry of a built machine, leg by leg (each part optional).

    Parameters
    ----------
    base_points : array (6, 3), optional
        U-joint centres B_v in the base frame, legs 1..6 (design length unit).
    platform_points : array (6, 3), optional
        Spherical-joint centres p_v in the platform frame, legs 1..6.
    joint_axes : array (6, 3), optional
        Direction of the first U-joint axis of every leg (through B_v; normalised): the
        motor axis on legs 1, 3, 5.  The thesis design has them radial.
    actuator_offsets : array (6,), optional
        What each actuator reads at its geometric zero, in actuator order (motors in
        radians, pistons in length): **reading = geometric value + offset**, where the
        geometric value is the motor angle about its axis (see :mod:`hybridpm.kinematics`)
        or the distance |A_v - B_v|.

    A part left out (None) is the thesis design's, built from the radii.  Values are stored
    as tuples, so a geometry compares and hashes by value.
    """

    base_points: tuple | None = None
    platform_points: tuple | None = None
    joint_axes: tuple | None = None
    actuator_offsets: tuple | None = None

    def __post_init__(self) -> None:
        for name, shape in (
            ("base_points", (6, 3)),
            ("platform_points", (6, 3)),
            ("joint_axes", (6, 3)),
            ("actuator_offsets", (6,)),
        ):
            value = getattr(self, name)
            if value is None:
                continue
            try:
                arr = np.array(value, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(
                    f"{name} must be numbers of shape {shape}, got {value!r}"
                ) from None
            if arr.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
            if name == "joint_axes":
                norms = np.linalg.norm(arr, axis=1)
                if np.any(norms < 1e-12):
                    raise ValueError("joint_axes must be non-zero directions")
                # Rows already of unit length are kept bit for bit, so a geometry read back
                # from a file equals the one written (normalising twice can move an ulp).
                unit = np.abs(norms - 1.0) <= 4e-16
                arr = np.where(unit[:, None], arr, arr / norms[:, None])
            object.__setattr__(self, name, _tuples(arr))

    def check_size(self, longest: float) -> None:
        """``ValueError`` naming the part whose points or piston offsets reach beyond
        ``longest`` (a length) from the origin or from zero."""
        for name in ("base_points", "platform_points", "actuator_offsets"):
            value = getattr(self, name)
            if value is None:
                continue
            arr = np.abs(np.array(value))
            size = float(arr[3:].max() if name == "actuator_offsets" else arr.max())
            if size > longest:
                raise ValueError(
                    f"{name} must be at most {longest:g} in size ({MAX_LENGTH_RATIO:g} times "
                    f"the largest radius or stroke), got {size:g}"
                )

    def as_dict(self) -> dict:
        """The parts given, as nested lists (for JSON)."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None:
                out[f.name] = np.array(value).tolist()
        return out


def _tuples(arr: np.ndarray):
    return (
        tuple(tuple(float(v) for v in row) for row in arr)
        if arr.ndim == 2
        else tuple(float(v) for v in arr)
    )


@dataclass(frozen=True)
class Design:
    """Construction parameters of one manipulator (lengths in one unit, angles in radians).

    Parameters
    ----------
    inner_radius, outer_radius : float
        Base radii r_a of the motor legs and r_b of the piston legs; r_b > r_a > 0.  Every
        radius and the stroke lie in ``LENGTH_RANGE``, within ``MAX_LENGTH_RATIO`` of each
        other (see the module docstring).
    stroke : float
        Maximum stroke S of the pistons; the reset pose is (0, 0, S, 0, 0, 0).
    platform_inner_radius, platform_outer_radius : float or None
        Radii of the platform anchors; None means equal to the base radii (thesis design).
    motor_range : (float, float)
        Allowed motor reading theta (radians); default 15 to 165 degrees, which keeps every
        motor leg above the base plane and away from its radial axis.
    piston_range : (float, float)
        Allowed piston reading; default (0.5 S, 1.5 S): a travel equal to the stroke,
        centred on the reset length S.
    leg_length_range : (float, float) or None
        Allowed length of the passive sliding joint of the motor legs; None means the
        piston range (the same telescopic leg body).
    ujoint_range : (float, float)
        Allowed U-joint angle a24 between the first U-joint axis and the leg; default 30 to
        150 degrees.
    sphere_cone : float
        Half-angle of the spherical-joint cone, measured between the leg and the platform
        normal; default 60 degrees.
    geometry : LegGeometry or None
        The built machine's own leg geometry; None is the thesis design from the radii
        (which then still give the drawing sizes and the characteristic length).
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
    geometry: LegGeometry | None = None

    def __post_init__(self) -> None:
        lengths = {}
        for name in _LENGTH_FIELDS:
            if getattr(self, name) is not None:
                lengths[name] = _length(name, getattr(self, name))
        _within_ratio(lengths)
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
        longest = MAX_LENGTH_RATIO * max(lengths.values())
        why = f" ({MAX_LENGTH_RATIO:g} times the largest radius or stroke)"
        for name, low, high, note in (
            ("motor_range", -math.pi, math.pi, ""),
            ("piston_range", 0.0, longest, why),
            ("leg_length_range", 0.0, longest, why),
            ("ujoint_range", 0.0, math.pi, ""),
        ):
            bounds = _interval(name, getattr(self, name), low, high, note)
            object.__setattr__(self, name, bounds)
        if not (
            isinstance(self.sphere_cone, (int, float))
            and math.isfinite(self.sphere_cone)
            and 0.0 < self.sphere_cone <= math.pi
        ):
            raise ValueError(f"sphere_cone must lie in (0, pi], got {self.sphere_cone!r}")
        if self.geometry is not None and not isinstance(self.geometry, LegGeometry):
            raise ValueError(f"geometry must be a LegGeometry, got {type(self.geometry).__name__}")
        if self.geometry is not None:
            self.geometry.check_size(longest)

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
    def max_extent(self) -> float:
        """The largest size of a position, a tool offset, a leg radius or a piston reading
        given for this design: ``MAX_LENGTH_RATIO`` times the characteristic length.

        Larger values are refused where they are given, so that squared lengths stay finite.
        """
        return MAX_LENGTH_RATIO * self.characteristic_length

    def check_extent(self, name: str, values) -> None:
        """``ValueError`` naming ``name`` when a length of ``values`` (any shape) is larger
        than :attr:`max_extent` in size."""
        size = float(np.abs(values).max(initial=0.0))  # the method: half np.max's cost
        if size > self.max_extent:
            raise ValueError(
                f"{name} must be at most {self.max_extent:g} in size ({MAX_LENGTH_RATIO:g} times "
                f"the outer platform radius), got {size:g}"
            )

    @cached_property
    def derived(self) -> DerivedData:
        """The read-only data derived from this design (built on first use, then kept)."""
        return DerivedData.of(self)

    @property
    def base_points(self) -> np.ndarray:
        """Universal-joint centres B_v in the base frame, shape (6, 3), read-only."""
        return self.derived.base_points

    @property
    def platform_points(self) -> np.ndarray:
        """Spherical-joint centres p_v in the platform frame, shape (6, 3), read-only."""
        return self.derived.platform_points

    @property
    def reset_pose(self) -> np.ndarray:
        """The reset pose (0, 0, stroke, 0, 0, 0), shape (6,)."""
        return np.array([0.0, 0.0, self.stroke, 0.0, 0.0, 0.0])

    @property
    def is_nominal(self) -> bool:
        """True for the thesis design built from the radii (no leg geometry given)."""
        return self.geometry is None

    def with_changes(self, **changes) -> Design:
        """A copy with some fields changed (validated like a new design).

        Ranges derived from the stroke follow a new stroke unless given explicitly; a leg
        geometry is kept (its parts left out follow new radii).
        """
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        if "stroke" in changes:
            values["piston_range"] = None
            values["leg_length_range"] = None
        values.update(changes)
        return Design(**values)


#: The radii and the stroke, checked against ``LENGTH_RANGE`` and ``MAX_LENGTH_RATIO``.
_LENGTH_FIELDS = (
    "inner_radius",
    "outer_radius",
    "stroke",
    "platform_inner_radius",
    "platform_outer_radius",
)


def _length(name: str, value: float) -> float:
    if not isinstance(value, (int, float, np.floating, np.integer)) or isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    low, high = LENGTH_RANGE
    if not low <= value <= high:
        raise ValueError(
            f"{name} must lie within [{low:g}, {high:g}] (in the design's length unit), "
            f"got {value:g}"
        )
    return float(value)


def _within_ratio(lengths: dict[str, float]) -> None:
    """The largest radius or stroke at most ``MAX_LENGTH_RATIO`` times the smallest."""
    big = max(lengths, key=lengths.get)
    small = min(lengths, key=lengths.get)
    if lengths[big] > MAX_LENGTH_RATIO * lengths[small]:
        raise ValueError(
            f"{big} ({lengths[big]:g}) must be at most {MAX_LENGTH_RATIO:g} times "
            f"{small} ({lengths[small]:g})"
        )


def _interval(name: str, bounds, low: float, high: float, note: str = "") -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (min, max), got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{name} must be finite, got {bounds!r}")
    if not lo < hi:
        raise ValueError(f"{name} is empty: min {lo:g} is not below max {hi:g}")
    if lo < low or hi > high:
        raise ValueError(f"{name} must lie within [{low:g}, {high:g}]{note}, got {bounds!r}")
    return (lo, hi)
