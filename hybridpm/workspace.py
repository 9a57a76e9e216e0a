"""Workspaces, accuracy, the Stewart comparison and design studies.

- Constant-orientation workspace: the platform positions reachable with one orientation,
  from a grid over a box that provably holds them all (leg lengths and spherical-joint
  cones), refined by bisection along the z grid lines: each column's inside intervals get
  their ends to a small fraction of a cell, so the volume error comes from the x-y
  quadrature only; its estimate compares the four interleaved half-resolution sums.
- Orientation workspace at one position: the roll/pitch/yaw set on a grid, the yaw range
  through yaw 0 with roll = pitch = 0, and the largest tilt towards every direction.
- Accuracy: platform error from actuator errors through the forward Jacobian, as the
  covariance of the error twist (dx, dy, dz, rx, ry, rz), its ellipsoids, and the worst
  case when every actuator error is bounded by its sigma.
- Stewart counterpart: six pistons on the same anchors (IK |A_v - B_v|, Jacobian rows
  [u, r x u]) with the same limits model (:func:`hybridpm.limits.stewart_counterpart`).
- Design study: those figures over a grid of inner and outer radii, over processes.

Lengths are in the unit of the design's radii, angles in radians.
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .design import MOTOR_LEGS, PISTON_LEGS, Design
from .jacobian import conditioning, forward_jacobian
from .kinematics import leg_vectors
from .limits import reachable_grid, reachable_mask, reachable_positions, stewart_counterpart
from .pose import as_batch, euler_from_matrix, rotation_matrix

#: Default actuator errors (1 sigma): 0.01 degree on a motor, 0.01 length unit on a piston.
DEFAULT_MOTOR_SIGMA = math.radians(0.01)
DEFAULT_PISTON_SIGMA = 0.01
#: Bisection steps on each boundary bracket (a cell refined to 2**-12 of its size).
BISECTION_STEPS = 12

Progress = Callable[[int, int], None]


def _orientation(orientation) -> np.ndarray:
    rpy = np.asarray(orientation, dtype=float)
    if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
        raise ValueError(
            f"orientation must be 3 finite angles (roll, pitch, yaw), got {orientation!r}"
        )
    return rpy


def _position(design: Design, position) -> np.ndarray:
    if position is None:
        return design.reset_pose[:3]
    pos = np.asarray(position, dtype=float)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise ValueError(f"position must be 3 finite coordinates, got {position!r}")
    return pos


def _count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


# --------------------------------------------------------------------------------------
# Constant-orientation workspace


def search_box(design: Design, orientation=(0.0, 0.0, 0.0), *, stewart: bool = False) -> np.ndarray:
    """A box (3, 2) [[xmin, xmax], [ymin, ymax], [zmin, zmax]] holding the whole workspace.

    Every leg v must satisfy t = B_v - R p_v + d_v with |d_v| in its length range and d_v
    within the spherical-joint cone around the platform normal n; along a base axis e at
    angle phi to n, e . d_v therefore lies between the extremes of |d_v| cos(phi +- cone).
    The box is the intersection of these per-leg boxes (empty when some min > max).
    """
    if stewart:
        design = stewart_counterpart(design)
    R = rotation_matrix(np.concatenate([np.zeros(3), _orientation(orientation)]))
    centres = design.base_points - design.platform_points @ R.T
    phi = np.arccos(np.clip(R[:, 2], -1.0, 1.0))  # angle of each base axis to n = R[:, 2]
    cone = design.sphere_cone
    lo_cos = np.cos(np.minimum(np.pi, phi + cone))
    hi_cos = np.cos(np.maximum(0.0, phi - cone))
    lengths = np.empty((6, 2))
    lengths[PISTON_LEGS] = design.piston_range
    lengths[MOTOR_LEGS] = design.leg_length_range
    lmin, lmax = lengths[:, :1], lengths[:, 1:]
    low = centres + np.minimum(lmin * lo_cos, lmax * lo_cos)
    high = centres + np.maximum(lmin * hi_cos, lmax * hi_cos)
    return np.stack([low.max(axis=0), high.min(axis=0)], axis=1)


@dataclass(frozen=True)
class PositionWorkspace:
    """The constant-orientation workspace of a design.

    Attributes
    ----------
    orientation : array (3,)
        (roll, pitch, yaw), radians.
    axes : tuple of three arrays (n,)
        Grid node coordinates along x, y and z (cell centres of ``box``).
    inside : array (n, n, n) of bool
        True at reachable nodes.
    volume, volume_error : float
        Refined volume (length^3) and its error estimate.
    bounds : array (3, 2)
        [[xmin, xmax], [ymin, ymax], [zmin, zmax]] of the reachable set (NaN if empty).
    lower, upper : arrays (K, 3)
        Refined boundary points: the lower and upper ends of the inside intervals of every
        z grid line, each within h_z 2**-(BISECTION_STEPS + 1) of the boundary.
    box : array (3, 2)
        The search box (:func:`search_box`).
    """

    orientation: np.ndarray
    axes: tuple
    inside: np.ndarray
    volume: float
    volume_error: float
    bounds: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    box: np.ndarray

    @property
    def surface(self) -> np.ndarray:
        """All refined boundary points (``lower`` then ``upper``), shape (K, 3)."""
        return np.concatenate([self.lower, self.upper])

    @property
    def cell(self) -> np.ndarray:
        """Grid spacing along x, y, z, shape (3,)."""
        return np.array([_spacing(a) for a in self.axes])

    @property
    def grid_volume(self) -> float:
        """Unrefined volume: reachable nodes times the cell volume."""
        return float(self.inside.sum() * np.prod(self.cell))

    @property
    def points(self) -> np.ndarray:
        """Reachable grid nodes, shape (M, 3)."""
        idx = np.nonzero(self.inside)
        return np.stack([self.axes[k][idx[k]] for k in range(3)], axis=1)

    def poses(self) -> np.ndarray:
        """Reachable grid nodes as poses with the workspace's orientation, shape (M, 6)."""
        pts = self.points
        return np.concatenate([pts, np.broadcast_to(self.orientation, (len(pts), 3))], axis=1)


