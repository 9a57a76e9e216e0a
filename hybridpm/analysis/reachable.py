"""The lean reachability path: yes-or-no verdicts for many poses, the same as
:func:`hybridpm.analysis.limits.check_limits` gives, chunked over every core and with the
trigonometry replaced by comparisons of cosines (for workspaces of a million poses)."""

from __future__ import annotations

import math

import numpy as np

from ..model.design import Design
from ..model.legs import MOTOR_LEGS, PISTON_LEGS
from ..model.pose import as_batch, rotation_matrix, wrap_reading
from ..parallel import for_chunks
from .interference import CHUNK, leg_components, pair_gaps
from .limits import leg_radius_arg, stewart_counterpart


class _Bounds:
    """The limits of a design as the constants compared by the lean path."""

    def __init__(self, design: Design, leg_radius: float):
        data = design.derived
        lo = np.empty(6)
        hi = np.empty(6)
        # A piston reading is its length plus the offset.
        lo[PISTON_LEGS] = np.maximum(design.piston_range[0] - data.offsets[3:], 0.0)
        hi[PISTON_LEGS] = design.piston_range[1] - data.offsets[3:]
        lo[MOTOR_LEGS], hi[MOTOR_LEGS] = design.leg_length_range
        self.len2_lo, self.len2_hi = (lo**2)[:, None], (np.maximum(hi, 0.0) ** 2)[:, None]
        # a24 in [lo, hi] <=> cos(hi) |d| <= d . u <= cos(lo) |d|.
        self.cos_u_lo = math.cos(design.ujoint_range[1])
        self.cos_u_hi = math.cos(design.ujoint_range[0])
        self.cos_cone = math.cos(design.sphere_cone)
        self.axes = _columns_of(data.joint_axes)
        m = MOTOR_LEGS
        self.tangent, self.normal = _columns_of(data.tangents[m]), _columns_of(data.normals[m])
        self.motor_offsets = data.offsets[:3, None] if data.has_offsets else None
        self.motor_lo, self.motor_hi = design.motor_range
        self.motor_free = self.motor_lo <= -math.pi and self.motor_hi >= math.pi
        self.contact2 = (2.0 * leg_radius) ** 2


def _columns_of(directions: np.ndarray) -> tuple:
    """The x, y, z components of directions (k, 3) as (k, 1) columns, None where all zero
    (so the thesis design's radial axes and its e2 = z skip the products with 0)."""
    return tuple(
        directions[:, c : c + 1] if np.any(directions[:, c] != 0.0) else None for c in range(3)
    )


def _dot(components: tuple, columns: tuple):
    """Sum of component x column over the non-zero columns of :func:`_columns_of`."""
    total = 0.0
    for comp, col in zip(components, columns, strict=True):
        if col is not None:
            total = total + comp * col
    return total


def _lengths_ok(lim: _Bounds, len2: np.ndarray) -> np.ndarray:
    return ~np.any((len2 < lim.len2_lo) | (len2 > lim.len2_hi), axis=0)


def _angles_ok(lim: _Bounds, dx, dy, dz, len2, normal) -> np.ndarray:
    """Lean U-joint, spherical-joint and motor checks on leg components (6, m)."""
    length = np.sqrt(len2)
    axial = _dot((dx, dy, dz), lim.axes)
    bad = axial < lim.cos_u_lo * length
    bad |= axial > lim.cos_u_hi * length
    along = dx * normal[0] + dy * normal[1] + dz * normal[2]
    bad |= along < lim.cos_cone * length
    if not lim.motor_free:
        m = (dx[MOTOR_LEGS], dy[MOTOR_LEGS], dz[MOTOR_LEGS])
        theta = np.arctan2(_dot(m, lim.normal), _dot(m, lim.tangent))
        if lim.motor_offsets is not None:
            theta = wrap_reading(theta + lim.motor_offsets)
        bad[MOTOR_LEGS] |= (theta < lim.motor_lo) | (theta > lim.motor_hi)
    return ~np.any(bad, axis=0)


