"""Closed-form inverse kinematics (thesis eq. 4.5), leg joint values and reachability.

Actuator vectors hold (theta_1, theta_2, theta_3, L_1, L_2, L_3): the motor readings of legs
1, 3, 5 in radians, then the piston readings of legs 2, 4, 6 in the unit of the radii.  With
the leg vector d = A_v - B_v and the leg frame (u, e1, e2) of :mod:`hybridpm.model.derived`,
a motor reads atan2(d . e2, d . e1) + offset and a piston |d| + offset; in the thesis design
(radial axes, no offsets) that is theta = atan2(A_z, s_v A_x - c_v A_y) and L = |A_v - B_v|.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.design import Design
from ..model.legs import ACTUATOR_NAMES, MOTOR_LEGS, PISTON_LEGS
from ..model.pose import as_batch, platform_anchors, rotation_matrix, wrap_reading
from ..model.units import flagged_to_display
from ..model.vec3 import over_length
from ..parallel import for_chunks

# Chunk size that keeps the temporaries of a large batch in cache.
_CHUNK = 1 << 13


def inverse_kinematics(design: Design, poses) -> np.ndarray:
    """Actuator values that put the platform at ``poses``.

    Parameters
    ----------
    design : Design
    poses : array (6,) or (N, 6)
        (x, y, z, roll, pitch, yaw), lengths in the unit of the radii, angles in radians.

    Returns
    -------
    array (6,) or (N, 6)
        Motors 1..3 (radians, in (-pi, pi]) and pistons 1..3 (length).
    """
    arr, single = as_batch(poses, 6)
    out = np.empty_like(arr)
    for_chunks(lambda s: _ik_chunk(design, arr[s], out[s]), arr.shape[0], _CHUNK)
    return out[0] if single else out


def _ik_chunk(design: Design, poses: np.ndarray, out: np.ndarray) -> None:
    data = design.derived
    # (feature, pose) layout keeps every array operation contiguous.
    flat = data.flat_platform
    basis = np.empty((data.ik_weights.shape[1], poses.shape[0]))
    basis[:3] = poses[:, :3].T
    angles = poses[:, 3:].T
    (cr, cp, cy), (sr, sp, sy) = np.cos(angles), np.sin(angles)
    spsr = sp * sr
    # The rotation's entries in the order of the features; the third column only for
    # platform anchors off the plane z' = 0.
    r00, r01, r10, r11, r20, r21 = cy * cp, cy * spsr - sy * cr, sy * cp, sy * spsr + cy * cr, -sp, cp * sr  # fmt: skip
    if flat:
        basis[3:9] = (r00, r01, r10, r11, r20, r21)
    else:
        spcr = sp * cr
        basis[3:12] = (r00, r01, cy * spcr + sy * sr, r10, r11, sy * spcr - cy * sr, r20, r21, cp * cr)  # fmt: skip
    basis[-1] = 1.0
    legs = data.ik_weights @ basis
    out[:, :3] = np.arctan2(legs[1:6:2], legs[0:6:2]).T
    d = legs[6:].reshape(3, 3, -1)
    out[:, 3:] = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + d[:, 2] ** 2).T
    if data.has_offsets:
        out += data.offsets
        out[:, :3] = wrap_reading(out[:, :3])


def leg_vectors(design: Design, poses) -> np.ndarray:
    """Leg vectors A_v - B_v from the U-joint to the spherical joint, (6, 3) or (N, 6, 3)."""
    return platform_anchors(design.platform_points, poses) - design.base_points


def leg_joints(design: Design, poses) -> np.ndarray:
    """Joint values (a13, a24, a35) of every leg, shape (6, 3) or (N, 6, 3).

    a13 is the angle about the first U-joint axis (radians; the geometric motor angle on
    legs 1, 3, 5, without the offset), a24 the angle between that axis and the leg
    (radians), a35 the leg length.
    """
    return _joints(design, leg_vectors(design, poses))


def _joints(design: Design, d: np.ndarray) -> np.ndarray:
    data = design.derived
    a35 = np.linalg.norm(d, axis=-1)
    axial = np.sum(d * data.joint_axes, axis=-1)
    tangent = np.sum(d * data.tangents, axis=-1)
    normal = np.sum(d * data.normals, axis=-1)
    out = np.empty(a35.shape + (3,))
    out[..., 0] = np.arctan2(normal, tangent)
    out[..., 1] = np.arctan2(np.hypot(tangent, normal), axial)
    out[..., 2] = a35
    return out


#: The limits checked by :func:`reachability`, in the column order of its table.
LIMIT_NAMES = (
    ACTUATOR_NAMES
    + tuple(f"Leg {v + 1} length" for v in MOTOR_LEGS)
    + tuple(f"Leg {v + 1} U-joint" for v in range(6))
    + tuple(f"Leg {v + 1} spherical joint" for v in range(6))
)
#: Which columns of the table are angles (reported in degrees).
_IS_ANGLE = np.array([True] * 3 + [False] * 6 + [True] * 12)


@dataclass(frozen=True)
class Reachability:
    """Which limits a batch of poses violates.

    Attributes
    ----------
    ok : array (N,) of bool
        True where every actuator and joint is inside its limits.
    violations : dict
        Name of a limit (``"Pose"``, ``"Motor 2"``, ``"Piston 1"``, ``"Leg 1 length"``,
        ``"Leg 3 U-joint"``, ``"Leg 4 spherical joint"``, ...) -> (N,) bool, True where
        that limit is violated; only limits violated somewhere are listed.
    """

    ok: np.ndarray
    violations: dict
    _values: np.ndarray  # (N, len(LIMIT_NAMES)) in radians and lengths
    _bounds: np.ndarray  # (2, len(LIMIT_NAMES))

    def legs(self, index: int = 0) -> np.ndarray:
        """Which legs (6,) of pose ``index`` have an actuator or a joint out of its limits."""
        bad = np.zeros(6, dtype=bool)
        for name, mask in self.violations.items():
            if mask[index]:
                bad[_legs_of(name)] = True
        return bad

    def limits(self, index: int = 0) -> list[LimitViolation]:
        """The limits pose ``index`` violates, with the value and the allowed range (empty
        when it is reachable), in the order of :data:`LIMIT_NAMES` after ``"Pose"``."""
        out = []
        for name, mask in self.violations.items():
            if not mask[index]:
                continue
            if name == "Pose":
                out.append(LimitViolation(name, math.nan, -math.inf, math.inf, False))
                continue
            col = LIMIT_NAMES.index(name)
            lo, hi = self._bounds[:, col]
            value = self._values[index, col]
            out.append(
                LimitViolation(name, float(value), float(lo), float(hi), bool(_IS_ANGLE[col]))
            )
        return out

    def reasons(self, index: int = 0) -> list[str]:
        """Readable reasons why pose ``index`` is unreachable (empty when it is reachable).

        Each names the limit, the value (degrees or length) and the bound it broke.
        """
        return [v.reason() for v in self.limits(index)]


@dataclass(frozen=True)
class LimitViolation:
    """One violated limit of one pose (see :meth:`Reachability.limits`).

    Attributes
    ----------
    name : str
        The limit, one of :data:`LIMIT_NAMES`, or ``"Pose"`` for a pose that is not finite
        (its value NaN, its range unbounded).
    value, low, high : float
        The value and its allowed range [low, high], radians for an angle, else lengths.
    angle : bool
        Whether the value is an angle.
    """

    name: str
    value: float
    low: float
    high: float
    angle: bool

    def display(self) -> tuple[float, float, float]:
        """(value, low, high) as shown: degrees for an angle, the design unit for a length."""
        shown = flagged_to_display([self.value, self.low, self.high], [self.angle] * 3)
        return tuple(float(v) for v in shown)

    def as_dict(self) -> dict:
        """``{"name", "value", "allowed": [min, max]}`` in display units (for JSON), to 12
        significant digits (so 15 degrees shows as 15.0, not 14.999999999999998)."""
        value, low, high = (float(f"{v:.12g}") for v in self.display())
        return {"name": self.name, "value": value, "allowed": [low, high]}

    def reason(self) -> str:
        """The limit, the value and the bound it broke, e.g. ``"Piston 1: 3500.00 is above
        the maximum 3000.00"``."""
        if self.name == "Pose":
            return "Pose: not finite"
        if math.isnan(self.value):
            return f"{self.name}: undefined (the leg has zero length)"
        value, low, high = self.display()
        unit = " deg" if self.angle else ""
        bound = (
            f"below the minimum {low:.2f}"
            if self.value < self.low
            else f"above the maximum {high:.2f}"
        )
        return f"{self.name}: {value:.2f}{unit} is {bound}{unit}"