def _spacing(axis: np.ndarray) -> float:
    return float(axis[1] - axis[0]) if axis.size > 1 else 0.0


def constant_orientation_workspace(
    design: Design,
    orientation=(0.0, 0.0, 0.0),
    resolution: int = 64,
    *,
    leg_radius: float | None = None,
    stewart: bool = False,
    progress: Progress | None = None,
) -> PositionWorkspace:
    """Reachable positions of the platform with a fixed orientation.

    Parameters
    ----------
    design : Design
    orientation : array (3,)
        (roll, pitch, yaw), radians.
    resolution : int
        Grid nodes per axis (resolution**3 in all), at least 4.
    leg_radius : float, optional
        Leg cylinder radius for the interference check (see :mod:`hybridpm.limits`).
    stewart : bool
        Compute the workspace of the Stewart counterpart instead.
    progress : callable(done, total), optional
        Called as the grid is evaluated.

    Returns
    -------
    PositionWorkspace
    """
    rpy = _orientation(orientation)
    n = _count("resolution", resolution, 4)
    box = search_box(design, rpy, stewart=stewart)

    def check(points: np.ndarray) -> np.ndarray:
        return reachable_positions(design, rpy, points, leg_radius, stewart=stewart)

    def grid(axes: tuple) -> np.ndarray:
        return reachable_grid(design, rpy, axes, leg_radius, stewart=stewart)

    if np.any(box[:, 0] >= box[:, 1]):
        if progress:
            progress(1, 1)
        nothing = np.zeros((n, n, n), dtype=bool)
        return _empty(rpy, tuple(np.full(n, np.nan) for _ in range(3)), nothing, box)
    fine = _columns(box, n, check, grid, progress)
    if not fine.inside.any():
        return _empty(rpy, fine.axes, fine.inside, box)
    volume = fine.volume
    # Error estimate, on the safe side: the largest change from grids of a half and a
    # third of the resolution (an overestimate for first-order or better convergence; two
    # levels guard against one matching by chance), plus three times the root sum square
    # of the cells' midpoint-rule error indicators h^2/8 |second differences| (the errors
    # at the kinks of the column lengths, summed as if of random sign), plus the
    # bisection tolerance.
    coarse = [_columns(box, max(2, n // k), check, grid, None).volume for k in (2, 3)]
    area = fine.h[0] * fine.h[1]
    L = np.pad(fine.lengths, 1)
    centre = 2.0 * L[1:-1, 1:-1]
    second = np.abs(L[2:, 1:-1] + L[:-2, 1:-1] - centre) + np.abs(
        L[1:-1, 2:] + L[1:-1, :-2] - centre
    )
    indicators = 3.0 * area / 8.0 * math.sqrt(float(np.sum(second**2)))
    ends = len(fine.lower[2]) + len(fine.upper[2])
    tolerance = ends * area * fine.h[2] * 2.0**-BISECTION_STEPS
    volume_error = max(abs(volume - c) for c in coarse) + indicators + tolerance
    bounds = _extremes(fine.inside, fine.axes, box, fine.h, check)
    lower, upper = (_pts(fine.axes, *ends) for ends in (fine.lower, fine.upper))
    return PositionWorkspace(
        rpy, fine.axes, fine.inside, volume, float(volume_error), bounds, lower, upper, box
    )


def _empty(rpy, axes, inside, box) -> PositionWorkspace:
    nan, none = np.full((3, 2), np.nan), np.empty((0, 3))
    return PositionWorkspace(rpy, axes, inside, 0.0, 0.0, nan, none, none, box)


class _Columns(NamedTuple):
    axes: tuple
    h: np.ndarray
    inside: np.ndarray
    lower: tuple
    upper: tuple
    lengths: np.ndarray
    volume: float


def _columns(box: np.ndarray, n: int, check, grid, progress: Progress | None) -> _Columns:
    """Grid of n**3 cell centres of ``box``, its verdicts and refined z grid lines.

    ``check(points)`` and ``grid(axes)`` give the verdicts at points (M, 3) and on a grid.
    """
    h = (box[:, 1] - box[:, 0]) / n
    axes = tuple(box[k, 0] + (np.arange(n) + 0.5) * h[k] for k in range(3))
    inside = np.empty((n, n, n), dtype=bool)
    # Slabs of constant x give the progress steps.
    slab = max(1, n // 16)
    for start in range(0, n, slab):
        inside[start : start + slab] = grid((axes[0][start : start + slab], axes[1], axes[2]))
        if progress:
            progress(min(start + slab, n), n)
    lower, upper = _column_ends(inside, axes, box, h, check)
    lengths = np.zeros((n, n))
    np.add.at(lengths, (upper[0], upper[1]), upper[2])
    np.subtract.at(lengths, (lower[0], lower[1]), lower[2])
    return _Columns(axes, h, inside, lower, upper, lengths, float(lengths.sum() * h[0] * h[1]))


def _bisect(check, p_in: np.ndarray, p_out: np.ndarray, steps: int = BISECTION_STEPS):
    """Brackets (M, 3) of reachable ``p_in`` and unreachable ``p_out`` points, halved
    ``steps`` times; returns the narrowed (p_in, p_out)."""
    for _ in range(steps):
        mid = 0.5 * (p_in + p_out)
        ok = check(mid)[:, None]
        p_in = np.where(ok, mid, p_in)
        p_out = np.where(ok, p_out, mid)
    return p_in, p_out


def _column_ends(inside, axes, box, h, check):
    """Refined z of the lower and upper ends of every inside run of every z grid line.

    Returns two triples (i, j, z): grid indices of the line and the end heights.
    """
    before = np.zeros_like(inside)
    before[:, :, 1:] = inside[:, :, :-1]
    after = np.zeros_like(inside)
    after[:, :, :-1] = inside[:, :, 1:]
    groups = []
    for starts, step in ((inside & ~before, -1.0), (inside & ~after, 1.0)):
        i, j, k = np.nonzero(starts)
        z_in = axes[2][k]
        # Past the last node the bracket ends at the box face: nothing reachable lies
        # outside the box.
        z_out = np.clip(z_in + step * h[2], box[2, 0], box[2, 1])
        groups.append((i, j, _pts(axes, i, j, z_in), _pts(axes, i, j, z_out)))
    p_in, p_out = _bisect(
        check, np.concatenate([g[2] for g in groups]), np.concatenate([g[3] for g in groups])
    )
    z = 0.5 * (p_in[:, 2] + p_out[:, 2])
    m = len(groups[0][0])
    return (groups[0][0], groups[0][1], z[:m]), (groups[1][0], groups[1][1], z[m:])


def _pts(axes, i, j, z):
    return np.stack([axes[0][i], axes[1][j], z], axis=1)


#: Zoom levels of the pattern search for the bounds, each halving the search window.
ZOOM_LEVELS = 8
_OFFSETS = np.stack(np.meshgrid(np.linspace(-1, 1, 5), np.linspace(-1, 1, 5)), -1).reshape(-1, 2)
#: The six searches of the bounds: (axis, sign), sign -1 for the minimum.
_SIDES = tuple((axis, sign) for axis in range(3) for sign in (-1.0, 1.0))


def _extremes(inside, axes, box, h, check) -> np.ndarray:
    """Refined bounds (3, 2) of the reachable set, all six searched together.

    Start: for each side, the grid lines whose outermost reachable node is within two
    nodes of the overall outermost one, bisected to the next node out (or the box face).
    Then a pattern search: around the best point so far, 5 x 5 parallel lines within a
    window that halves at every level are bisected across a bracket of +-2 windows along
    the axis; this finds extremes on sharp rims too, where grid lines are O(h) off.
    """
    starts, ends, groups = [], [], []
    for g, (axis, sign) in enumerate(_SIDES):
        lines = np.moveaxis(inside, axis, -1)
        n = lines.shape[-1]
        index = np.arange(n)
        if sign > 0:
            ext = np.where(lines, index, -1).max(axis=-1)
        else:
            ext = np.where(lines, index, n).min(axis=-1)
        valid = (ext >= 0) & (ext < n)
        sel = np.nonzero(valid & (sign * ext >= (sign * ext[valid]).max() - 2))
        others = [k for k in range(3) if k != axis]
        p_in = np.empty((len(sel[0]), 3))
        p_in[:, others[0]] = axes[others[0]][sel[0]]
        p_in[:, others[1]] = axes[others[1]][sel[1]]
        p_in[:, axis] = axes[axis][ext[sel]]
        p_out = p_in.copy()
        p_out[:, axis] += sign * h[axis]
        starts.append(p_in)
        ends.append(p_out)
        groups.append(np.full(len(p_in), g))
    best = _best_per_side(check, starts, ends, groups, box, np.zeros(6, dtype=bool))
    width = float(np.max(h))
    for _ in range(ZOOM_LEVELS):
        starts, ends, groups = [], [], []
        for g, (axis, sign) in enumerate(_SIDES):
            others = [k for k in range(3) if k != axis]
            p = np.tile(best[g], (len(_OFFSETS), 1))
            p[:, others] += _OFFSETS * width
            p_out = p.copy()
            p[:, axis] -= sign * 2.0 * width
            p_out[:, axis] += sign * 2.0 * width
            starts.append(p)
            ends.append(p_out)
            groups.append(np.full(len(p), g))
        best = _best_per_side(check, starts, ends, groups, box, np.ones(6, dtype=bool), best)
        width /= 2.0
    return np.array([[best[2 * k][k], best[2 * k + 1][k]] for k in range(3)])


def _best_per_side(check, starts, ends, groups, box, verify, best=None) -> np.ndarray:
    """Bisect the brackets of all sides at once; the outermost reachable point per side.

    ``verify`` marks sides whose start points must first be checked (they may lie
    outside); ends beyond the box are moved onto its face, which nothing reachable passes.
    """
    p_in, p_out, g = np.concatenate(starts), np.concatenate(ends), np.concatenate(groups)
    p_in = np.clip(p_in, box[:, 0], box[:, 1])
    p_out = np.clip(p_out, box[:, 0], box[:, 1])
    keep = ~verify[g] | check(p_in)
    p_in, _ = _bisect(check, p_in[keep], p_out[keep])
    g = g[keep]
    out = np.empty((len(_SIDES), 3)) if best is None else best.copy()
    for k, (axis, sign) in enumerate(_SIDES):
        cand = p_in[g == k]
        if len(cand):
            i = np.argmax(sign * cand[:, axis])
            if best is None or sign * cand[i, axis] > sign * out[k, axis]:
                out[k] = cand[i]
    return out


# --------------------------------------------------------------------------------------
# Orientation workspace


class YawRange(NamedTuple):
    """Yaw interval (radians) reachable without a gap from yaw 0; NaN when yaw 0 is not.

    ``full`` is True when every yaw is reachable (then low, high = -pi, pi).
    """

    low: float
    high: float
    full: bool


def _poses(position: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    return np.concatenate([np.broadcast_to(position, (len(rpy), 3)), rpy], axis=1)


def yaw_range(
    design: Design,
    position=None,
    roll: float = 0.0,
    pitch: float = 0.0,
    *,
    leg_radius: float | None = None,
    stewart: bool = False,
    samples: int = 720,
    steps: int = 40,
) -> YawRange:
    """The yaw range through yaw 0 at a position, with roll and pitch fixed.

    Yaw is scanned at ``samples`` equal steps over a full turn; both ends of the run of
    reachable samples through 0 are then bisected ``steps`` times.  ``position`` defaults
    to the reset position (0, 0, stroke).  The ends are unwrapped angles: ``high`` may
    exceed pi when the range passes the half turn.
    """
    pos = _position(design, position)
    m = _count("samples", samples, 8)
    yaws = 2.0 * np.pi * (np.arange(m) - m // 2) / m  # index m // 2 is yaw 0

    def check(yaw: np.ndarray) -> np.ndarray:
        rpy = np.stack([np.full_like(yaw, roll), np.full_like(yaw, pitch), yaw], axis=1)
        return reachable_mask(design, _poses(pos, rpy), leg_radius, stewart=stewart)

    ok = check(yaws)
    zero = m // 2
    if not ok[zero]:
        return YawRange(math.nan, math.nan, False)
    if ok.all():
        return YawRange(-math.pi, math.pi, True)
    ring = np.roll(ok, -zero)  # ring[k] is yaw k * 2 pi / m
    up = int(np.argmin(ring))  # first unreachable step going up
    down = int(np.argmin(ring[::-1][:-1]))  # ... going down (ring reversed, 0 dropped)
    step = 2.0 * np.pi / m
    p_in = np.array([(up - 1) * step, -down * step])
    p_out = np.array([up * step, -(down + 1) * step])
    for _ in range(_count("steps", steps, 0)):
        mid = 0.5 * (p_in + p_out)
        good = check(mid)
        p_in = np.where(good, mid, p_in)
        p_out = np.where(good, p_out, mid)
    return YawRange(float(p_in[1]), float(p_in[0]), False)


def tilt_poses(position, azimuth, tilt, yaw: float = 0.0) -> np.ndarray:
    """Poses (N, 6) tilted by ``tilt`` (radians) towards ``azimuth`` (radians), arrays (N,).

    The orientation is a rotation about the horizontal axis (-sin a, cos a, 0), which
    turns the platform normal towards (cos a, sin a, 0), after a yaw ``yaw``.
    """
    az, tl = np.broadcast_arrays(np.asarray(azimuth, float), np.asarray(tilt, float))
    az, tl = az.reshape(-1), tl.reshape(-1)
    # Rodrigues: R = I + sin(t) K + (1 - cos(t)) K^2 with K the cross matrix of the axis.
    kx, ky = -np.sin(az), np.cos(az)
    K = np.zeros((az.size, 3, 3))
    K[:, 0, 2], K[:, 2, 0] = ky, -ky
    K[:, 1, 2], K[:, 2, 1] = -kx, kx
    R = np.eye(3) + np.sin(tl)[:, None, None] * K + (1 - np.cos(tl))[:, None, None] * (K @ K)
    R = R @ rotation_matrix([0.0, 0.0, 0.0, 0.0, 0.0, yaw])
    return _poses(np.asarray(position, dtype=float), euler_from_matrix(R))


def tilt_limits(
    design: Design,
    position=None,
    directions: int = 72,
    yaw: float = 0.0,
    *,
    leg_radius: float | None = None,
    stewart: bool = False,
    samples: int = 180,
    steps: int = 30,
) -> tuple[np.ndarray, np.ndarray]:
    """The largest tilt reachable without a gap towards each of ``directions`` azimuths.

    Tilts (see :func:`tilt_poses`) are scanned from 0 to pi in ``samples`` steps, then the
    first failure is bisected ``steps`` times.  Returns azimuths (K,) and largest tilts
    (K,), radians; NaN where the untilted pose is unreachable.
    """
    pos = _position(design, position)
    k = _count("directions", directions, 1)
    m = _count("samples", samples, 2)
    azimuth = 2.0 * np.pi * np.arange(k) / k
    tilts = np.pi * np.arange(m + 1) / m

    def check(az: np.ndarray, tl: np.ndarray) -> np.ndarray:
        poses = tilt_poses(pos, az, tl, yaw)
        return reachable_mask(design, poses, leg_radius, stewart=stewart).reshape(az.shape)

    ok = check(*np.meshgrid(azimuth, tilts, indexing="ij"))
    first_bad = np.where(ok.all(axis=1), m + 1, np.argmin(ok, axis=1))
    p_in = np.where(first_bad > 0, tilts[np.maximum(first_bad - 1, 0)], np.nan)
    p_out = np.where(first_bad <= m, tilts[np.minimum(first_bad, m)], np.nan)
    todo = np.isfinite(p_in) & np.isfinite(p_out)
    for _ in range(_count("steps", steps, 0)):
        mid = 0.5 * (p_in[todo] + p_out[todo])
        good = check(azimuth[todo], mid)
        p_in[todo] = np.where(good, mid, p_in[todo])
        p_out[todo] = np.where(good, p_out[todo], mid)
    return azimuth, p_in


@dataclass(frozen=True)
class OrientationWorkspace:
    """The reachable orientations at one position.

    Attributes
    ----------
    position : array (3,)
    roll, pitch, yaw : arrays (n,)
        Grid axes (radians): roll and yaw over [-pi, pi), pitch over (-pi/2, pi/2).
    inside : array (n, n, n) of bool
        True where (roll[i], pitch[j], yaw[k]) is reachable.
    fraction : float
        Share of all orientations that is reachable (grid cells weighted by cos(pitch),
        the density of the uniform measure on rotations in these angles).
    yaw_range : YawRange
        With roll = pitch = 0 (:func:`yaw_range`).
    azimuth, max_tilt : arrays (K,)
        :func:`tilt_limits` at yaw 0.
    """

    position: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    inside: np.ndarray
    fraction: float
    yaw_range: YawRange
    azimuth: np.ndarray
    max_tilt: np.ndarray


def orientation_workspace(
    design: Design,
    position=None,
    resolution: int = 36,
    *,
    leg_radius: float | None = None,
    stewart: bool = False,
    directions: int = 72,
) -> OrientationWorkspace:
    """Reachable roll/pitch/yaw set at ``position`` (default the reset position).

    The grid has ``resolution`` cells per angle (cell centres), so resolution**3 poses.
    """
    pos = _position(design, position)
    n = _count("resolution", resolution, 2)
    full = 2.0 * np.pi * (np.arange(n) + 0.5) / n - np.pi
    pitch = np.pi * (np.arange(n) + 0.5) / n - np.pi / 2
    grid = np.stack(np.meshgrid(full, pitch, full, indexing="ij"), axis=-1).reshape(-1, 3)
    inside = reachable_mask(design, _poses(pos, grid), leg_radius, stewart=stewart)
    inside = inside.reshape(n, n, n)
    weight = np.cos(pitch)[None, :, None]
    fraction = float(np.sum(inside * weight) / (n * n * np.sum(weight)))
    opts = {"leg_radius": leg_radius, "stewart": stewart}
    yr = yaw_range(design, pos, **opts)
    azimuth, max_tilt = tilt_limits(design, pos, directions, **opts)
    return OrientationWorkspace(pos, full, pitch, full, inside, fraction, yr, azimuth, max_tilt)


# --------------------------------------------------------------------------------------
# Stewart counterpart, accuracy, dexterity


def stewart_inverse_kinematics(design: Design, poses) -> np.ndarray:
    """Leg lengths |A_v - B_v| of the Stewart counterpart, legs 1..6, (6,) or (N, 6)."""
    return np.linalg.norm(leg_vectors(design, poses), axis=-1)


def stewart_inverse_jacobian(design: Design, poses) -> np.ndarray:
    """Matrix with leg rates = J^-1 (v, omega) for the Stewart counterpart, (6, 6) or (N, 6, 6).

    Row v is [u_v, (R p_v) x u_v] with u_v the unit leg vector; columns as in
    :func:`hybridpm.jacobian.constraint_jacobians`.
    """
    arr, single = as_batch(poses, 6)
    d = leg_vectors(design, arr)
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    arm = np.einsum("nij,vj->nvi", rotation_matrix(arr), design.platform_points)
    out = np.concatenate([u, np.cross(arm, u)], axis=-1)
    return out[0] if single else out


def stewart_forward_jacobian(design: Design, poses) -> np.ndarray:
    """Matrix with (v, omega) = J leg rates for the Stewart counterpart, (6, 6) or (N, 6, 6)."""
    return np.linalg.inv(stewart_inverse_jacobian(design, poses))


def dexterity(design: Design, poses, *, stewart: bool = False) -> np.ndarray:
    """Inverse condition number (0 singular .. 1 isotropic) of the homogeneous inverse
    Jacobian at poses (6,) or (N, 6); rotations weighted by the characteristic length."""
    if not stewart:
        return conditioning(design, poses)[0]
    h = stewart_inverse_jacobian(design, poses).copy()
    h[..., :, 3:] /= design.characteristic_length
    sv = np.linalg.svd(h, compute_uv=False)
    return sv[..., -1] / sv[..., 0]


@dataclass(frozen=True)
class ErrorEllipsoid:
    """Platform error from independent actuator errors, to first order.

    Attributes (leading N dropped for one pose)
    ----------
    covariance : array (N, 6, 6)
        Covariance of the error twist (dx, dy, dz, rx, ry, rz): position in length^2,
        small rotation vector (base frame) in rad^2.
    position_axes, orientation_axes : arrays (N, 3)
        Standard deviations along the principal axes, largest first (the semi-axes of
        the 1-sigma ellipsoids); length and radians.
    position_directions, orientation_directions : arrays (N, 3, 3)
        Unit principal directions, as columns in the order of the axes.
    position_worst, orientation_worst : arrays (N,)
        Largest position error norm (length) and rotation angle (radians) when every
        actuator error lies anywhere within +-sigma (the worst corner of that box).
    """

    covariance: np.ndarray
    position_axes: np.ndarray
    position_directions: np.ndarray
    orientation_axes: np.ndarray
    orientation_directions: np.ndarray
    position_worst: np.ndarray
    orientation_worst: np.ndarray


def _sigma(name: str, value: float) -> float:
    s = float(value)
    if not (math.isfinite(s) and s >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return s


_CORNERS = np.array(list(itertools.product((-1.0, 1.0), repeat=6))).T  # (6, 64)


def error_ellipsoid(
    design: Design,
    poses,
    motor_sigma: float = DEFAULT_MOTOR_SIGMA,
    piston_sigma: float = DEFAULT_PISTON_SIGMA,
    *,
    stewart: bool = False,
) -> ErrorEllipsoid:
    """Error ellipsoids of the platform at poses (6,) or (N, 6).

    Parameters
    ----------
    motor_sigma : float
        Standard deviation of each motor angle (radians).
    piston_sigma : float
        Standard deviation of each piston length (length).
    stewart : bool
        For the Stewart counterpart: six pistons, all with ``piston_sigma``
        (``motor_sigma`` is not used).

    The error twist is J dq with J the forward Jacobian
    (:func:`hybridpm.jacobian.forward_jacobian`), so its covariance is J S J^T with
    S = diag(sigma^2).  Raises ``numpy.linalg.LinAlgError`` at a singular pose.
    """
    ms, ps = _sigma("motor_sigma", motor_sigma), _sigma("piston_sigma", piston_sigma)
    arr, single = as_batch(poses, 6)
    if stewart:
        J = stewart_forward_jacobian(design, arr)
        sigma = np.full(6, ps)
    else:
        J = forward_jacobian(design, arr)
        sigma = np.array([ms] * 3 + [ps] * 3)
    Js = J * sigma
    cov = Js @ np.swapaxes(Js, -1, -2)
    fields = []
    for block in (slice(0, 3), slice(3, 6)):
        val, vec = np.linalg.eigh(cov[:, block, block])
        fields += [np.sqrt(np.maximum(val[:, ::-1], 0.0)), vec[:, :, ::-1]]
    corners = Js @ _CORNERS  # (N, 6, 64): error twists at the corners of the box
    worst = [np.linalg.norm(corners[:, b], axis=1).max(axis=1) for b in (slice(0, 3), slice(3, 6))]
    out = [cov, *fields, *worst]
    if single:
        out = [f[0] for f in out]
    return ErrorEllipsoid(*out)


# --------------------------------------------------------------------------------------
# Design study


#: Roll angle (radians) of the second, tilted workspace of a design study.
STUDY_ROLL = math.radians(15.0)
#: Columns of a design-study row, in order.
STUDY_COLUMNS = (
    "inner_radius",
    "outer_radius",
    "stroke",
    "volume",
    "volume_error",
    "volume_roll15",
    "orientation_fraction",
    "yaw_low_deg",
    "yaw_high_deg",
    "yaw_span_deg",
    "min_tilt_deg",
    "piston_position_error",
    "piston_orientation_error_deg",
    "motor_position_error",
    "motor_orientation_error_deg",
    "dexterity_reset",
    "dexterity_mean",
)


def study_design(
    design: Design,
    resolution: int = 24,
    motor_sigma: float = DEFAULT_MOTOR_SIGMA,
    piston_sigma: float = DEFAULT_PISTON_SIGMA,
    leg_radius: float | None = None,
    *,
    stewart: bool = False,
) -> dict:
    """The design-study figures of one design, keyed by ``STUDY_COLUMNS``.

    Workspace volume at orientation 0 (with its error estimate) and at roll
    ``STUDY_ROLL``; at the reset position: the reachable share of all orientations
    (16^3 grid), the yaw range and the smallest of the largest tilts over 36 directions;
    at the reset pose the 1-sigma errors (largest semi-axes) caused by the pistons alone
    and by the motors alone (inf where the Jacobian is singular, NaN for the motors of a
    Stewart platform); dexterity at the reset
    pose and its mean over the reachable grid nodes at orientation 0.
    """
    opts = {"leg_radius": leg_radius, "stewart": stewart}
    ws = constant_orientation_workspace(design, resolution=resolution, **opts)
    tilted = constant_orientation_workspace(design, (STUDY_ROLL, 0.0, 0.0), resolution, **opts)
    ow = orientation_workspace(design, resolution=16, directions=36, **opts)
    reset = design.reset_pose
    errors = []
    for ms, ps in ((0.0, piston_sigma), (motor_sigma, 0.0)):
        if stewart and ps == 0.0:
            errors += [math.nan, math.nan]  # a Stewart platform has no motors
            continue
        try:
            e = error_ellipsoid(design, reset, ms, ps, stewart=stewart)
            errors += [float(e.position_axes[0]), math.degrees(e.orientation_axes[0])]
        except np.linalg.LinAlgError:
            errors += [math.inf, math.inf]
    poses = ws.poses()
    dex = dexterity(design, poses, stewart=stewart) if len(poses) else np.array([np.nan])
    deg = math.degrees
    yr = ow.yaw_range
    values = [
        design.inner_radius,
        design.outer_radius,
        design.stroke,
        ws.volume,
        ws.volume_error,
        tilted.volume,
        ow.fraction,
        deg(yr.low),
        deg(yr.high),
        deg(yr.high - yr.low),
        deg(float(np.min(ow.max_tilt))),
        *errors,
        float(dexterity(design, reset, stewart=stewart)),
        float(np.mean(dex)),
    ]
    return dict(zip(STUDY_COLUMNS, values, strict=True))


def _study_task(args: tuple) -> dict:
    design, kwargs = args
    return study_design(design, **kwargs)


def design_study(
    inner_radii: Sequence[float],
    outer_radii: Sequence[float],
    stroke: float = 2000.0,
    *,
    resolution: int = 24,
    motor_sigma: float = DEFAULT_MOTOR_SIGMA,
    piston_sigma: float = DEFAULT_PISTON_SIGMA,
    leg_radius: float | None = None,
    stewart: bool = False,
    workers: int | None = None,
    progress: Progress | None = None,
) -> list[dict]:
    """:func:`study_design` over every pair of radii with outer > inner, in parallel.

    Parameters
    ----------
    inner_radii, outer_radii : sequences of float
        Radii to combine; pairs with outer <= inner are skipped.
    workers : int, optional
        Processes to use (default: the CPU count); 1 runs in this process.  Workers are
        spawned, so a script that calls this must keep its top-level work under
        ``if __name__ == "__main__":``.
    progress : callable(done, total), optional
        Called after each design.

    Returns
    -------
    list of dict
        One row per design, in the order inner radius, then outer radius.
    """
    inner = [float(r) for r in inner_radii]
    outer = [float(r) for r in outer_radii]
    designs = [Design(a, b, stroke) for a in inner for b in outer if b > a]
    if not designs:
        raise ValueError("no pair of radii with outer_radius > inner_radius")
    count = (os.cpu_count() or 1) if workers is None else _count("workers", workers, 1)
    kwargs = {
        "resolution": resolution,
        "motor_sigma": motor_sigma,
        "piston_sigma": piston_sigma,
        "leg_radius": leg_radius,
        "stewart": stewart,
    }
    tasks = [(d, kwargs) for d in designs]
    rows: list[dict | None] = [None] * len(tasks)
    if count == 1:
        for i, task in enumerate(tasks):
            rows[i] = _study_task(task)
            if progress:
                progress(i + 1, len(tasks))
        return rows
    # Spawned, not forked, workers: a fork would inherit the thread pool of
    # hybridpm.parallel without its threads, and the first chunked check would hang.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(count, len(tasks)), mp_context=context) as pool:
        futures = {pool.submit(_study_task, task): i for i, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), start=1):
            rows[futures[future]] = future.result()
            if progress:
                progress(done, len(tasks))
    return rows