def _joints_chunk(design: Design, lim: _Bounds, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Lean check of every limit but interference for one chunk."""
    dx, dy, dz = leg_components(design, R, t)
    len2 = dx * dx
    len2 += dy * dy
    len2 += dz * dz
    ok = _lengths_ok(lim, len2)
    # The angle checks only for the poses whose leg lengths fit, often under half.
    idx = np.flatnonzero(ok)
    normal = R[:, 2] if R.ndim == 2 else R[idx, :, 2].T[:, None, :]
    ok[idx] = _angles_ok(lim, dx[:, idx], dy[:, idx], dz[:, idx], len2[:, idx], normal)
    return ok


def _clear_chunk(design: Design, lim: _Bounds, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Lean interference check for one chunk: True where no two legs touch."""
    d = leg_components(design, R, t)
    len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    clear = np.ones(t.shape[0], dtype=bool)
    for gap2 in pair_gaps(design, d, len2):
        clear &= np.min(gap2, axis=0) >= lim.contact2
    return clear


def _clear_survivors(
    design: Design, lim: _Bounds, rotations, t: np.ndarray, ok: np.ndarray
) -> None:
    """Interference, the costly check, on the poses still ``ok`` (in place), gathered
    into full chunks; ``rotations(index)`` gives R for those rows of t (n, 3)."""
    if lim.contact2 <= 0.0:
        return
    idx = np.flatnonzero(ok)

    def clear(rows: slice) -> None:
        sel = idx[rows]
        ok[sel] = _clear_chunk(design, lim, rotations(sel), t[sel])

    for_chunks(clear, idx.size, CHUNK)


def _lean(design: Design, radius: float, rotations, t: np.ndarray) -> np.ndarray:
    """Lean verdicts for positions t (n, 3); ``rotations(index)`` gives R for those rows."""
    lim = _Bounds(design, radius)
    ok = np.empty(t.shape[0], dtype=bool)

    def joints(rows: slice) -> None:
        ok[rows] = _joints_chunk(design, lim, rotations(rows), t[rows])

    for_chunks(joints, t.shape[0], CHUNK)
    _clear_survivors(design, lim, rotations, t, ok)
    return ok


def reachable_mask(
    design: Design, poses, leg_radius: float | None = None, *, stewart: bool = False
) -> np.ndarray:
    """True where poses (6,) or (N, 6) are reachable; same verdict as :func:`check_limits`.

    Non-finite poses are unreachable.  Returns a bool or an (N,) bool array.
    """
    radius = leg_radius_arg(design, leg_radius)
    if stewart:
        design = stewart_counterpart(design)
    arr, single = as_batch(poses, 6)
    finite = np.all(np.isfinite(arr), axis=1)
    safe = np.where(finite[:, None], arr, design.reset_pose)
    out = _lean(design, radius, lambda rows: rotation_matrix(safe[rows]), safe[:, :3])
    out &= finite
    return bool(out[0]) if single else out


def _fixed_rotation(orientation) -> np.ndarray:
    rpy = np.asarray(orientation, dtype=float)
    if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
        raise ValueError(f"orientation must be 3 finite angles, got {orientation!r}")
    return rotation_matrix(np.concatenate([[0.0, 0.0, 0.0], rpy]))


def reachable_positions(
    design: Design,
    orientation,
    positions,
    leg_radius: float | None = None,
    *,
    stewart: bool = False,
) -> np.ndarray:
    """True where the platform can sit at ``positions`` with one fixed orientation.

    Parameters
    ----------
    orientation : array (3,)
        (roll, pitch, yaw) in radians.
    positions : array (3,) or (N, 3)
        Platform-frame origins (length).

    Returns
    -------
    bool or array (N,) of bool
        The verdict of :func:`check_limits` on the poses (position, orientation).
    """
    radius = leg_radius_arg(design, leg_radius)
    if stewart:
        design = stewart_counterpart(design)
    R = _fixed_rotation(orientation)
    pts, single = as_batch(positions, 3, "positions")
    finite = np.all(np.isfinite(pts), axis=1)
    safe = np.where(finite[:, None], pts, 0.0)
    out = _lean(design, radius, lambda rows: R, safe)
    out &= finite
    return bool(out[0]) if single else out


def reachable_grid(
    design: Design,
    orientation,
    axes,
    leg_radius: float | None = None,
    *,
    stewart: bool = False,
) -> np.ndarray:
    """:func:`reachable_positions` on the grid of positions axes[0] x axes[1] x axes[2].

    Parameters
    ----------
    orientation : array (3,)
        (roll, pitch, yaw) in radians.
    axes : three 1-D arrays (n0,), (n1,), (n2,)
        Finite x, y and z coordinates of the grid nodes.

    Returns
    -------
    array (n0, n1, n2) of bool

    Each component of a leg vector depends on one coordinate only, so the leg lengths of
    the whole grid are sums of per-axis squares, evaluated in the same order as the
    point-wise path and so with the same verdicts.
    """
    radius = leg_radius_arg(design, leg_radius)
    if stewart:
        design = stewart_counterpart(design)
    R = _fixed_rotation(orientation)
    coords = [np.asarray(a, dtype=float) for a in axes]
    if len(coords) != 3 or any(c.ndim != 1 or not np.all(np.isfinite(c)) for c in coords):
        raise ValueError("axes must be three 1-D arrays of finite coordinates")
    shape = tuple(c.size for c in coords)
    lim = _Bounds(design, radius)
    # Leg components at every coordinate, (6, n_k): the constant part plus the coordinate,
    # as in _leg_components.
    comp = [
        c + coords[k][None, :] for k, c in enumerate(leg_components(design, R, np.zeros((1, 3))))
    ]
    sq = [c * c for c in comp]
    ok = np.empty(shape, dtype=bool)
    rows = max(1, CHUNK * 8 // max(1, shape[1] * shape[2]))

    def joints(sl: slice) -> None:
        len2 = sq[0][:, sl, None, None] + sq[1][:, None, :, None]
        len2 = len2 + sq[2][:, None, None, :]
        block = len2.shape[1:]
        len2 = len2.reshape(6, -1)
        fit = _lengths_ok(lim, len2)
        idx = np.flatnonzero(fit)
        i, j, k = np.unravel_index(idx, block)
        d = (comp[0][:, sl][:, i], comp[1][:, j], comp[2][:, k])
        fit[idx] = _angles_ok(lim, *d, len2[:, idx], R[:, 2])
        ok[sl] = fit.reshape(block)

    for_chunks(joints, shape[0], rows)
    flat = ok.reshape(-1)
    if lim.contact2 > 0.0 and flat.any():
        idx = np.flatnonzero(flat)
        i, j, k = np.unravel_index(idx, shape)
        t = np.stack([coords[0][i], coords[1][j], coords[2][k]], axis=1)
        sub = np.ones(idx.size, dtype=bool)
        _clear_survivors(design, lim, lambda sel: R, t, sub)
        flat[idx] = sub
    return ok
