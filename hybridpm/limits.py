"""Limits model: actuator ranges, passive joint ranges and leg-to-leg interference.

A pose is reachable when :func:`hybridpm.kinematics.reachability` accepts it (motor angles,
piston lengths, passive leg lengths, U-joint angles, spherical-joint cones) and no two legs
touch.  Legs are cylinders of radius ``leg_radius`` around the segments B_v -> A_v; two legs
collide when the distance between their segments is below twice that radius.

Two paths give the same answer: :func:`check_limits` names every violated limit of every
pose (for people), :func:`reachable_mask` and :func:`reachable_positions` only say yes or no,
chunked and with the trigonometry replaced by comparisons of cosines (for workspaces of a
million poses).

The *Stewart counterpart* of a design (:func:`stewart_counterpart`) is the standard 6-UPS
platform on the same anchor points with six pistons of the same range: the motor-angle limit
disappears and the motor legs' lengths take the piston range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .design import ACTUATOR_NAMES, MOTOR_LEGS, PISTON_LEGS, RADIAL_AXES, TANGENT_AXES, Design
from .kinematics import reachability
from .parallel import for_chunks
from .pose import as_batch, rotation_matrix

#: The 15 unordered pairs (i, j), i < j, of 0-based leg indices.
LEG_PAIRS = tuple((i, j) for i in range(6) for j in range(i + 1, 6))
#: Default leg radius as a fraction of the stroke (a 2000 mm stroke gives 50 mm legs).
LEG_RADIUS_PER_STROKE = 1.0 / 40.0
# Poses per chunk of the lean path: its (6, chunk) temporaries stay in the L2 cache.
_CHUNK = 4096


def default_leg_radius(design: Design) -> float:
    """Leg radius used when none is given: ``LEG_RADIUS_PER_STROKE`` times the stroke."""
    return LEG_RADIUS_PER_STROKE * design.stroke


def stewart_counterpart(design: Design) -> Design:
    """The 6-UPS Stewart platform on the same anchors: six pistons of the piston range.

    The motor legs become pistons: their angle about the radial axis is free (motor range
    (-pi, pi)) and their length takes the piston range.  Passive joint ranges are kept.
    """
    return design.with_changes(
        motor_range=(-math.pi, math.pi), leg_length_range=tuple(design.piston_range)
    )


def _leg_radius(design: Design, leg_radius: float | None) -> float:
    if leg_radius is None:
        return default_leg_radius(design)
    radius = float(leg_radius)
    if not (math.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"leg_radius must be a finite number >= 0, got {leg_radius!r}")
    return radius


def _closest(b, c, f, a, e, inv_a, inv_e):
    """Parameters (s, t) in [0, 1] of the closest points of segments P + s d1, Q + t d2.

    Inputs are broadcastable arrays of b = d1 . d2, c = d1 . r, f = d2 . r with r = P - Q,
    a = |d1|^2, e = |d2|^2 (both > 0) and their reciprocals.  This is the method of
    Ericson, Real-Time Collision Detection, 5.1.9: s from the infinite lines, t clamped,
    then s again from the clamped t; at the optimum of this convex quadratic each parameter
    is the clamped minimiser for the other, so the last step is exact in every case.
    """
    # a e - b^2 >= 0; for (nearly) parallel legs any start value of s in [0, 1] is right.
    den = a * e
    den -= b * b
    np.maximum(den, 1e-300, out=den)
    s = b * f
    s -= c * e
    s /= den
    _unit_clip(s)
    t = b * s
    t += f
    t *= inv_e
    _unit_clip(t)
    s = b * t
    s -= c
    s *= inv_a
    _unit_clip(s)
    return s, t


def _unit_clip(x: np.ndarray) -> None:
    # In place; cheaper than np.clip on the small arrays of boundary searches.
    np.maximum(x, 0.0, out=x)
    np.minimum(x, 1.0, out=x)


def _gap2(d1, d2, r, s, t):
    """|r + s d1 - t d2|^2 from (x, y, z) tuples of broadcastable arrays (r[2] may be 0).

    Summing the squared components of the gap vector keeps touching segments at a gap of
    0 to rounding, unlike the expanded quadratic (used for legs, whose gaps that matter
    are far from 0).
    """
    total = 0.0
    for k in range(3):
        g = s * d1[k]
        g -= t * d2[k]
        g += r[k]
        total = total + g * g
    return total


def segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """Smallest distances between segments p0-p1 and q0-q1, points (3,) or (N, 3).

    Returns a scalar or (N,); both segments must have positive length.
    """
    arrays = [np.asarray(v, dtype=float) for v in (p0, p1, q0, q1)]
    single = all(v.ndim == 1 for v in arrays)
    p0, p1, q0, q1 = (np.atleast_2d(v) for v in arrays)
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = np.sum(d1 * d1, axis=-1), np.sum(d2 * d2, axis=-1)
    if np.any(a <= 0) or np.any(e <= 0):
        raise ValueError("segments must have positive length")
    b, c, f = (np.sum(u * w, axis=-1) for u, w in ((d1, d2), (d1, r), (d2, r)))
    s, t = _closest(b, c, f, a, e, 1.0 / a, 1.0 / e)
    out = np.sqrt(_gap2(d1.T, d2.T, r.T, s, t))
    return out[0] if single else out


def _pair_gaps(design: Design, d: tuple, len2: np.ndarray):
    """Squared leg-to-leg distances from leg components ``d`` (three (6, n) arrays).

    Yields, for i = 0..4, the block (5 - i, n) of the pairs (i, j), j > i, in the order of
    LEG_PAIRS.  Base points lie in z = 0, so r = B_i - B_j has no z part.
    """
    dx, dy, dz = d
    inv = 1.0 / len2
    B = design.base_points
    for i in range(5):
        j = slice(i + 1, 6)
        rx, ry = (B[i, 0] - B[j, 0])[:, None], (B[i, 1] - B[j, 1])[:, None]
        b = dx[i] * dx[j]
        b += dy[i] * dy[j]
        b += dz[i] * dz[j]
        c = dx[i] * rx
        c += dy[i] * ry
        f = dx[j] * rx
        f += dy[j] * ry
        s, t = _closest(b, c, f, len2[i], len2[j], inv[i], inv[j])
        # The expanded square |r + s d1 - t d2|^2: cheaper than the gap vector, and its
        # rounding (about 1e-16 of the squared leg length) is far below any leg radius.
        gap2 = len2[i] * s * s
        gap2 += len2[j] * t * t
        gap2 += 2.0 * (s * c - t * f - s * t * b)
        gap2 += rx * rx + ry * ry
        yield gap2


def leg_clearances(design: Design, poses) -> np.ndarray:
    """Distances between the axes of every pair of legs, (15,) or (N, 15), order LEG_PAIRS.

    Legs are the segments B_v -> A_v; a pair collides when this is below 2 x leg radius.
    """
    arr, single = as_batch(poses, 6)
    R = rotation_matrix(arr)
    out = np.empty((arr.shape[0], len(LEG_PAIRS)))
    for start in range(0, arr.shape[0], _CHUNK):
        sl = slice(start, start + _CHUNK)
        d = _leg_components(design, R[sl], arr[sl, :3])
        len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        out[sl] = np.sqrt(np.concatenate(list(_pair_gaps(design, d, len2)))).T
    return out[0] if single else out


@dataclass(frozen=True)
class LimitReport:
    """Which limits a batch of poses violates, leg interference included.

    Attributes
    ----------
    ok : array (N,) of bool
        True where the pose is reachable.
    violations : dict
        Limit name -> (N,) bool, True where violated; only limits violated somewhere are
        listed.  Names are those of :func:`hybridpm.kinematics.reachability` plus
        ``"Legs i-j collide"`` (legs numbered 1..6).
    clearances : array (N, 15)
        Leg-axis distances of :func:`leg_clearances`.
    leg_radius : float
    """

    ok: np.ndarray
    violations: dict
    clearances: np.ndarray
    leg_radius: float
    _joints: object
    _renames: dict

    def reasons(self, index: int = 0) -> list[str]:
        """Readable reasons why pose ``index`` is unreachable (empty when reachable)."""
        out = []
        for text in self._joints.reasons(index):
            name, _, rest = text.partition(":")
            out.append(f"{self._renames.get(name, name)}:{rest}")
        for k, (i, j) in enumerate(LEG_PAIRS):
            gap = self.clearances[index, k]
            if gap < 2.0 * self.leg_radius:
                out.append(
                    f"Legs {i + 1}-{j + 1} collide: axis distance {gap:.2f} is below "
                    f"2 x leg radius {2.0 * self.leg_radius:.2f}"
                )
        return out


def check_limits(
    design: Design, poses, leg_radius: float | None = None, *, stewart: bool = False
) -> LimitReport:
    """Every limit of poses (6,) or (N, 6), with the name of each one that fails.

    Parameters
    ----------
    design : Design
    poses : array (6,) or (N, 6)
    leg_radius : float, optional
        Radius of the leg cylinders (length); default :func:`default_leg_radius`; 0 turns
        the interference check off.
    stewart : bool
        Check the Stewart counterpart (:func:`stewart_counterpart`) instead; its legs'
        lengths are then all named ``"Leg v length"``.
    """
    radius = _leg_radius(design, leg_radius)
    if stewart:
        design = stewart_counterpart(design)
    arr, _ = as_batch(poses, 6)
    joints = reachability(design, arr)
    finite = np.all(np.isfinite(arr), axis=1)
    clear = leg_clearances(design, np.where(finite[:, None], arr, design.reset_pose))
    clear = clear.reshape(arr.shape[0], len(LEG_PAIRS))
    clear[~finite] = np.nan
    violations = dict(joints.violations)
    renames = {}
    if stewart:
        renames = {ACTUATOR_NAMES[3 + k]: f"Leg {v + 1} length" for k, v in enumerate(PISTON_LEGS)}
        violations = {renames.get(name, name): mask for name, mask in violations.items()}
    collide = clear < 2.0 * radius
    for k, (i, j) in enumerate(LEG_PAIRS):
        if collide[:, k].any():
            violations[f"Legs {i + 1}-{j + 1} collide"] = collide[:, k]
    ok = joints.ok & ~np.any(collide, axis=1)
    return LimitReport(ok, violations, clear, radius, joints, renames)


def _leg_components(design: Design, R: np.ndarray, t: np.ndarray) -> tuple:
    """Leg vectors A_v - B_v as three (6, n) arrays for rotations R (3, 3) or (n, 3, 3)."""
    # The platform anchors lie in the plane z' = 0: only the first two columns of R count.
    p, B = design.platform_points, design.base_points
    px, py = p[:, 0:1], p[:, 1:2]
    out = []
    for k in range(3):
        Rk = R[k] if R.ndim == 2 else R[None, :, k]
        out.append((px * Rk[..., 0] + py * Rk[..., 1] - B[:, k : k + 1]) + t[None, :, k])
    return tuple(out)


class _Bounds:
    """The limits of a design as the constants compared by the lean path."""

    def __init__(self, design: Design, leg_radius: float):
        lo = np.empty(6)
        hi = np.empty(6)
        lo[PISTON_LEGS], hi[PISTON_LEGS] = design.piston_range
        lo[MOTOR_LEGS], hi[MOTOR_LEGS] = design.leg_length_range
        self.len2_lo, self.len2_hi = (lo**2)[:, None], (hi**2)[:, None]
        # a24 in [lo, hi] <=> cos(hi) |d| <= d . radial <= cos(lo) |d|.
        self.cos_u_lo = math.cos(design.ujoint_range[1])
        self.cos_u_hi = math.cos(design.ujoint_range[0])
        self.cos_cone = math.cos(design.sphere_cone)
        self.radial = tuple(RADIAL_AXES[:, k : k + 1] for k in range(2))
        self.tangent = tuple(TANGENT_AXES[MOTOR_LEGS, k : k + 1] for k in range(2))
        self.motor_lo, self.motor_hi = design.motor_range
        self.motor_free = self.motor_lo <= -math.pi and self.motor_hi >= math.pi
        self.contact2 = (2.0 * leg_radius) ** 2


def _lengths_ok(lim: _Bounds, len2: np.ndarray) -> np.ndarray:
    return ~np.any((len2 < lim.len2_lo) | (len2 > lim.len2_hi), axis=0)


def _angles_ok(lim: _Bounds, dx, dy, dz, len2, normal) -> np.ndarray:
    """Lean U-joint, spherical-joint and motor checks on leg components (6, m)."""
    length = np.sqrt(len2)
    radial = dx * lim.radial[0] + dy * lim.radial[1]
    bad = radial < lim.cos_u_lo * length
    bad |= radial > lim.cos_u_hi * length
    along = dx * normal[0] + dy * normal[1] + dz * normal[2]
    bad |= along < lim.cos_cone * length
    if not lim.motor_free:
        m = MOTOR_LEGS
        theta = np.arctan2(dz[m], dx[m] * lim.tangent[0] + dy[m] * lim.tangent[1])
        bad[m] |= (theta < lim.motor_lo) | (theta > lim.motor_hi)
    return ~np.any(bad, axis=0)


def _joints_chunk(design: Design, lim: _Bounds, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Lean check of every limit but interference for one chunk."""
    dx, dy, dz = _leg_components(design, R, t)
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
    d = _leg_components(design, R, t)
    len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    clear = np.ones(t.shape[0], dtype=bool)
    for gap2 in _pair_gaps(design, d, len2):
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

    for_chunks(clear, idx.size, _CHUNK)


