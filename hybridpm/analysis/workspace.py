"""The constant-orientation workspace: the platform positions reachable with one orientation.

The grid covers a box that provably holds every reachable position (leg lengths and
spherical-joint cones, :func:`search_box`); the inside intervals of every z grid line are
refined by bisection to a small fraction of a cell, so the volume error comes from the
x-y quadrature only, and its estimate compares grids of a half and a third of the
resolution.  The bounds are refined by a pattern search.  Lengths are in the unit of the
design's radii, angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..model.design import Design
from ..model.legs import MOTOR_LEGS, PISTON_LEGS
from ..model.pose import rotation_matrix
from .inputs import Progress, count_arg, orientation_arg
from .limits import stewart_counterpart
from .reachable import reachable_grid, reachable_positions

#: Largest grid resolution (nodes per axis) of a workspace.
MAX_RESOLUTION = 256
#: Bisection steps on each boundary bracket (a cell refined to 2**-12 of its size).
BISECTION_STEPS = 12


def search_box(design: Design, orientation=(0.0, 0.0, 0.0), *, stewart: bool = False) -> np.ndarray:
    """A box (3, 2) [[xmin, xmax], [ymin, ymax], [zmin, zmax]] holding the whole workspace.

    Every leg v must satisfy t = B_v - R p_v + d_v with |d_v| in its length range and d_v
    within the spherical-joint cone around the platform normal n; along a base axis e at
    angle phi to n, e . d_v therefore lies between the extremes of |d_v| cos(phi +- cone).
    The box is the intersection of these per-leg boxes (empty when some min > max).
    """
    if stewart:
        design = stewart_counterpart(design)
    R = rotation_matrix(np.concatenate([np.zeros(3), orientation_arg(orientation)]))
    centres = design.base_points - design.platform_points @ R.T
    phi = np.arccos(np.clip(R[:, 2], -1.0, 1.0))  # angle of each base axis to n = R[:, 2]
    cone = design.sphere_cone
    lo_cos = np.cos(np.minimum(np.pi, phi + cone))
    hi_cos = np.cos(np.maximum(0.0, phi - cone))
    lengths = np.empty((6, 2))
    # A piston reading is its length plus its offset.
    lengths[PISTON_LEGS] = np.asarray(design.piston_range) - design.derived.offsets[3:, None]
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
        [[xmin, xmax], [ymin, ymax], [zmin, zmax]] of the reachable set (NaN if empty);
        see ``refine_bounds`` of :func:`constant_orientation_workspace`.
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
    refine_bounds: bool = True,
    progress: Progress | None = None,
) -> PositionWorkspace:
    """Reachable positions of the platform with a fixed orientation.

    Parameters
    ----------
    design : Design
    orientation : array (3,)
        (roll, pitch, yaw), radians.
    resolution : int
        Grid nodes per axis (resolution**3 in all), 4 to ``MAX_RESOLUTION`` (256: about
        17 million nodes, a minute and 350 MB on one core).
    leg_radius : float, optional
        Leg cylinder radius for the interference check (see :mod:`hybridpm.limits`).
    stewart : bool
        Compute the workspace of the Stewart counterpart instead.
    refine_bounds : bool
        Refine the bounds by the pattern search (about 0.3 s here whatever the
        resolution: most of a coarse workspace's time); without, they are those of the
        refined boundary points ``lower`` and ``upper``, a cell or so inside in x and y.
    progress : callable(done, total), optional
        Called as the grid is evaluated.

    Returns
    -------
    PositionWorkspace
    """
    rpy = orientation_arg(orientation)
    n = count_arg("resolution", resolution, 4, MAX_RESOLUTION)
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
    lower, upper = (_pts(fine.axes, *ends) for ends in (fine.lower, fine.upper))
    if refine_bounds:
        bounds = _extremes(fine.inside, fine.axes, box, fine.h, check)
    else:
        refined = np.concatenate([lower, upper])
        bounds = np.stack([refined.min(axis=0), refined.max(axis=0)], axis=1)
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
