"""Accuracy and dexterity, and the Stewart counterpart's kinematics for comparison.

- Accuracy: platform error from actuator errors through the forward Jacobian, as the
  covariance of the error twist (dx, dy, dz, rx, ry, rz), its ellipsoids, and the worst
  case when every actuator error is bounded by its sigma.
- Stewart counterpart: six pistons on the same anchors (IK |A_v - B_v|, Jacobian rows
  [u, r x u]) with the same limits model (:func:`hybridpm.analysis.limits.stewart_counterpart`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

import numpy as np

from ..kinematics.inverse import leg_vectors
from ..kinematics.jacobian import (
    conditioning,
    forward_jacobian,
    inverse_condition,
    solve_regular,
)
from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.vec3 import over_length

#: Default actuator errors (1 sigma): 0.01 degree on a motor, 0.01 length unit on a piston.
DEFAULT_MOTOR_SIGMA = math.radians(0.01)
DEFAULT_PISTON_SIGMA = 0.01


def stewart_inverse_kinematics(design: Design, poses) -> np.ndarray:
    """Leg lengths |A_v - B_v| of the Stewart counterpart, legs 1..6, (6,) or (N, 6)."""
    return np.linalg.norm(leg_vectors(design, poses), axis=-1)


def stewart_inverse_jacobian(design: Design, poses) -> np.ndarray:
    """Matrix with leg rates = J^-1 (v, omega) for the Stewart counterpart, (6, 6) or (N, 6, 6).

    Row v is [u_v, (R p_v) x u_v] with u_v the unit leg vector (NaN for a leg of zero
    length, which has no direction); columns as in
    :func:`hybridpm.jacobian.constraint_jacobians`.
    """
    arr, single = as_batch(poses, 6)
    d = leg_vectors(design, arr)
    length = np.linalg.norm(d, axis=-1, keepdims=True)
    u = over_length(d, length)
    arm = np.einsum("nij,vj->nvi", rotation_matrix(arr), design.platform_points)
    out = np.concatenate([u, np.cross(arm, u)], axis=-1)
    return out[0] if single else out


def stewart_forward_jacobian(design: Design, poses) -> np.ndarray:
    """Matrix with (v, omega) = J leg rates for the Stewart counterpart, (6, 6) or (N, 6, 6).

    Raises ``numpy.linalg.LinAlgError`` at a singular pose (a leg of zero length too).
    """
    jinv = stewart_inverse_jacobian(design, poses)
    return solve_regular(jinv, np.broadcast_to(np.eye(6), jinv.shape))


def dexterity(design: Design, poses, *, stewart: bool = False) -> np.ndarray:
    """Inverse condition number (0 singular .. 1 isotropic) of the homogeneous inverse
    Jacobian at poses (6,) or (N, 6); rotations weighted by the characteristic length; 0
    where the Jacobian is not finite (a leg of zero length)."""
    if not stewart:
        return conditioning(design, poses)[0]
    h = stewart_inverse_jacobian(design, poses).copy()
    h[..., :, 3:] /= design.characteristic_length
    return inverse_condition(h)[0]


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


def actuator_sigmas(
    design: Design, motor_sigma: float, piston_sigma: float, *, stewart: bool = False
) -> tuple[float, float]:
    """The checked actuator errors of :func:`error_ellipsoid`: a motor sigma from 0 to pi
    (radians; not used, so not checked, for the Stewart counterpart), a piston sigma from 0
    to the outer platform radius; ValueError naming the one at fault otherwise."""
    checks = [
        ("piston_sigma", piston_sigma, design.characteristic_length, "the outer platform radius")
    ]
    if not stewart:
        checks.insert(0, ("motor_sigma", motor_sigma, math.pi, "pi"))
    for name, value, high, what in checks:
        s = float(value)
        if not (math.isfinite(s) and 0.0 <= s <= high):
            raise ValueError(f"{name} must be a number from 0 to {what} ({high:g}), got {value!r}")
    return (0.0 if stewart else float(motor_sigma)), float(piston_sigma)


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
        Standard deviation of each motor angle (radians), 0 to pi.
    piston_sigma : float
        Standard deviation of each piston length (length), 0 to the outer platform radius.
    stewart : bool
        For the Stewart counterpart: six pistons, all with ``piston_sigma``
        (``motor_sigma`` is not used).

    The error twist is J dq with J the forward Jacobian
    (:func:`hybridpm.jacobian.forward_jacobian`), so its covariance is J S J^T with
    S = diag(sigma^2).  Raises ``numpy.linalg.LinAlgError`` at a singular pose.
    """
    ms, ps = actuator_sigmas(design, motor_sigma, piston_sigma, stewart=stewart)
    arr, single = as_batch(poses, 6)
    if stewart:
        J = stewart_forward_jacobian(design, arr)
        sigma = np.full(6, ps)
    else:
        J = forward_jacobian(design, arr)
        sigma = np.array([ms] * 3 + [ps] * 3)
    return ellipsoid_from_jacobian(J[0] if single else J, sigma)


def ellipsoid_from_jacobian(J: np.ndarray, sigma) -> ErrorEllipsoid:
    """:func:`error_ellipsoid` from forward Jacobians J (6, 6) or (N, 6, 6) at hand and the
    actuator sigmas (6,) (radians and length); unbatched for one J."""
    J = np.asarray(J, dtype=float)
    Js = J.reshape(-1, 6, 6) * np.asarray(sigma, dtype=float)
    cov = Js @ np.swapaxes(Js, -1, -2)
    axes = []
    for block in (slice(0, 3), slice(3, 6)):
        val, vec = np.linalg.eigh(cov[:, block, block])
        axes += [np.sqrt(np.maximum(val[:, ::-1], 0.0)), vec[:, :, ::-1]]
    corners = Js @ _CORNERS  # (N, 6, 64): error twists at the corners of the box
    worst = [np.linalg.norm(corners[:, b], axis=1).max(axis=1) for b in (slice(0, 3), slice(3, 6))]
    out = ErrorEllipsoid(cov, *axes, *worst)
    if J.ndim == 2:
        return ErrorEllipsoid(*(getattr(out, f.name)[0] for f in fields(ErrorEllipsoid)))
    return out
