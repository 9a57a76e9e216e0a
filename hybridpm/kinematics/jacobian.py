"""Leg constraints, their Jacobians, velocities and singularities (thesis section 1.4).

The six leg constraints f(q, x) = 0, in the order of the actuator vector, are

- motor k on leg v = 1, 3, 5: (A_v - B_v) . n_v(theta_k) = 0, where n_v(theta) =
  -sin(theta - o_k) e1_v + cos(theta - o_k) e2_v is the normal of the plane that holds the
  first U-joint axis and the leg (the second U-joint axis), o_k the motor's offset and
  (u, e1, e2) the leg frame of :mod:`hybridpm.model.derived`; in the thesis design
  n_v = (-s_v sin theta, c_v sin theta, cos theta);
- piston k on leg v = 2, 4, 6: |A_v - B_v| - (L_k - o_k) = 0.

Velocities of the platform are twists (v, omega): the velocity of the platform-frame origin
and the angular velocity, both in the base frame.  Differentiating the constraints gives
J_x (v, omega) = J_q qdot with J_x = df/d(v, omega) and J_q = -df/dq, which is diagonal:
1 for a piston, and a35 sin(a24), the distance of the anchor from the motor axis, for a
motor.

Singularities use the thesis's naming: *first kind* when J_x is singular (the platform can
move with all actuators locked), *second kind* when J_q is singular (a motor leg lies along
its axis and the platform loses a direction of motion), *combined* when both are.
Both tests are made on dimensionally homogeneous matrices: rotations are scaled by the
characteristic length ``Design.characteristic_length`` (the outer platform radius), and a
matrix counts as singular when its smallest singular value is below ``SINGULARITY_TOL`` times
its largest.
"""

from __future__ import annotations

import numpy as np

from ..model.design import Design
from ..model.pose import _rotation, as_batch, euler_rate_matrix
from ..model.vec3 import cross, over_length
from .inverse import inverse_kinematics

#: Relative tolerance on singular values below which a Jacobian counts as singular.
SINGULARITY_TOL = 1e-6
#: Singularity class names, with the thesis's naming.
SINGULARITY_CLASSES = ("none", "first kind", "second kind", "combined")


