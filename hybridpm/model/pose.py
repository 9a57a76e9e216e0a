"""Platform poses (x, y, z, roll, pitch, yaw) and their rotations.

R = Rz(yaw) Ry(pitch) Rx(roll), angles in radians; a platform point p maps to R p + (x, y, z).
Every function takes one pose of shape (6,) or a batch of shape (N, 6) and answers with the
matching leading shape.
"""

from __future__ import annotations

import numpy as np

from .vec3 import dot


def as_batch(values, width: int, name: str = "poses") -> tuple[np.ndarray, bool]:
    """Return ``values`` as a float array (N, width) and whether the input was a single row.

    Raises ``ValueError`` on a wrong shape.
    """
    arr = np.asarray(values, dtype=float)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(
            f"{name} must have shape ({width},) or (N, {width}), got {np.shape(values)}"
        )
    return arr, single


def rotation_matrix(poses) -> np.ndarray:
    """Rotation matrices of poses, shape (3, 3) or (N, 3, 3)."""
    arr, single = as_batch(poses, 6)
    R = _rotation(arr[:, 3], arr[:, 4], arr[:, 5])
    return R[0] if single else R


def _rotation(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    angles = np.stack([roll, pitch, yaw])
    (cr, cp, cy), (sr, sp, sy) = np.cos(angles), np.sin(angles)
    cysp, sysp = cy * sp, sy * sp
    # Filled entry by entry: np.stack of nine arrays costs more than the arithmetic for
    # the one pose of a live update.
    R = np.empty(roll.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = cy * cp, cysp * sr - sy * cr, cysp * cr + sy * sr
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = sy * cp, sysp * sr + cy * cr, sysp * cr - cy * sr
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = -sp, cp * sr, cp * cr
    return R


def quaternion(poses) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of the pose rotations, shape (4,) or (N, 4), w >= 0."""
    arr, single = as_batch(poses, 6)
    hr, hp, hy = arr[:, 3] / 2, arr[:, 4] / 2, arr[:, 5] / 2
    cr, sr = np.cos(hr), np.sin(hr)
    cp, sp = np.cos(hp), np.sin(hp)
    cy, sy = np.cos(hy), np.sin(hy)
    q = np.stack(
        [
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ],
        axis=1,
    )
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q[0] if single else q


def euler_from_matrix(R) -> np.ndarray:
    """Roll, pitch, yaw (radians) of rotation matrices (3, 3) or (N, 3, 3).

    Pitch lies in [-pi/2, pi/2]; at pitch = +-pi/2 the yaw takes the whole z rotation.
    """
    R = np.asarray(R, dtype=float)
    single = R.ndim == 2
    R = R[None] if single else R
    pitch = np.arcsin(np.clip(-R[:, 2, 0], -1.0, 1.0))
    gimbal = np.hypot(R[:, 0, 0], R[:, 1, 0]) < 1e-12
    roll = np.where(gimbal, 0.0, np.arctan2(R[:, 2, 1], R[:, 2, 2]))
    yaw = np.where(gimbal, np.arctan2(-R[:, 0, 1], R[:, 1, 1]), np.arctan2(R[:, 1, 0], R[:, 0, 0]))
    out = np.stack([roll, pitch, yaw], axis=1)
    return out[0] if single else out


def euler_rate_matrix(poses) -> np.ndarray:
    """Matrix E with angular velocity omega = E (roll', pitch', yaw'), in the base frame.

    Shape (3, 3) or (N, 3, 3); its columns are Rz Ry x, Rz y and z.  Singular at
    pitch = +-pi/2.
    """
    arr, single = as_batch(poses, 6)
    E = _euler_rate(arr[:, 4], arr[:, 5])
    return E[0] if single else E


def _euler_rate(pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    E = np.zeros(pitch.shape + (3, 3))
    E[..., 0, 0] = cy * cp
    E[..., 1, 0] = sy * cp
    E[..., 2, 0] = -sp
    E[..., 0, 1] = -sy
    E[..., 1, 1] = cy
    E[..., 2, 2] = 1.0
    return E


def wrap_angle(angle):
    """Angles wrapped into [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def wrap_reading(angle):
    """Angles wrapped into (-pi, pi], the range of atan2 and so of the motor readings."""
    return -wrap_angle(-np.asarray(angle))


def rotation_angle(a, b) -> np.ndarray:
    """Angle (radians) of the rotation between the orientations of poses (6,) or (N, 6).

    A scalar or (N,); exact also for nearly equal orientations.
    """
    pa, single = as_batch(a, 6)
    pb, _ = as_batch(b, 6)
    # Both sets in one call: a live step measures two poses against two at a time.
    q = quaternion(np.concatenate([pa, pb]))
    qa, qb = q[: len(pa)], q[len(pa) :]
    # |qa - qb| = 2 sin(angle / 4) stays accurate for tiny angles, unlike arccos(qa . qb).
    minus, plus = qa - qb, qa + qb
    chord = np.sqrt(np.minimum(np.sum(minus * minus, axis=1), np.sum(plus * plus, axis=1)))
    angle = 4 * np.arcsin(np.clip(chord / 2, 0.0, 1.0))
    return angle[0] if single else angle


def pose_distance(a, b, length: float) -> np.ndarray:
    """Distance between poses: position difference plus ``length`` times the rotation angle.

    Shapes (6,) or (N, 6); the result is a scalar or (N,).
    """
    pa, single = as_batch(a, 6)
    pb, _ = as_batch(b, 6)
    shift = pa[:, :3] - pb[:, :3]
    out = np.sqrt(dot(shift, shift)) + length * rotation_angle(pa, pb)
    return out[0] if single else out


def platform_anchors(platform_points: np.ndarray, poses) -> np.ndarray:
    """Anchor points A_v = R p_v + t in the base frame, shape (6, 3) or (N, 6, 3)."""
    arr, single = as_batch(poses, 6)
    R = _rotation(arr[:, 3], arr[:, 4], arr[:, 5])
    A = np.einsum("nij,vj->nvi", R, platform_points) + arr[:, None, :3]
    return A[0] if single else A


def box_grid(center, size, points: int) -> np.ndarray:
    """The ``points``**3 positions (points**3, 3) of a grid on a box of edges ``size``
    (3,) about ``center`` (3,), x slowest; one point, the centre, for ``points`` 1."""
    axes = [
        np.linspace(c - s / 2, c + s / 2, points) if points > 1 else np.array([c])
        for c, s in zip(np.asarray(center, float), np.asarray(size, float), strict=True)
    ]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
