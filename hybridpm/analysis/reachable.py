"""The lean reachability path: yes-or-no verdicts for many poses, the same as
:func:`hybridpm.analysis.limits.check_limits` gives, chunked over every core and with the
trigonometry replaced by comparisons of cosines (for workspaces of a million poses)."""

from __future__ import annotations

import functools
import math

import numpy as np

from ..model.design import Design
from ..model.legs import MOTOR_LEGS, PISTON_LEGS
from ..model.pose import as_batch, rotation_matrix, wrap_reading
from ..parallel import for_chunks
from .interference import CHUNK, leg_components, pair_gaps
from .limits import leg_radius_arg, stewart_counterpart


class LimitBounds:
    """The limits of a design as the constants compared by the lean path.

    :meth:`stacked` gives the limits of several designs at once, with a design axis before
    the pose axis, for :func:`lengths_ok` and :func:`angles_ok` on leg components of shape
    (6, D, n) (:func:`hybridpm.analysis.interference.leg_components_from`);
    :meth:`from_arrays` the same from the limits as arrays (no ``Design`` objects), and
    :meth:`take` the limits of chosen designs, one per column of components (6, K).
    """

    def __init__(self, design: Design, leg_radius: float):
        self._fill(limit_arrays([design]), np.array([leg_radius], dtype=float), single=True)

    @classmethod
    def stacked(cls, designs: list[Design], leg_radii) -> LimitBounds:
        """The limits of ``designs`` (D of them) with leg radii (D,) as arrays (..., D, 1)."""
        return cls.from_arrays(limit_arrays(list(designs)), leg_radii)

    @classmethod
    def from_arrays(cls, limits: dict, leg_radii) -> LimitBounds:
        """:meth:`stacked` from the arrays of :func:`limit_arrays` (D designs)."""
        out = cls.__new__(cls)
        out._fill(limits, np.asarray(leg_radii, dtype=float), single=False)
        return out

    def take(self, rows: np.ndarray, stacked: bool = False) -> LimitBounds:
        """The limits of the stacked designs ``rows`` (K,): one per column of components
        (6, K), or (``stacked``) stacked again, for components (6, K, n)."""
        pick = (Ellipsis, rows, slice(None)) if stacked else (Ellipsis, rows, 0)
        out = LimitBounds.__new__(LimitBounds)
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                value = value[pick]
            elif isinstance(value, tuple):
                value = tuple(None if c is None else c[pick] for c in value)
            setattr(out, name, value)
        return out

    def _fill(self, limits: dict, radii: np.ndarray, single: bool) -> None:
        def legs(values: np.ndarray):  # (k, D) per leg and design
            return values[:, 0, None] if single else values[:, :, None]

        def each(values: np.ndarray):  # (D,) per design
            return float(values[0]) if single else values[:, None]

        def columns(directions: np.ndarray) -> tuple:  # (k, D, 3)
            if single:
                return _columns_of(directions[:, 0])
            return tuple(
                directions[:, :, c, None] if np.any(directions[:, :, c] != 0.0) else None
                for c in range(3)
            )

        offsets = limits["offsets"].T  # (6, D)
        pistons, passive = limits["piston_range"], limits["leg_length_range"]
        count = len(pistons)
        lo, hi = np.empty((6, count)), np.empty((6, count))
        # A piston reading is its length plus the offset.
        lo[PISTON_LEGS] = np.maximum(pistons[:, 0] - offsets[3:], 0.0)
        hi[PISTON_LEGS] = pistons[:, 1] - offsets[3:]
        lo[MOTOR_LEGS], hi[MOTOR_LEGS] = passive[:, 0], passive[:, 1]
        self.len2_lo, self.len2_hi = legs(lo**2), legs(np.maximum(hi, 0.0) ** 2)
        # a24 in [lo, hi] <=> cos(hi) |d| <= d . u <= cos(lo) |d|.
        ujoint = limits["ujoint_range"]
        self.cos_u_lo, self.cos_u_hi = each(np.cos(ujoint[:, 1])), each(np.cos(ujoint[:, 0]))
        self.cos_cone = each(np.cos(limits["sphere_cone"]))
        self.axes = columns(np.swapaxes(limits["joint_axes"], 0, 1))
        m = MOTOR_LEGS
        self.tangent = columns(np.swapaxes(limits["tangents"][:, m], 0, 1))
        self.normal = columns(np.swapaxes(limits["normals"][:, m], 0, 1))
        self.motor_offsets = legs(offsets[:3]) if np.any(offsets != 0.0) else None
        motor = limits["motor_range"]
        self.motor_lo, self.motor_hi = each(motor[:, 0]), each(motor[:, 1])
        self.motor_free = bool(np.all((motor[:, 0] <= -math.pi) & (motor[:, 1] >= math.pi)))
        self.contact2 = each((2.0 * radii) ** 2)


