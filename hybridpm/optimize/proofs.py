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

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .algebra import INLINE, JIT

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
    lim, di, base, platform, planar: bool, rotation, position, centers, eps_r, eps_t
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) True where the whole group is reachable for the design, for K (design, group)
    pairs, and the radii rho (6, K) of the balls that hold each leg vector over its group.

    The pairs are the designs ``di`` (K,) of the stacked LimitBounds ``lim`` and of the
    base and platform points ``base``, ``platform`` (D, 6, 3), at the group centres
    ``centers`` (K,) (poses of ``rotation`` (3, 3, N) and ``position`` (3, N)), with the
    groups' spreads ``eps_r``, ``eps_t`` (K,) (:class:`PoseGroups`).  Compiled, pair by
    pair: on numpy arrays of pairs, the proofs cost as much as the measures of every pose.
    """
    size = len(di)
    proved, rho = np.empty(size, dtype=bool), np.empty((6, size))
    _proofs(
        _dense(lim), np.ascontiguousarray(di, dtype=np.int64), np.ascontiguousarray(base),
        np.ascontiguousarray(platform), bool(planar), rotation, position,
        np.ascontiguousarray(centers, dtype=np.int64), np.ascontiguousarray(eps_r, dtype=float),
        np.ascontiguousarray(eps_t, dtype=float), proved, rho,
    )  # fmt: skip
    return proved, rho


def _dense(lim) -> tuple:
    """The stacked LimitBounds ``lim`` (D designs) as the compiled proofs read them: every
    column present (zeros for the ones LimitBounds leaves out), designs last."""
    count = lim.cos_cone.shape[0]

    def columns(values: tuple, legs: int) -> np.ndarray:
        out = np.zeros((3, legs, count))
        for c, col in enumerate(values):
            if col is not None:
                out[c] = col[:, :, 0]
        return out

    offsets = lim.motor_offsets
    return (
        np.stack([lim.len2_lo[:, :, 0], lim.len2_hi[:, :, 0]]),
        np.stack([lim.cos_u_lo[:, 0], lim.cos_u_hi[:, 0], lim.cos_cone[:, 0]]),
        columns(lim.axes, 6),
        columns(lim.tangent, 3),
        columns(lim.normal, 3),
        np.zeros((3, count)) if offsets is None else np.ascontiguousarray(offsets[:, :, 0]),
        np.stack([lim.motor_lo[:, 0], lim.motor_hi[:, 0]]),
        np.ascontiguousarray(lim.contact2[:, 0]),
        (bool(lim.motor_free), offsets is not None),
    )


@njit(**JIT)
def _proofs(lim, di, base, platform, planar, R, t, centers, eps_r, eps_t, proved, rho) -> None:
    len2_lim, cosines, axes, tangent, normal, offsets, motor, contact2, flags = lim
    motor_free, offset = flags
    d, len2 = np.empty((6, 3)), np.empty(6)
    for k in range(di.size):
        i, n = di[k], centers[k]
        ok = True
        cos_u_lo, cos_u_hi, cos_cone = cosines[0, i], cosines[1, i], cosines[2, i]
        for v in range(6):
            norm_p, norm_b = 0.0, 0.0
            for r in range(3):
                s = platform[i, v, 0] * R[r, 0, n] + platform[i, v, 1] * R[r, 1, n]
                d[v, r] = s + platform[i, v, 2] * R[r, 2, n] + t[r, n] - base[i, v, r]
                norm_p += platform[i, v, r] ** 2
                norm_b += base[i, v, r] ** 2
            norm_p, norm_b = math.sqrt(norm_p), math.sqrt(norm_b)
            len2[v] = d[v, 0] ** 2 + d[v, 1] ** 2 + d[v, 2] ** 2
            length = math.sqrt(len2[v])
            slack = _MARGIN * (length + norm_p + norm_b + eps_t[k] + 1.0)
            room = eps_r[k] * norm_p + eps_t[k] + slack
            rho[v, k] = room
            short, long_ = max(length - room, 0.0), length + room
            ok = ok and short * short >= len2_lim[0, v, i] and long_ * long_ <= len2_lim[1, v, i]
            axial = d[v, 0] * axes[0, v, i] + d[v, 1] * axes[1, v, i] + d[v, 2] * axes[2, v, i]
            ok = ok and axial + room <= min(cos_u_hi * short, cos_u_hi * long_)
            ok = ok and axial - room >= max(cos_u_lo * short, cos_u_lo * long_)
            along = d[v, 0] * R[0, 2, n] + d[v, 1] * R[1, 2, n] + d[v, 2] * R[2, 2, n]
            ok = ok and along - room - length * eps_r[k] >= max(cos_cone * short, cos_cone * long_)
            if v % 2 == 0 and not motor_free:  # a motor leg (legs 1, 3, 5)
                m = v // 2
                y = d[v, 0] * normal[0, m, i] + d[v, 1] * normal[1, m, i]
                y += d[v, 2] * normal[2, m, i]
                x = d[v, 0] * tangent[0, m, i] + d[v, 1] * tangent[1, m, i]
                x += d[v, 2] * tangent[2, m, i]
                r = math.sqrt(x * x + y * y)
                spread = math.asin(min(room / (r if r > 0 else 1.0), 1.0)) + _ANGLE_MARGIN
                theta = math.atan2(y, x)
                if offset:  # wrap_reading: into (-pi, pi]
                    theta = -((-(theta + offsets[m, i]) + math.pi) % (2 * math.pi) - math.pi)
                ok = ok and r > room and theta - spread >= motor[0, i]
                ok = ok and theta + spread <= motor[1, i]
        if ok and contact2[i] > 0.0:
            ok = _apart(base, i, planar, d, len2, rho[:, k], contact2[i])
        proved[k] = ok


@njit(**INLINE)
def _apart(base, i, planar, d, len2, rho, contact2) -> bool:
    """Every two legs of design i at least sqrt(contact2) apart over the balls rho (6,)
    around the leg vectors d (6, 3): the gap between the centre's segments (as
    :func:`hybridpm.analysis.interference.pair_gaps_of` computes it) less both radii."""
    need = math.sqrt(contact2) * (1.0 + _MARGIN)
    for a in range(5):
        for b in range(a + 1, 6):
            rx, ry = base[i, a, 0] - base[i, b, 0], base[i, a, 1] - base[i, b, 1]
            rz = 0.0 if planar else base[i, a, 2] - base[i, b, 2]
            dot = d[a, 0] * d[b, 0] + d[a, 1] * d[b, 1] + d[a, 2] * d[b, 2]
            c_ = d[a, 0] * rx + d[a, 1] * ry + d[a, 2] * rz
            f = d[b, 0] * rx + d[b, 1] * ry + d[b, 2] * rz
            r2 = rx * rx + ry * ry + rz * rz
            s, u = _closest(dot, c_, f, len2[a], len2[b])
            gap2 = len2[a] * s * s + len2[b] * u * u + 2.0 * (s * c_ - u * f - s * u * dot) + r2
            if not math.sqrt(max(gap2, 0.0)) - rho[a] - rho[b] >= need:
                return False
    return True


@njit(**INLINE)
def _closest(b, c, f, a, e):
    """:func:`hybridpm.analysis.interference.closest_parameters` of one pair of segments."""
    inv_a = 1.0 / a if a > 0 else 0.0
    inv_e = 1.0 / e if e > 0 else 0.0
    s = min(max((b * f - c * e) / max(a * e - b * b, 1e-300), 0.0), 1.0)
    t = min(max((b * s + f) * inv_e, 0.0), 1.0)
    s = min(max((b * t - c) * inv_a, 0.0), 1.0)
    return s, t