def _legs_of(name: str) -> list[int]:
    """0-based legs that the limit ``name`` concerns (every leg for the pose itself)."""
    kind, _, rest = name.partition(" ")
    if kind == "Motor":
        return [int(MOTOR_LEGS[int(rest) - 1])]
    if kind == "Piston":
        return [int(PISTON_LEGS[int(rest) - 1])]
    if kind in ("Leg", "Legs"):
        return [int(v) - 1 for v in rest.split()[0].split("-")]
    return list(range(6))


def limit_bounds(design: Design) -> np.ndarray:
    """Lower and upper bounds (2, len(LIMIT_NAMES)) of the limits, radians and lengths."""
    return design.derived.limit_bounds


def reachability(design: Design, poses) -> Reachability:
    """Check actuator ranges and passive joint limits for poses (6,) or (N, 6).

    Angles are reported in degrees, lengths in the unit of the radii.
    """
    arr, _ = as_batch(poses, 6)
    finite = np.all(np.isfinite(arr), axis=1)
    safe = arr if finite.all() else np.where(finite[:, None], arr, design.reset_pose)
    R = rotation_matrix(safe)
    d = np.einsum("nij,vj->nvi", R, design.platform_points) + (
        safe[:, None, :3] - design.base_points
    )
    joints = _joints(design, d)
    # The closed-form IK reads a13 on the motor legs and a35 on the piston legs.
    along = np.sum(d * R[:, None, :, 2], axis=-1)
    length = joints[..., 2]
    # A leg of zero length has no direction: its cone angle is NaN, a violated limit.
    cos_cone = over_length(along, length)
    cone = np.arccos(np.clip(cos_cone, -1.0, 1.0))
    readings = np.concatenate([joints[:, MOTOR_LEGS, 0], joints[:, PISTON_LEGS, 2]], axis=1)
    data = design.derived
    if data.has_offsets:
        readings += data.offsets
        readings[:, :3] = wrap_reading(readings[:, :3])
    values = np.concatenate(
        [
            readings,
            joints[:, MOTOR_LEGS, 2],
            joints[:, :, 1],
            cone,
        ],
        axis=1,
    )
    bounds = limit_bounds(design)
    bad = ~((values >= bounds[0]) & (values <= bounds[1])) & finite[:, None]
    violations: dict[str, np.ndarray] = {}
    if not finite.all():
        violations["Pose"] = ~finite
    for col in np.flatnonzero(bad.any(axis=0)):
        violations[LIMIT_NAMES[col]] = bad[:, col]
    ok = finite & ~bad.any(axis=1)
    return Reachability(ok=ok, violations=violations, _values=values, _bounds=bounds)


def sphere_angles(design: Design, poses) -> np.ndarray:
    """Angle between each leg and the platform normal (radians), (6,) or (N, 6); NaN for a
    leg of zero length."""
    arr, single = as_batch(poses, 6)
    d = leg_vectors(design, arr)
    normal = rotation_matrix(arr)[:, :, 2]
    along = np.sum(d * normal[:, None, :], axis=-1)
    length = np.linalg.norm(d, axis=-1)
    cos = over_length(along, length)
    ang = np.arccos(np.clip(cos, -1.0, 1.0))
    return ang[0] if single else ang
