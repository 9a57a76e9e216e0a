"""Data derived once from a design and shared by every computation that needs it.

Like a rigid-body library's model data, this is computed when a design is first used and
never changes: the anchor points, the frame of every first U-joint axis, the actuator
offsets, the weights of the closed-form inverse kinematics, the limit bounds and the SI
twins of the design.  It is reached as :attr:`hybridpm.model.design.Design.derived`.

The frame of leg v is (u_v, e1_v, e2_v): u_v the first U-joint axis, e1_v = u_v x z
normalised (the tangential direction (s_v, -c_v, 0) of the thesis design) and
e2_v = e1_v x u_v (the base z axis there).  A leg vector d = A_v - B_v has the angle
atan2(d . e2, d . e1), turning e1 towards e2 (a rotation about -u_v, as in the thesis):
the geometric motor angle on legs 1, 3, 5.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .legs import ACTUATOR_LEGS, MOTOR_LEGS, PISTON_LEGS, RADIAL_AXES, ring_points
from .vec3 import cross

if TYPE_CHECKING:
    from .design import Design

#: Features of the inverse-kinematics basis: (x, y, z, R00, R01, R10, R11, R20, R21, 1) for
#: platform anchors in the plane z' = 0, (x, y, z, R00 .. R22, 1) otherwise.
FLAT_FEATURES, FULL_FEATURES = 10, 13


def _frozen(arr) -> np.ndarray:
    out = np.array(arr, dtype=float)
    out.flags.writeable = False
    return out


def axis_frames(axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directions e1 = u x z / |u x z| and e2 = e1 x u for unit axes u (6, 3).

    An axis along z takes e1 = u x x / |u x x| instead, so every axis has a frame.
    """
    e1 = cross(axes, np.array([0.0, 0.0, 1.0]))
    vertical = np.linalg.norm(e1, axis=1) < 1e-9
    e1[vertical] = cross(axes[vertical], np.array([1.0, 0.0, 0.0]))
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, cross(e1, axes)


@dataclass(frozen=True, eq=False)
class DerivedData:
    """Read-only arrays of one design (leg order 1..6 unless named ``act_*``).

    Attributes
    ----------
    base_points, platform_points : arrays (6, 3)
        B_v in the base frame and p_v in the platform frame.
    joint_axes, tangents, normals : arrays (6, 3)
        The leg frames (u_v, e1_v, e2_v) described in the module docstring.
    act_base, act_platform, act_axes, act_tangents, act_normals : arrays (6, 3)
        The same in actuator order (motor legs 1, 3, 5, then piston legs 2, 4, 6).
    offsets : array (6,)
        Actuator offsets in actuator order: reading = geometric value + offset.
    has_offsets, planar_base, flat_platform : bool
        Some offset is non-zero; every B_v has z = 0; every p_v has z' = 0.  The fast
        paths of the thesis design hold while these say so.
    ik_weights : array (15, 10) or (15, 13)
        W with W features = the inverse-kinematics inputs: per motor leg d . e1 and d . e2,
        then per piston leg d_x, d_y, d_z of the leg vector d = A - B; features as
        :data:`FLAT_FEATURES` or :data:`FULL_FEATURES` (see ``flat_platform``).
    limit_bounds : array (2, 21)
        Lower and upper bounds of the limits checked by reachability, in the column order
        of :data:`hybridpm.kinematics.inverse.LIMIT_NAMES` (radians and lengths).
    """

    base_points: np.ndarray
    platform_points: np.ndarray
    joint_axes: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    has_offsets: bool
    planar_base: bool
    flat_platform: bool
    ik_weights: np.ndarray
    limit_bounds: np.ndarray
    act_base: np.ndarray
    act_platform: np.ndarray
    act_axes: np.ndarray
    act_tangents: np.ndarray
    act_normals: np.ndarray
    # SI twins of the design by metres per length unit, made on request (see si_twin).
    _twins: dict = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, design: Design) -> DerivedData:
        """Build the derived data of ``design``."""
        g = design.geometry
        nominal_base = ring_points(design.inner_radius, design.outer_radius)
        nominal_platform = ring_points(design.platform_inner, design.platform_outer)
        base = nominal_base if g is None or g.base_points is None else np.array(g.base_points)
        platform = (
            nominal_platform
            if g is None or g.platform_points is None
            else np.array(g.platform_points)
        )
        axes = RADIAL_AXES if g is None or g.joint_axes is None else np.array(g.joint_axes)
        offsets = (
            np.zeros(6) if g is None or g.actuator_offsets is None else np.array(g.actuator_offsets)
        )
        tangents, normals = axis_frames(np.array(axes, dtype=float))
        flat = bool(np.all(platform[:, 2] == 0.0))
        ranges = (
            [design.motor_range] * 3
            + [design.piston_range] * 3
            + [design.leg_length_range] * 3
            + [design.ujoint_range] * 6
            + [(0.0, design.sphere_cone)] * 6
        )
        a = ACTUATOR_LEGS
        return cls(
            act_base=_frozen(base[a]),
            act_platform=_frozen(platform[a]),
            act_axes=_frozen(np.asarray(axes)[a]),
            act_tangents=_frozen(tangents[a]),
            act_normals=_frozen(normals[a]),
            base_points=_frozen(base),
            platform_points=_frozen(platform),
            joint_axes=_frozen(axes),
            tangents=_frozen(tangents),
            normals=_frozen(normals),
            offsets=_frozen(offsets),
            has_offsets=bool(np.any(offsets != 0.0)),
            planar_base=bool(np.all(base[:, 2] == 0.0)),
            flat_platform=flat,
            ik_weights=_frozen(_ik_weights(base, platform, tangents, normals, flat)),
            limit_bounds=_frozen(np.array(ranges, dtype=float).T),
        )

    def si_twin(self, design: Design, scale: float) -> Design:
        """``design`` with every length multiplied by ``scale`` (metres per unit), kept."""
        twin = self._twins.get(scale)
        if twin is None:
            twin = self._twins[scale] = _scaled(design, scale)
        return twin


