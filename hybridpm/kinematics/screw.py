"""The thesis's screw formulation (chapters 2 and 4) and its forward kinematics.

Screws are arrays (..., 6) of Plücker coordinates (L, M, N, P, Q, R): the unit direction
e = (L, M, N) and its moment e° = rho x e about the base origin (eq. 2.6, 2.7).

Each leg v is a serial chain of unit screws, built with the recurrent screw equations
(2.28) and (2.30):

- E1: the vertical line through the U-joint centre B_v (a reference axis),
- E2: the radial axis (c_v, s_v, 0) through the origin, the first U-joint axis,
- E3: the second U-joint axis, E1 turned about E2 by a13,
- E4: the leg, E2 turned about E3 by a24 (eq. 4.1),
- E5: the first axis of the spherical joint, perpendicular to E3 and E4 and at the
  distance a35 from E3 along E4 (eq. 4.1).

E4 and E5 meet in the spherical-joint centre A_v (eq. 4.3).  The forward kinematics of
section 4.1.3 solves the 12 passive joint values from the 12 distances (4.4) between the
six platform points.

Accuracy note: the six platform anchors are coplanar, and a planar framework of 12 bars is
infinitesimally flexible out of its plane, so the Jacobian of the distance equations is
singular at every solution.  The solver therefore converges only linearly in that
direction, and its joint values agree with the pose-based Newton solver of
:mod:`hybridpm.forward` to about the square root of the residual tolerance (the thesis's
"accuracy limitation"); the pose fitted through the six points is much closer.

The formulation is the thesis's own: it holds for the thesis layout only (base points on
the radial first U-joint axes in the plane z = 0, no actuator offsets; any platform
anchors).  A built machine's general geometry (:class:`hybridpm.model.design.LegGeometry`)
is refused with a ``ValueError`` that says which part departs from it; the Newton solver of
:mod:`hybridpm.kinematics.forward` handles every geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..model.design import Design
from ..model.legs import BRANCH_ANGLES, MOTOR_LEGS, PISTON_LEGS, RADIAL_AXES
from ..model.pose import as_batch, euler_from_matrix

#: Pairs (0-based) of platform points whose distances are the equations (4.4).
DISTANCE_PAIRS = np.array(
    [(0, 1), (2, 3), (4, 5), (0, 2), (2, 4), (4, 0), (1, 3), (3, 5), (5, 1), (5, 0), (1, 2), (3, 4)]
)


def unit_screw(direction, point) -> np.ndarray:
    """Plücker coordinates of the line through ``point`` along the unit ``direction``.

    Shapes (..., 3) each; the result is (..., 6).
    """
    e = np.asarray(direction, dtype=float)
    rho = np.asarray(point, dtype=float)
    return np.concatenate(np.broadcast_arrays(e, np.cross(rho, e)), axis=-1)


def recurrent_screw(Ei, Ej, alpha, a) -> np.ndarray:
    """Screw E_k from E_i and the common perpendicular E_j (eq. 2.28 and 2.30).

    E_k is perpendicular to E_j and meets it; the dual angle from E_i to E_k is
    alpha + w a (twist angle alpha in radians, distance a along E_j).  Shapes (..., 6)
    and broadcastable arrays.
    """
    Ei, Ej = np.asarray(Ei, dtype=float), np.asarray(Ej, dtype=float)
    Li, Mi, Ni, Pi, Qi, Ri = np.moveaxis(Ei, -1, 0)
    Lj, Mj, Nj, Pj, Qj, Rj = np.moveaxis(Ej, -1, 0)
    s, c = np.sin(alpha), np.cos(alpha)
    Lij, Mij, Nij = Mi * Nj - Ni * Mj, Ni * Lj - Li * Nj, Li * Mj - Mi * Lj
    Lk = Lij * s + Li * c
    Mk = Mij * s + Mi * c
    Nk = Nij * s + Ni * c
    Pk = (Mi * Rj + Nj * Qi - Ni * Qj - Mj * Ri - a * Li) * s + (Lij * a + Pi) * c
    Qk = (Ni * Pj + Lj * Ri - Li * Rj - Nj * Pi - a * Mi) * s + (Mij * a + Qi) * c
    Rk = (Li * Qj + Mj * Pi - Mi * Pj - Lj * Qi - a * Ni) * s + (Nij * a + Ri) * c
    return np.stack(np.broadcast_arrays(Lk, Mk, Nk, Pk, Qk, Rk), axis=-1)


def require_thesis_layout(design: Design) -> None:
    """Raise ``ValueError`` unless ``design`` has the thesis layout of the module docstring."""
    data = design.derived
    problems = []
    if not np.allclose(data.joint_axes, RADIAL_AXES, rtol=0.0, atol=1e-12):
        problems.append("first U-joint axes not radial")
    B = data.base_points
    if not np.allclose(np.cross(B, RADIAL_AXES), 0.0, rtol=0.0, atol=1e-12 * design.outer_radius):
        problems.append("base points off their radial axes")
    if data.has_offsets:
        problems.append("actuator offsets")
    if problems:
        raise ValueError(
            "the thesis's screw formulation holds for the thesis layout only; this design "
            "has " + ", ".join(problems) + " (use hybridpm.kinematics.forward_kinematics)"
        )


def branch_screws(design: Design, a13, a24, a35) -> np.ndarray:
    """Screws E1..E5 of every leg, shape (..., 6, 5, 6), for joint values (..., 6).

    The thesis design's base points are used; E4 and E5 are those of eq. (4.1).
    ``ValueError`` for a design without the thesis layout (:func:`require_thesis_layout`).
    """
    require_thesis_layout(design)
    a13, a24, a35 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a13, a24, a35)))
    c, s = np.cos(BRANCH_ANGLES), np.sin(BRANCH_ANGLES)
    zeros, ones = np.zeros(6), np.ones(6)
    B = design.base_points
    E1 = np.broadcast_to(unit_screw(np.stack([zeros, zeros, ones], 1), B), a13.shape + (6,))
    E2 = np.broadcast_to(unit_screw(np.stack([c, s, zeros], 1), 0.0 * B), a13.shape + (6,))
    E3 = recurrent_screw(E1, E2, a13, 0.0)
    E4 = recurrent_screw(E2, E3, a24, 0.0)
    E5 = recurrent_screw(E3, E4, np.pi / 2, -a35)
    return np.stack([E1, E2, E3, E4, E5], axis=-2)


def screw_intersection(E4, E5) -> np.ndarray:
    """Point where two intersecting screws meet (eq. 4.3), shape (..., 3).

    y and z follow (4.3) from P4 and P5; x follows from Q4 (or from R4 when the leg is
    nearly horizontal, where Q4 carries no information on x).
    """
    L4, M4, N4, P4, Q4, R4 = np.moveaxis(np.asarray(E4, dtype=float), -1, 0)
    L5, M5, N5, P5, _, _ = np.moveaxis(np.asarray(E5, dtype=float), -1, 0)
    L12 = M4 * N5 - N4 * M5
    y = (M4 * P5 - M5 * P4) / L12
    z = (N4 * P5 - N5 * P4) / L12
    use_q = np.abs(N4) >= np.abs(M4)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(use_q, (z * L4 - Q4) / N4, (R4 + y * L4) / M4)
    return np.stack([x, y, z], axis=-1)


def branch_points(design: Design, a13, a24, a35) -> np.ndarray:
    """Spherical-joint centres of the six legs from their joint values, shape (..., 6, 3)."""
    E = branch_screws(design, a13, a24, a35)
    return screw_intersection(E[..., 3, :], E[..., 4, :])


def distance_targets(design: Design) -> np.ndarray:
    """The 12 platform-point distances of eq. (4.4), shape (12,)."""
    p = design.platform_points
    return np.linalg.norm(p[DISTANCE_PAIRS[:, 0]] - p[DISTANCE_PAIRS[:, 1]], axis=1)


@dataclass(frozen=True)
class ThesisFKResult:
    """Result of :func:`thesis_forward_kinematics`.

    ``pose`` (6,) is fitted through the six points (NaN if not ``success``); ``joints`` is
    (6, 3) of (a13, a24, a35) per leg; ``points`` (6, 3) the spherical-joint centres;
    ``residual`` the largest distance error; ``fit_error`` the largest distance between
    the points and the rigid platform placed at ``pose``.
    """

    pose: np.ndarray
    joints: np.ndarray
    points: np.ndarray
    residual: float
    fit_error: float
    success: bool


def thesis_forward_kinematics(design: Design, actuators, tol: float = 1e-9) -> ThesisFKResult:
    """The thesis's forward kinematics: 12 passive joint values from the distances (4.4).

    Parameters
    ----------
    actuators : array (6,)
        Motors 1..3 (radians) and pistons 1..3 (length).
    tol : float
        Success threshold on the distance residual and the rigid fit, relative to the
        characteristic length.

    Starts as section 4.1.3 says: each outer leg's a13 from the neighbouring motor, each
    inner leg's a35 from the neighbouring piston, every a24 = pi/2.
    """
    require_thesis_layout(design)
    act, _ = as_batch(actuators, 6, "actuators")
    act = act[0]
    motors, pistons = act[:3], act[3:]
    x0 = np.concatenate([motors, np.full(6, np.pi / 2), pistons])
    targets = distance_targets(design)
    scale = design.characteristic_length

    def joints_of(u):
        a13 = np.empty(u.shape[:-1] + (6,))
        a35 = np.empty(u.shape[:-1] + (6,))
        a13[..., MOTOR_LEGS], a13[..., PISTON_LEGS] = motors, u[..., :3]
        a35[..., MOTOR_LEGS], a35[..., PISTON_LEGS] = u[..., 9:], pistons
        return a13, u[..., 3:9], a35

    def residuals(u):
        pts = branch_points(design, *joints_of(u))
        d = np.linalg.norm(
            pts[..., DISTANCE_PAIRS[:, 0], :] - pts[..., DISTANCE_PAIRS[:, 1], :], axis=-1
        )
        return (d - targets) / scale

    def jacobian(u):
        # Forward differences with scipy's step, the 12 steps as one batch of joint values
        # (one evaluation of the screws instead of twelve).
        h = np.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(u))
        h = (u + h) - u
        return ((residuals(u + np.diag(h)) - residuals(u)) / h[:, None]).T

    sol = least_squares(
        residuals,
        x0,
        jac=jacobian,
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=2000,
    )
    a13, a24, a35 = joints_of(sol.x)
    points = branch_points(design, a13, a24, a35)
    pose, fit = fit_pose(design.platform_points, points)
    residual = float(np.max(np.abs(sol.fun)) * scale)
    # The out-of-plane flex (module note) leaves errors of order sqrt(residual).
    success = bool(residual <= tol * scale and fit <= np.sqrt(tol) * scale)
    return ThesisFKResult(
        pose=pose if success else np.full(6, np.nan),
        joints=np.stack([a13, a24, a35], axis=1),
        points=points,
        residual=residual,
        fit_error=fit,
        success=success,
    )


def fit_pose(platform_points: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, float]:
    """Rigid pose that best maps the platform points onto ``points`` (Kabsch), and its error.

    Shapes (6, 3) each; returns the pose (6,) and the largest point distance after the
    fit.  A mirror-image point set gives a proper rotation with a large error.
    """
    pc, qc = platform_points.mean(axis=0), points.mean(axis=0)
    H = (platform_points - pc).T @ (points - qc)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    t = qc - R @ pc
    err = float(np.max(np.linalg.norm(platform_points @ R.T + t - points, axis=1)))
    return np.concatenate([t, euler_from_matrix(R)]), err