@functools.lru_cache(maxsize=32)
def limit_bounds_of(design: Design, leg_radius: float) -> LimitBounds:
    """The :class:`LimitBounds` of one design, read-only and kept: a workspace or a yaw scan
    checks the same design over and over, and building them costs as much as checking a
    few hundred poses."""
    lim = LimitBounds(design, leg_radius)
    for value in vars(lim).values():
        for array in value if isinstance(value, tuple) else (value,):
            if isinstance(array, np.ndarray):
                array.flags.writeable = False
    return lim


# The fields of a design that limit_arrays reads, besides its leg frames.
_LIMIT_FIELDS = ("piston_range", "leg_length_range", "ujoint_range", "sphere_cone", "motor_range")


def limit_arrays(designs: list[Design]) -> dict:
    """The limits of D designs as arrays: ranges (D, 2), ``sphere_cone`` (D,), actuator
    ``offsets`` (D, 6) and the leg frames ``joint_axes``, ``tangents``, ``normals`` (D, 6, 3)
    (the input of :meth:`LimitBounds.from_arrays`)."""
    data = [d.derived for d in designs]
    out = {
        name: np.array([getattr(d, name) for d in designs], dtype=float) for name in _LIMIT_FIELDS
    }
    out["offsets"] = np.array([x.offsets for x in data])
    for name in ("joint_axes", "tangents", "normals"):
        out[name] = np.array([getattr(x, name) for x in data])
    return out


def _columns_of(directions: np.ndarray) -> tuple:
    """The x, y, z components of directions (k, 3) as (k, 1) columns, None where all zero
    (so the thesis design's radial axes and its e2 = z skip the products with 0)."""
    return tuple(
        directions[:, c : c + 1] if np.any(directions[:, c] != 0.0) else None for c in range(3)
    )


def column_dot(components: tuple, columns: tuple):
    """Sum of component x column over the non-zero columns of :func:`_columns_of`."""
    total = 0.0
    for comp, col in zip(components, columns, strict=True):
        if col is not None:
            term = comp * col
            if isinstance(total, float):
                total = term
            else:
                total += term
    return total


def lengths_ok(lim: LimitBounds, len2: np.ndarray) -> np.ndarray:
    return ~np.any((len2 < lim.len2_lo) | (len2 > lim.len2_hi), axis=0)


def angles_ok(lim: LimitBounds, dx, dy, dz, len2, normal) -> np.ndarray:
    """Lean U-joint, spherical-joint and motor checks on leg components (6, m)."""
    length = np.sqrt(len2)
    axial = column_dot((dx, dy, dz), lim.axes)
    bad = axial < lim.cos_u_lo * length
    bad |= axial > lim.cos_u_hi * length
    along = dx * normal[0] + dy * normal[1] + dz * normal[2]
    bad |= along < lim.cos_cone * length
    if not lim.motor_free:
        m = (dx[MOTOR_LEGS], dy[MOTOR_LEGS], dz[MOTOR_LEGS])
        theta = np.arctan2(column_dot(m, lim.normal), column_dot(m, lim.tangent))
        if lim.motor_offsets is not None:
            theta = wrap_reading(theta + lim.motor_offsets)
        bad[MOTOR_LEGS] |= (theta < lim.motor_lo) | (theta > lim.motor_hi)
    return ~np.any(bad, axis=0)


def _joints_chunk(design: Design, lim: LimitBounds, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Lean check of every limit but interference for one chunk."""
    dx, dy, dz = leg_components(design, R, t)
    len2 = dx * dx
    len2 += dy * dy
    len2 += dz * dz
    ok = lengths_ok(lim, len2)
    # The angle checks only for the poses whose leg lengths fit, often under half.
    idx = np.flatnonzero(ok)
    normal = R[:, 2] if R.ndim == 2 else R[idx, :, 2].T[:, None, :]
    ok[idx] = angles_ok(lim, dx[:, idx], dy[:, idx], dz[:, idx], len2[:, idx], normal)
    return ok


def _clear_chunk(design: Design, lim: LimitBounds, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Lean interference check for one chunk: True where no two legs touch."""
    d = leg_components(design, R, t)
    len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    clear = np.ones(t.shape[0], dtype=bool)
    for gap2 in pair_gaps(design, d, len2):
        clear &= np.min(gap2, axis=0) >= lim.contact2
    return clear


def _clear_survivors(
    design: Design, lim: LimitBounds, rotations, t: np.ndarray, ok: np.ndarray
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
    lim = limit_bounds_of(design, radius)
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
    lim = limit_bounds_of(design, radius)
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
        fit = lengths_ok(lim, len2)
        idx = np.flatnonzero(fit)
        i, j, k = np.unravel_index(idx, block)
        d = (comp[0][:, sl][:, i], comp[1][:, j], comp[2][:, k])
        fit[idx] = angles_ok(lim, *d, len2[:, idx], R[:, 2])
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
