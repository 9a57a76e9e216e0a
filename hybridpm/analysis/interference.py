"""Leg-to-leg interference: legs are cylinders of radius ``leg_radius`` around the segments
B_v -> A_v, and two legs collide when the distance between their segments is below twice
that radius.  Closest points of segments by the method of Ericson, Real-Time Collision
Detection, 5.1.9, vectorised over legs and poses.
"""

from __future__ import annotations

import numpy as np

from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.vec3 import cross, dot

#: The 15 unordered pairs (i, j), i < j, of 0-based leg indices.
LEG_PAIRS = tuple((i, j) for i in range(6) for j in range(i + 1, 6))
#: The first and the second legs of the pairs of LEG_PAIRS, as index arrays (15,).
PAIR_FIRST, PAIR_SECOND = (np.array(legs) for legs in zip(*LEG_PAIRS, strict=True))
# Poses per chunk: the (6, chunk) temporaries stay in the L2 cache.
CHUNK = 4096


def closest_parameters(b, c, f, a, e, inv_a, inv_e):
    """Parameters (s, t) in [0, 1] of the closest points of segments P + s d1, Q + t d2.

    Inputs are broadcastable arrays of b = d1 . d2, c = d1 . r, f = d2 . r with r = P - Q,
    a = |d1|^2, e = |d2|^2 and their reciprocals (see :func:`reciprocal`: 0 for a segment
    of zero length, a point, whose parameter is then 0).  This is the method of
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
    return clamped_parameters(s, b, c, f, inv_a, inv_e)


def clamped_parameters(s, b, c, f, inv_a, inv_e):
    """:func:`closest_parameters` from ``s`` (an array, clipped in place), the parameter of
    the closest point of the infinite lines on the first segment."""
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


def reciprocal(len2: np.ndarray) -> np.ndarray:
    """1 / len2 for :func:`closest_parameters`, with 0 where len2 is 0 (a leg of zero
    length is the point B_v: Ericson's degenerate case, without a division by zero)."""
    return np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0)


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
    # s on the infinite lines from cross products: a e - b^2 = |d1 x d2|^2 and
    # b f - c e = -(d2 x (d1 x d2)) . r, without the cancellation of the dot products for
    # nearly parallel segments (whose closest points could then be off by their angle
    # times their length).
    n = cross(d1, d2)
    den = dot(n, n)
    num = -dot(cross(d2, n), r)
    s = np.divide(num, den, out=np.zeros_like(den), where=den > 0)
    s, t = clamped_parameters(s, b, c, f, 1.0 / a, 1.0 / e)
    out = np.sqrt(_gap2(d1.T, d2.T, r.T, s, t))
    return out[0] if single else out


def pair_gaps(design: Design, d: tuple, len2: np.ndarray):
    """Squared leg-to-leg distances from leg components ``d`` (three (6, n) arrays).

    Yields, for i = 0..4, the block (5 - i, n) of the pairs (i, j), j > i, in the order of
    LEG_PAIRS (see :func:`pair_gaps_from`).
    """
    B = design.base_points
    columns = tuple(B[:, k : k + 1] for k in range(3))
    yield from pair_gaps_from(columns, design.derived.planar_base, d, len2)


def pair_gaps_from(base: tuple, planar: bool, d: tuple, len2: np.ndarray):
    """:func:`pair_gaps` from the base points as three per-leg columns ``base``.

    ``base`` holds the x, y, z of B_v as arrays with the legs first, broadcastable against
    the leg components ``d`` (6, ...) and ``len2``: (6, 1) for one design, or (6, D, 1)
    against components (6, D, n) of D designs.  With ``planar`` (every B_v in z = 0),
    r = B_i - B_j has no z part.
    """
    inv = reciprocal(len2)
    for i in range(5):
        yield pair_gaps_of(base, planar, d, len2, i, slice(i + 1, 6), inv)


def pair_gaps_of(base: tuple, planar: bool, d: tuple, len2: np.ndarray, i, j, inv=None):
    """Squared distances between legs ``i`` and ``j`` (leg indices, slices or index arrays
    into the leg axis of :func:`pair_gaps_from`'s arguments), broadcast like ``d[0][i]``
    and ``d[0][j]``; ``inv`` is :func:`reciprocal` of len2 when at hand."""
    dx, dy, dz = d
    bx, by, bz = base
    if inv is None:
        inv = reciprocal(len2)
    rx, ry = bx[i] - bx[j], by[i] - by[j]
    b = dx[i] * dx[j]
    b += dy[i] * dy[j]
    b += dz[i] * dz[j]
    c = dx[i] * rx
    c += dy[i] * ry
    f = dx[j] * rx
    f += dy[j] * ry
    r2 = rx * rx + ry * ry
    if not planar:
        rz = bz[i] - bz[j]
        c += dz[i] * rz
        f += dz[j] * rz
        r2 = r2 + rz * rz
    s, t = closest_parameters(b, c, f, len2[i], len2[j], inv[i], inv[j])
    # The expanded square |r + s d1 - t d2|^2: cheaper than the gap vector, and its
    # rounding (about 1e-16 of the squared leg length) is far below any leg radius.
    gap2 = len2[i] * s * s
    gap2 += len2[j] * t * t
    gap2 += 2.0 * (s * c - t * f - s * t * b)
    gap2 += r2
    return gap2


def leg_clearances(design: Design, poses) -> np.ndarray:
    """Distances between the axes of every pair of legs, (15,) or (N, 15), order LEG_PAIRS.

    Legs are the segments B_v -> A_v; a pair collides when this is below 2 x leg radius.
    """
    arr, single = as_batch(poses, 6)
    R = rotation_matrix(arr)
    out = np.empty((arr.shape[0], len(LEG_PAIRS)))
    for start in range(0, arr.shape[0], CHUNK):
        sl = slice(start, start + CHUNK)
        d = leg_components(design, R[sl], arr[sl, :3])
        len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        # The expanded square can round below 0 for touching legs.
        gap2 = np.concatenate(list(pair_gaps(design, d, len2)))
        out[sl] = np.sqrt(np.maximum(gap2, 0.0)).T
    return out[0] if single else out


def leg_components(design: Design, R: np.ndarray, t: np.ndarray) -> tuple:
    """Leg vectors A_v - B_v as three (6, n) arrays for rotations R (3, 3) or (n, 3, 3)."""
    p, B = design.platform_points, design.base_points
    return leg_components_from(
        tuple(p[:, k : k + 1] for k in range(3)),
        tuple(B[:, k : k + 1] for k in range(3)),
        design.derived.flat_platform,
        R,
        t,
    )


def leg_components_from(platform: tuple, base: tuple, flat: bool, R, t) -> tuple:
    """:func:`leg_components` from per-leg columns of the anchors (see :func:`pair_gaps_from`).

    ``platform`` and ``base`` hold the x, y, z of p_v and B_v, each (6, 1) for one design
    or (6, D, 1) for D designs, giving components (6, n) or (6, D, n).  With ``flat``
    (every p_v in z' = 0) only the first two columns of R count.
    """
    px, py, pz = platform
    out = []
    for k in range(3):
        Rk = R[k] if R.ndim == 2 else R[None, :, k]
        comp = px * Rk[..., 0] + py * Rk[..., 1]
        if not flat:
            comp = comp + pz * Rk[..., 2]
        out.append((comp - base[k]) + t[None, :, k])
    return tuple(out)
