"""The orientation workspace at one position: the reachable roll/pitch/yaw set on a grid,
the yaw range through yaw 0 with roll and pitch fixed, and the largest tilt towards every
direction.  Angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..model.design import Design
from ..model.pose import euler_from_matrix, rotation_matrix
from .inputs import count_arg, position_arg
from .reachable import reachable_mask

#: Sections a bracket is cut into per round of :func:`_narrow`: one check of 7 values per
#: bracket narrows it 8 times, where bisection needs three checks of one value each, and a
#: check of a few poses costs little more than one of a single pose.
SECTIONS = 8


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
    reachable samples through 0 are then narrowed to 2^-``steps`` of a step
    (:func:`_narrow`).  ``position`` defaults to the reset position (0, 0, stroke).  The
    ends are unwrapped angles: ``high`` may exceed pi when the range passes the half turn.
    """
    pos = position_arg(design, position)
    m = count_arg("samples", samples, 8)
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
    p_in = _narrow(lambda _, yaw: check(yaw), p_in, p_out, count_arg("steps", steps, 0))
    return YawRange(float(p_in[1]), float(p_in[0]), False)


def _narrow(check, p_in: np.ndarray, p_out: np.ndarray, steps: int) -> np.ndarray:
    """The reachable ends (K,) of brackets from reachable ``p_in`` to unreachable
    ``p_out`` (K,), narrowed to 2^-``steps`` of their widths by rounds of
    :data:`SECTIONS` sections: each round checks the values inside every bracket in one
    batch, ``check(bracket indices, values)`` (both (M,)) giving (M,) bool, and keeps the
    section of the first failure from ``p_in``."""
    inner = np.arange(1, SECTIONS) / SECTIONS
    rows = np.arange(p_in.size)
    brackets = np.repeat(rows, inner.size)
    for _ in range(math.ceil(steps / math.log2(SECTIONS))):
        values = p_in[:, None] + inner * (p_out - p_in)[:, None]
        good = check(brackets, values.ravel()).reshape(values.shape)
        # The first failing value of each bracket (inner.size where none fails).
        first = np.where(good.all(axis=1), inner.size, np.argmin(good, axis=1))
        p_in, p_out = (
            np.where(first > 0, values[rows, np.maximum(first - 1, 0)], p_in),
            np.where(first < inner.size, values[rows, np.minimum(first, inner.size - 1)], p_out),
        )
    return p_in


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
    first failure is narrowed to 2^-``steps`` of a step (:func:`_narrow`).  Returns
    azimuths (K,) and largest tilts (K,), radians; NaN where the untilted pose is
    unreachable.
    """
    pos = position_arg(design, position)
    k = count_arg("directions", directions, 1)
    m = count_arg("samples", samples, 2)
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
    steps = count_arg("steps", steps, 0)
    if todo.any():
        around = azimuth[todo]
        p_in[todo] = _narrow(lambda k, tl: check(around[k], tl), p_in[todo], p_out[todo], steps)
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
    pos = position_arg(design, position)
    n = count_arg("resolution", resolution, 2)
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