def _lean(design: Design, radius: float, rotations, t: np.ndarray) -> np.ndarray:
    """Lean verdicts for positions t (n, 3); ``rotations(index)`` gives R for those rows."""
    lim = _Bounds(design, radius)
    ok = np.empty(t.shape[0], dtype=bool)

    def joints(rows: slice) -> None:
        ok[rows] = _joints_chunk(design, lim, rotations(rows), t[rows])

    for_chunks(joints, t.shape[0], _CHUNK)
    _clear_survivors(design, lim, rotations, t, ok)
    return ok


def reachable_mask(
    design: Design, poses, leg_radius: float | None = None, *, stewart: bool = False
) -> np.ndarray:
    """True where poses (6,) or (N, 6) are reachable; same verdict as :func:`check_limits`.

    Non-finite poses are unreachable.  Returns a bool or an (N,) bool array.
    """
    radius = _leg_radius(design, leg_radius)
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
    radius = _leg_radius(design, leg_radius)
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
    radius = _leg_radius(design, leg_radius)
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
    p, B = design.platform_points, design.base_points
    comp = [
        (p[:, 0:1] * R[k, 0] + p[:, 1:2] * R[k, 1] - B[:, k : k + 1]) + coords[k][None, :]
        for k in range(3)
    ]
    sq = [c * c for c in comp]
    ok = np.empty(shape, dtype=bool)
    rows = max(1, _CHUNK * 8 // max(1, shape[1] * shape[2]))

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
