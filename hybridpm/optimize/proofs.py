"""Reachability proved for whole groups of task poses at once, design by design.

Consecutive task poses (samples of a trajectory, a sweep of a workspace) are close to each
other.  For a group of poses with a centre pose c, every leg vector d_n = R_n p + t_n - B
lies within

    rho = ||R_n - R_c||_2 |p| + |t_n - t_c|

of the centre's d_c, for every design (the two maxima over the group are design
independent: :class:`PoseGroups`).  Each lean limit check of :mod:`hybridpm.analysis.
reachable` is a comparison that moves by at most a known multiple of rho: leg lengths by
rho, d . u by rho, d . z by rho + |d_c| ||R_n - R_c||, the motor angle by asin(rho / r) (r
the distance of d_c from the motor axis), the distance between two legs by the sum of
their rho (the segments share their base end).  Where the centre passes every check with
that room to spare (and a rounding margin far above float64 rounding), the whole group is
reachable for that design; the other (design, group) pairs are checked pose by pose with
the core's own lean functions, so every verdict is the core's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.interference import PAIR_FIRST, PAIR_SECOND, pair_gaps_of
from ..analysis.reachable import column_dot
from ..model.legs import MOTOR_LEGS
from ..model.pose import wrap_reading

#: Most poses per group.
GROUP = 32
#: Largest distance (mm) and rotation (rad) of a pose from its group's centre.
SPREAD, SPREAD_ROTATION = 50.0, 0.05
#: Rounding margin, relative to the lengths compared (float64 rounding is about 1e-16).
_MARGIN = 1e-9
#: Rounding margin of the motor angles (rad).
_ANGLE_MARGIN = 1e-9


@dataclass(frozen=True)
class PoseGroups:
    """Consecutive task poses in groups, their centres and spreads.

    Groups hold up to GROUP poses and are halved until no pose is further than SPREAD
    (mm) or SPREAD_ROTATION (rad) from the centre: the finer the groups, the more they
    prove.  Single poses are left to the pose-by-pose checks (``tried`` False).

    Attributes
    ----------
    starts, centers : arrays (G,) of int
        The first and the middle pose of each group.
    rotation, translation : arrays (G,)
        max ||R_n - R_c||_2 and max |t_n - t_c| over the group (mm).
    tried : array (G,) of bool
        Groups of more than one pose.
    of_pose : array (N,) of int
        The group of every pose.
    """

    starts: np.ndarray
    centers: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    tried: np.ndarray
    of_pose: np.ndarray

    @classmethod
    def of(cls, R: np.ndarray, t: np.ndarray) -> PoseGroups:
        """The groups of poses with rotations R (N, 3, 3) and positions t (N, 3)."""
        n = len(t)
        starts = np.arange(0, n, GROUP)
        sizes = np.minimum(GROUP, n - starts)
        done = []
        while starts.size:
            rotation, translation = _spreads(R, t, starts, sizes)
            fine = (sizes == 1) | ((rotation <= SPREAD_ROTATION) & (translation <= SPREAD))
            done.append((starts[fine], sizes[fine], rotation[fine], translation[fine]))
            starts, sizes = starts[~fine], sizes[~fine]
            half = sizes // 2
            starts = np.concatenate([starts, starts + half])
            sizes = np.concatenate([half, sizes - half])
        starts, sizes, rotation, translation = (np.concatenate(x) for x in zip(*done, strict=True))
        order = np.argsort(starts)
        starts, sizes = starts[order], sizes[order]
        return cls(
            starts=starts,
            centers=starts + (sizes - 1) // 2,
            rotation=rotation[order],
            translation=translation[order],
            tried=sizes > 1,
            of_pose=np.repeat(np.arange(len(starts)), sizes),
        )

    def __len__(self) -> int:
        return len(self.centers)


def _spreads(R: np.ndarray, t: np.ndarray, starts: np.ndarray, sizes: np.ndarray):
    """max ||R_n - R_c||_2 and max |t_n - t_c| over the groups (starts, sizes)."""
    order = np.argsort(starts)
    starts, sizes = starts[order], sizes[order]
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    poses = np.repeat(starts - first, sizes) + np.arange(sizes.sum())
    c = np.repeat(starts + (sizes - 1) // 2, sizes)
    # ||R_n - R_c||_2 = 2 sin(phi / 2) = sqrt(3 - tr(R_c^T R_n)) for a rotation by phi.
    tr = np.einsum("nij,nij->n", R[c], R[poses])
    spread = np.sqrt(np.maximum(3.0 - tr, 0.0)) + 1e-12
    moved = np.linalg.norm(t[poses] - t[c], axis=1)
    back = np.empty_like(order)
    back[order] = np.arange(len(order))
    return np.maximum.reduceat(spread, first)[back], np.maximum.reduceat(moved, first)[back]


def proved_groups(
    lim, base: tuple, platform: tuple, planar: bool, d: tuple, z: tuple, eps_r, eps_t
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) True where the whole group is reachable for the design, for K (design, group)
    pairs, and the radii rho (6, K) of the balls that hold each leg vector over its group.

    Every argument is given per pair, legs first in leg order: ``lim`` the LimitBounds of
    the pairs' designs (:meth:`LimitBounds.take`), ``base``, ``platform`` the x, y, z of B_v
    and p_v (6, K), ``d`` the leg components at the group centres (6, K), ``z`` the
    platform normals R_c[:, 2] there (three (K,)), ``eps_r``, ``eps_t`` (K,) the groups'
    spreads (:class:`PoseGroups`).
    """
    norm_p = np.sqrt(platform[0] ** 2 + platform[1] ** 2 + platform[2] ** 2)
    norm_b = np.sqrt(base[0] ** 2 + base[1] ** 2 + base[2] ** 2)
    len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    length = np.sqrt(len2)
    slack = _MARGIN * (length + norm_p + norm_b + eps_t + 1.0)
    rho = eps_r * norm_p + eps_t + slack
    short, long_ = np.maximum(length - rho, 0.0), length + rho
    ok = (short * short >= lim.len2_lo) & (long_ * long_ <= lim.len2_hi)
    axial = column_dot(d, lim.axes)
    ok &= axial + rho <= np.minimum(lim.cos_u_hi * short, lim.cos_u_hi * long_)
    ok &= axial - rho >= np.maximum(lim.cos_u_lo * short, lim.cos_u_lo * long_)
    along = d[0] * z[0] + d[1] * z[1] + d[2] * z[2]
    ok &= along - rho - length * eps_r >= np.maximum(lim.cos_cone * short, lim.cos_cone * long_)
    if not lim.motor_free:
        m = tuple(x[MOTOR_LEGS] for x in d)
        y, x = column_dot(m, lim.normal), column_dot(m, lim.tangent)
        r = np.sqrt(x * x + y * y)
        spread = np.arcsin(np.minimum(rho[MOTOR_LEGS] / np.where(r > 0, r, 1.0), 1.0))
        spread += _ANGLE_MARGIN
        theta = np.arctan2(y, x)
        if lim.motor_offsets is not None:
            theta = wrap_reading(theta + lim.motor_offsets)
        ok[MOTOR_LEGS] &= (r > rho[MOTOR_LEGS]) & (theta - spread >= lim.motor_lo)
        ok[MOTOR_LEGS] &= theta + spread <= lim.motor_hi
    proved = np.all(ok, axis=0)
    if np.any(lim.contact2 > 0.0):
        gap2 = pair_gaps_of(base, planar, d, len2, PAIR_FIRST, PAIR_SECOND)
        room = np.sqrt(np.maximum(gap2, 0.0)) - rho[PAIR_FIRST] - rho[PAIR_SECOND]
        proved &= np.all(room >= np.sqrt(lim.contact2) * (1.0 + _MARGIN), axis=0)
    return proved, rho