def _ik_weights(base, platform, tangents, normals, flat: bool) -> np.ndarray:
    """The matrix of :attr:`DerivedData.ik_weights`."""
    columns = FLAT_FEATURES if flat else FULL_FEATURES
    used = (0, 1) if flat else (0, 1, 2)
    # d_x, d_y, d_z of every leg in the feature basis, shape (6, 3, columns).
    rows = np.zeros((6, 3, columns))
    for axis in range(3):
        rows[:, axis, axis] = 1.0
        for j, col in enumerate(used):
            rows[:, axis, 3 + len(used) * axis + j] = platform[:, col]
        rows[:, axis, -1] = -base[:, axis]
    m = MOTOR_LEGS
    motor = np.stack(
        [
            np.einsum("vk,vkc->vc", tangents[m], rows[m]),
            np.einsum("vk,vkc->vc", normals[m], rows[m]),
        ],
        axis=1,
    )
    return np.concatenate([motor.reshape(6, columns), rows[PISTON_LEGS].reshape(9, columns)])


def _scaled(design: Design, s: float) -> Design:
    def scaled(value):
        return None if value is None else value * s

    g = design.geometry
    if g is not None:
        offsets = None
        if g.actuator_offsets is not None:
            offsets = np.array(g.actuator_offsets)
            offsets[3:] *= s
        g = type(g)(
            base_points=None if g.base_points is None else np.array(g.base_points) * s,
            platform_points=None if g.platform_points is None else np.array(g.platform_points) * s,
            joint_axes=g.joint_axes,
            actuator_offsets=offsets,
        )
    return design.with_changes(
        inner_radius=design.inner_radius * s,
        outer_radius=design.outer_radius * s,
        stroke=design.stroke * s,
        platform_inner_radius=scaled(design.platform_inner_radius),
        platform_outer_radius=scaled(design.platform_outer_radius),
        piston_range=tuple(v * s for v in design.piston_range),
        leg_length_range=tuple(v * s for v in design.leg_length_range),
        geometry=g,
    )