def _motor_angles(design: Design, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = design.derived
    geometric = theta - data.offsets[:3] if data.has_offsets else theta
    return np.sin(geometric)[..., None], np.cos(geometric)[..., None]


def motor_normals(design: Design, theta: np.ndarray) -> np.ndarray:
    """Plane normals n(theta) of the motor legs for motor readings (N, 3), shape (N, 3, 3)."""
    st, ct = _motor_angles(design, theta)
    data = design.derived
    return -st * data.act_tangents[:3] + ct * data.act_normals[:3]


def motor_inplane(design: Design, theta: np.ndarray) -> np.ndarray:
    """Unit directions w(theta) = -dn/dtheta in the motor-leg planes, shape (N, 3, 3)."""
    st, ct = _motor_angles(design, theta)
    data = design.derived
    return ct * data.act_tangents[:3] + st * data.act_normals[:3]


class LegState:
    """Anchor geometry of a batch of poses, in actuator order (motors, then pistons).

    Attributes are arrays over the batch: ``arm`` (N, 6, 3) the rotated platform anchors
    R p_v, ``anchor`` (N, 6, 3) the anchors A_v, ``leg`` (N, 6, 3) the leg vectors
    A_v - B_v and ``length`` (N, 6) their lengths.
    """

    __slots__ = ("arm", "anchor", "leg", "length")

    def __init__(self, design: Design, poses: np.ndarray):
        data = design.derived
        R = _rotation(poses[:, 3], poses[:, 4], poses[:, 5])
        self.arm = np.matmul(R, data.act_platform.T).transpose(0, 2, 1)
        self.anchor = self.arm + poses[:, None, :3]
        self.leg = self.anchor - data.act_base
        self.length = np.sqrt(np.einsum("nki,nki->nk", self.leg, self.leg))


def _directions(state: LegState, normals: np.ndarray) -> np.ndarray:
    """Row directions of J_x: the motor plane normals and the piston unit vectors (NaN for a
    piston leg of zero length, which has no direction)."""
    unit = over_length(state.leg[:, 3:], state.length[:, 3:, None])
    return np.concatenate([normals, unit], axis=1)


def constraint_residuals(
    design: Design, state: LegState, normals: np.ndarray, pistons: np.ndarray
) -> np.ndarray:
    """Residuals f (N, 6) of the leg constraints for piston readings (N, 3), length units."""
    motor = np.einsum("nki,nki->nk", state.leg[:, :3], normals)
    data = design.derived
    lengths = pistons - data.offsets[3:] if data.has_offsets else pistons
    return np.concatenate([motor, state.length[:, 3:] - lengths], axis=1)


def _jx_rows(state: LegState, directions: np.ndarray) -> np.ndarray:
    return np.concatenate([directions, cross(state.arm, directions)], axis=2)


def _motor_jq(state: LegState, inplane: np.ndarray) -> np.ndarray:
    return np.einsum("nki,nki->nk", state.leg[:, :3], inplane)


def constraint_jacobians(design: Design, poses, actuators=None) -> tuple[np.ndarray, np.ndarray]:
    """J_x and J_q of the leg constraints at ``poses`` with J_x (v, omega) = J_q qdot.

    Parameters
    ----------
    poses : array (6,) or (N, 6)
    actuators : array (6,) or (N, 6), optional
        Actuator values; by default the inverse kinematics of ``poses``.

    Returns
    -------
    J_x : array (6, 6) or (N, 6, 6)
        Rows in actuator order, columns (v_x, v_y, v_z, omega_x, omega_y, omega_z).
    J_q : array (6,) or (N, 6)
        The diagonal of J_q.
    """
    arr, single = as_batch(poses, 6)
    if actuators is None:
        act = inverse_kinematics(design, arr)
    else:
        act, _ = as_batch(actuators, 6, "actuators")
    state = LegState(design, arr)
    theta = act[:, :3]
    jx = _jx_rows(state, _directions(state, motor_normals(design, theta)))
    motor_q = _motor_jq(state, motor_inplane(design, theta))
    jq = np.concatenate([motor_q, np.ones_like(motor_q)], axis=1)
    return (jx[0], jq[0]) if single else (jx, jq)


def scaled_jacobians(jx: np.ndarray, jq: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """J_x (..., 6, 6) and J_q (..., 6) of the same poses with every length times ``scale``
    (e.g. metres per design unit): the moment columns of J_x and the motor entries of J_q
    are lengths, the rest is dimensionless."""
    jx, jq = np.array(jx, dtype=float), np.array(jq, dtype=float)
    jx[..., 3:] *= scale
    jq[..., :3] *= scale
    return jx, jq


def inverse_jacobian(design: Design, poses) -> np.ndarray:
    """Matrix J^-1 with qdot = J^-1 (v, omega), shape (6, 6) or (N, 6, 6).

    Rows give motor rates (rad/s) and piston rates (length/s) per unit twist.  A motor row
    is infinite (or NaN) at a second-kind singularity (its J_q entry is 0), a piston row
    NaN for a leg of zero length.
    """
    jx, jq = constraint_jacobians(design, poses)
    return _rows_over(jx, jq)


def _rows_over(jx: np.ndarray, jq: np.ndarray) -> np.ndarray:
    """J_x with row i divided by J_q[i]: inf or NaN where J_q[i] is 0, the limit."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return jx / jq[..., :, None]


def solve_regular(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.linalg.solve(a, b)`` that raises ``numpy.linalg.LinAlgError`` also for
    matrices ``a`` that are not finite (J_x with a leg of zero length), where LAPACK would
    return NaN without a word."""
    if not np.all(np.isfinite(a)):
        raise np.linalg.LinAlgError("Singular matrix: not finite (a leg of zero length)")
    return np.linalg.solve(a, b)


def forward_jacobian(design: Design, poses) -> np.ndarray:
    """Matrix J with (v, omega) = J qdot, shape (6, 6) or (N, 6, 6).

    Raises ``numpy.linalg.LinAlgError`` at an exactly singular pose or one with a leg of
    zero length.
    """
    jx, jq = constraint_jacobians(design, poses)
    return solve_regular(jx, np.eye(6)) * jq[..., None, :]


def inverse_velocity(design: Design, poses, twists) -> np.ndarray:
    """Actuator rates qdot for platform twists (v, omega), shape (6,) or (N, 6)."""
    jinv = inverse_jacobian(design, poses)
    return np.einsum("...ij,...j->...i", jinv, np.asarray(twists, dtype=float))


def forward_velocity(design: Design, poses, rates) -> np.ndarray:
    """Platform twists (v, omega) for actuator rates qdot, shape (6,) or (N, 6); the errors
    of :func:`forward_jacobian`."""
    jx, jq = constraint_jacobians(design, poses)
    rhs = jq * np.asarray(rates, dtype=float)
    return solve_regular(jx, rhs[..., None])[..., 0]


def twist_from_pose_rate(poses, pose_rates) -> np.ndarray:
    """Twist (v, omega) from pose rates (xdot, ydot, zdot, roll', pitch', yaw')."""
    rates = np.asarray(pose_rates, dtype=float)
    omega = np.einsum("...ij,...j->...i", euler_rate_matrix(poses), rates[..., 3:])
    return np.concatenate([rates[..., :3], omega], axis=-1)


def pose_rate_from_twist(poses, twists) -> np.ndarray:
    """Pose rates (xdot, ydot, zdot, roll', pitch', yaw') from twists (v, omega)."""
    tw = np.asarray(twists, dtype=float)
    eul = np.linalg.solve(euler_rate_matrix(poses), tw[..., 3:, None])[..., 0]
    return np.concatenate([tw[..., :3], eul], axis=-1)


def homogeneous_jacobian(design: Design, poses) -> np.ndarray:
    """Dimensionally homogeneous inverse Jacobian, shape (6, 6) or (N, 6, 6).

    J^-1 with its angular columns divided and its motor rows multiplied by the
    characteristic length, so that every entry is dimensionless; not finite where
    :func:`inverse_jacobian` is not.
    """
    jx, jq = constraint_jacobians(design, poses)
    return _homogeneous(jx, jq, design.characteristic_length)


def _homogeneous(jx: np.ndarray, jq: np.ndarray, length: float) -> np.ndarray:
    h = _rows_over(jx, jq)
    with np.errstate(invalid="ignore"):  # inf times the length stays inf, NaN stays NaN
        h[..., :, 3:] /= length
        h[..., :3, :] *= length
    return h


def conditioning(design: Design, poses) -> tuple[np.ndarray, np.ndarray]:
    """Inverse condition number (in [0, 1], 0 when singular) and smallest singular value.

    Both of the homogeneous Jacobian :func:`homogeneous_jacobian`; scalars or (N,).
    A pose where the Jacobian is not finite (a leg of zero length, a motor leg on its
    radial axis) counts as singular: both values are 0 there.
    """
    jx, jq = constraint_jacobians(design, poses)
    return conditioning_from(jx, jq, design.characteristic_length)


def conditioning_from(
    jx: np.ndarray, jq: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`conditioning` from J_x (..., 6, 6) and the diagonal of J_q (..., 6) at hand."""
    return inverse_condition(_homogeneous(jx, jq, length))


def inverse_condition(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse condition number and smallest singular value of matrices (..., 6, 6); both
    0 for a matrix that is not finite (a singular pose)."""
    finite = np.all(np.isfinite(h), axis=(-2, -1))
    sv = np.linalg.svd(np.where(finite[..., None, None], h, 0.0), compute_uv=False)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv_cond = np.nan_to_num(sv[..., -1] / sv[..., 0])
    return inv_cond, sv[..., -1]


def surely_regular(det, frobenius_sq, tol: float):
    """True where a 6x6 matrix with this determinant and squared Frobenius norm has
    sigma_min >= tol sigma_max for sure (False means: look closer, e.g. with an SVD).

    sigma_min >= |det| / sigma_max^5 and sigma_max <= |J|_F, so |det| >= tol |J|_F^6
    is enough.
    """
    if type(det) is float and type(frobenius_sq) is float:  # not numpy's, which would warn
        # One matrix (the live FK step): plain floats, where errstate alone costs 5 us; a
        # product that overflows is inf, as in numpy.
        return abs(det) >= tol * (frobenius_sq * frobenius_sq * frobenius_sq)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.abs(det) >= tol * np.asarray(frobenius_sq) ** 3


#: Up to this many matrices, :func:`singularity_codes` takes their SVDs at once: for a few,
#: the determinant test that spares most of them costs more than it saves (a live pose).
DIRECT_SVD = 8


def singularity_codes(
    jx: np.ndarray, motor_jq: np.ndarray, length: float, tol: float
) -> np.ndarray:
    """Singularity class indices into ``SINGULARITY_CLASSES`` for J_x (N, 6, 6) and the
    motor entries of J_q (N, 3), with rotations weighted by ``length``: first kind where
    sigma_min < ``tol`` sigma_max, second kind where a motor entry is below ``tol`` length.
    """
    jx_h = jx / np.repeat([1.0, length], 3)
    # A J_x that is not finite (a leg of zero length has no direction) is of the first kind.
    finite = np.isfinite(jx_h).all(axis=(1, 2))
    first = ~finite
    check = finite
    if len(jx_h) > DIRECT_SVD:
        safe = np.where(first[:, None, None], 0.0, jx_h)
        frobenius = np.einsum("nij,nij->n", safe, safe)
        check = finite & ~surely_regular(np.linalg.det(safe), frobenius, tol)
    if check.any():
        sv = np.linalg.svd(jx_h[check], compute_uv=False)
        first[check] = ~(sv[:, -1] >= tol * sv[:, 0])
    second = ~(np.abs(motor_jq).min(axis=1) >= tol * length)
    return first + 2 * second


def singularity(design: Design, poses, tol: float = SINGULARITY_TOL):
    """Singularity class of poses: "none", "first kind", "second kind" or "combined".

    Returns a string for one pose or an array of strings (N,).
    """
    arr, single = as_batch(poses, 6)
    jx, jq = constraint_jacobians(design, arr)
    codes = singularity_codes(jx, jq[:, :3], design.characteristic_length, tol)
    names = np.asarray(SINGULARITY_CLASSES)[codes]
    return str(names[0]) if single else names


#: Growing relative tolerances tried by :func:`nearest_singularity` to name the kind of
#: singularity a pose is near.
NEAR_TOLERANCES = (0.1, 0.3, 1.0)


def nearest_singularity(jx: np.ndarray, motor_jq: np.ndarray, length: float) -> str:
    """The kind of singularity a pose is closest to: the first class flagged as the
    tolerance of :func:`singularity_codes` grows through :data:`NEAR_TOLERANCES`.

    ``jx`` (6, 6) and ``motor_jq`` (3,) are the constraint Jacobian and the motor entries of
    J_q at the pose; ``length`` the characteristic length.  "none" when no class is
    flagged even at the widest tolerance.
    """
    for tol in NEAR_TOLERANCES:
        code = singularity_codes(jx[None], motor_jq[None], length, tol)[0]
        if code:
            return SINGULARITY_CLASSES[code]
    return "none"
