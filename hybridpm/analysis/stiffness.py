"""The stiffness matrix of the platform held by elastic actuators (SI).

Every actuator is a linear spring on its own coordinate (:mod:`.elastic`); joints are ideal.
Small platform displacements are x = (dp, dphi): the translation of the platform-frame
origin and the rotation vector of R_new R_old^T, both in the base frame, in m and rad.
The design and poses are converted from ``length_unit`` (metres per design unit, mm by
default).

With q(x) the actuator coordinates (the closed-form inverse kinematics) the springs store
U_s = sum k_i (q_i - q0_i)^2 / 2, and forces f_j at platform points p_j have the potential
U_l = -sum f_j . (t + R p_j).  The tangent stiffness K = -dW/dx (W the total wrench on the
platform, moment about its origin, in the base frame) is, with A = dq/dx, the spring
tensions s_i = k_i (q_i - q0_i) and r = R p,

    K = A^T diag(k) A + sum_i s_i d^2 q_i/dx^2 - [[0, 0], [0, [A^T s]x / 2]] + K_load,
    K_load = [[0, 0], [0, sum_j ((f_j . r_j) I - r_j f_j^T)]].

At an equilibrium A^T s equals the load wrench w, and K is the Hessian of U_s + U_l: it is
symmetric.  A dead couple c has no potential and leaves the skew part -[c]x / 2 in the
rotation block (``docs/stiffness.md`` derives both).
"""

from __future__ import annotations

import weakref

import numpy as np

from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.units import DEFAULT_LENGTH_UNIT, si_design, si_linear
from ..parallel import for_chunks
from .elastic import ActuatorStiffness, PlatformLoad

#: Poses per chunk of the batched kernels (keeps their temporaries in cache).
CHUNK = 2048

# v @ _SKEW is [v]x flattened row by row.
_SKEW = np.zeros((3, 9))
_SKEW[2, 1], _SKEW[1, 2], _SKEW[2, 3] = -1.0, 1.0, 1.0
_SKEW[0, 5], _SKEW[1, 6], _SKEW[0, 7] = -1.0, -1.0, 1.0


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x (..., 3, 3) of vectors v (..., 3): [v]x b = v x b."""
    return (v @ _SKEW).reshape(v.shape + (3,))


_MOTOR_FRAMES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _motor_frames(data) -> tuple[np.ndarray, np.ndarray]:
    """Per motor leg: (e1 e2) as columns (3, 3, 2), and (3, 2, 6) with rows (e1 | e2) and
    (e2 | -e1), so that (c, s) times it is (w | n); kept per design."""
    frames = _MOTOR_FRAMES.get(data)
    if frames is None:
        e1, e2 = data.act_tangents[:3], data.act_normals[:3]
        columns = np.stack([e1, e2], axis=2)
        rows = np.stack([np.concatenate([e1, e2], 1), np.concatenate([e2, -e1], 1)], axis=1)
        frames = _MOTOR_FRAMES[data] = (columns, rows)
    return frames


class ElasticLegs:
    """Leg geometry of platform poses (t, R) in SI, in actuator order, with the first
    derivatives of the actuator coordinates with respect to x = (dp, dphi).

    Attributes (arrays over the batch N)
    ------------------------------------
    arm : (N, 6, 3)
        r_i = R p_i.
    length : (N, 6)
        Leg lengths |d_i| (m), d_i = t + r_i - B_i.
    coordinates : (N, 6)
        Geometric actuator coordinates: the motor angles atan2(d . e2, d . e1) (rad, the
        reading without its offset), then the piston lengths (m); six lengths for the
        Stewart counterpart.
    grad : (N, 6, 3)
        a_i = dq_i / dd_i: n / rho on a motor (n the normal of the leg's plane through its
        axis, rho = d . w the anchor's distance from the axis), u = d / |d| on a piston.
    rows : (N, 6, 6)
        A = dq/dx, row i = (a_i, r_i x a_i): the inverse Jacobian in SI.
    rho, normal, inplane : (N, 3), (N, 3, 3), (N, 3, 3)
        On the motor legs (not for the Stewart counterpart): rho, n, and the in-plane
        direction w = -dn/dtheta.
    """

    def __init__(self, design: Design, t: np.ndarray, R: np.ndarray, *, stewart: bool = False):
        data = design.derived
        self.stewart = stewart
        self.arm = np.matmul(R, data.act_platform.T).transpose(0, 2, 1)
        d = self.arm + (t[:, None, :] - data.act_base)
        self.length = np.sqrt((d * d).sum(axis=2))
        grad = np.empty_like(d)
        with np.errstate(invalid="ignore", divide="ignore"):
            if stewart:
                np.divide(d, self.length[..., None], out=grad)
                self.coordinates = self.length
            else:
                columns, rows = _motor_frames(data)
                ab = np.matmul(d[:, :3, None, :], columns)[:, :, 0]
                self.rho = np.hypot(ab[..., 0], ab[..., 1])
                both = np.matmul((ab / self.rho[..., None])[:, :, None, :], rows)[:, :, 0]
                self.inplane, self.normal = both[..., :3], both[..., 3:]
                np.divide(self.normal, self.rho[..., None], out=grad[:, :3])
                np.divide(d[:, 3:], self.length[:, 3:, None], out=grad[:, 3:])
                self.coordinates = np.concatenate(
                    [np.arctan2(ab[..., 1], ab[..., 0]), self.length[:, 3:]], axis=1
                )
        self.grad = grad
        #: [r_i]x (N, 6, 3, 3), for the cross products with the arms.
        self.arm_skew = skew(self.arm)
        self.rows = np.concatenate([grad, np.matmul(self.arm_skew, grad[..., None])[..., 0]], 2)

    @property
    def pistons(self) -> slice:
        """The actuators that are pistons: 3..5, or all six for the Stewart counterpart."""
        return slice(0, 6) if self.stewart else slice(3, 6)


def gram(rows: np.ndarray, k: np.ndarray) -> np.ndarray:
    """A^T diag(k) A for rows A (N, 6, 6) and weights k (N, 6): the unloaded stiffness."""
    return np.matmul(np.swapaxes(rows * k[..., None], 1, 2), rows)


def tangent_stiffness(
    legs: ElasticLegs,
    k: np.ndarray,
    tension: np.ndarray,
    load: PlatformLoad | None = None,
    R: np.ndarray | None = None,
) -> np.ndarray:
    """-dW/dx (N, 6, 6): the tangent stiffness at any state, equilibrium or not.

    Parameters
    ----------
    legs : ElasticLegs
    k : array (N, 6)
        Spring constants (N m/rad, N/m).
    tension : array (N, 6)
        Spring tensions s_i = k_i (q_i - q0_i) (N m, N).
    load : PlatformLoad, optional
        The load, with the rotations ``R`` (N, 3, 3) of the poses.

    The second derivatives of the coordinates are d^2 q/dx^2 = Jd^T G Jd +
    [[0, 0], [0, sym(a r^T) - (a . r) I]] with Jd = [I, -[r]x] and G = d^2 q/dd^2:
    (I - u u^T) / L on a piston, -(w n^T + n w^T) / rho^2 on a motor.  Summed with the
    -[A^T s]x / 2 of the moving moment arm, the rotation block collects
    sum_i s_i (r_i a_i^T - (a_i . r_i) I).
    """
    n = len(k)
    pistons = legs.pistons
    beta = tension[:, pistons] / legs.length[:, pistons]
    weights = k.copy()
    weights[:, pistons] -= beta
    K = gram(legs.rows, weights)
    flat = K.reshape(n, 36)
    arm_p = legs.arm[:, pistons]
    # Pistons: beta Jd^T Jd = beta [[I, -[r]x], [[r]x, |r|^2 I - r r^T]]; |r| = |p|.
    moment = skew(np.matmul(beta[:, None, :], arm_p)[:, 0])
    K[:, :3, 3:] -= moment
    K[:, 3:, :3] += moment
    flat[:, 0:15:7] += beta.sum(axis=1)[:, None]
    M = np.matmul(np.swapaxes(legs.arm * tension[..., None], 1, 2), legs.grad)
    if load is not None:
        M -= R @ load.first_moment
    radii = (legs.arm[0, pistons] ** 2).sum(axis=1) if n else np.zeros(0)
    K[:, 3:, 3:] += M - np.matmul(np.swapaxes(arm_p * beta[..., None], 1, 2), arm_p)
    flat[:, 21:36:7] += (beta @ radii - np.trace(M, axis1=1, axis2=2))[:, None]
    if not legs.stewart:
        # Motors: s Jd^T G Jd = -(s / rho) (W A_i^T + A_i W^T), W = (w, r x w).
        w = legs.inplane
        W = np.concatenate([w, np.matmul(legs.arm_skew[:, :3], w[..., None])[..., 0]], axis=2)
        X = np.matmul(
            np.swapaxes(W * (tension[:, :3] / legs.rho)[..., None], 1, 2), legs.rows[:, :3]
        )
        K -= X
        K -= np.swapaxes(X, 1, 2)
    return K


def solve_batch(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with M x = b for matrices (N, 6, 6) and vectors (N, 6); NaN where M is singular."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        try:
            return np.linalg.solve(M, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            finite = np.all(np.isfinite(M), axis=(1, 2))
            ok = finite & (np.linalg.det(np.where(finite[:, None, None], M, 0.0)) != 0.0)
            out = np.full(b.shape, np.nan)
            if ok.any():
                out[ok] = np.linalg.solve(M[ok], b[ok][..., None])[..., 0]
            return out


def preload(legs: ElasticLegs, wrench: np.ndarray) -> np.ndarray:
    """Spring tensions s (N, 6) that balance ``wrench`` (N, 6): A^T s = w.

    The actuators' holding efforts are -s (:func:`hybridpm.dynamics.holding_efforts`).
    """
    return solve_batch(np.swapaxes(legs.rows, 1, 2), wrench)


def equilibrium_stiffness(
    legs: ElasticLegs, k: np.ndarray, load: PlatformLoad | None, R: np.ndarray
) -> np.ndarray:
    """K (N, 6, 6) at poses that are equilibria under ``load`` (None: unloaded)."""
    if load is None or load.is_zero:
        return gram(legs.rows, k)
    return tangent_stiffness(legs, k, preload(legs, load.wrench(R)), load, R)


def stiffness_matrix(
    design: Design,
    poses,
    actuators: ActuatorStiffness,
    load: PlatformLoad | None = None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
) -> np.ndarray:
    """Stiffness matrices K of the platform at equilibrium poses, SI.

    Parameters
    ----------
    design : Design
    poses : array (6,) or (N, 6)
        Equilibrium poses (design length unit, radians): under ``load`` the actuators' rest
        positions are those that hold the platform exactly there.
    actuators : ActuatorStiffness
    load : PlatformLoad, optional
        None: unloaded, K = A^T diag(k) A.  Otherwise the actuators carry the tensions s
        with A^T s = w that balance the load (their holding efforts are -s), which adds the
        geometric term and the load's own term.
    length_unit : metres per design unit or a unit name (default mm)
    stewart : bool
        The Stewart counterpart: six pistons on the same anchors, each leg with the piston
        stiffness of its branch.

    Returns
    -------
    array (6, 6) or (N, 6, 6)
        Rows and columns (dp_x, dp_y, dp_z, dphi_x, dphi_y, dphi_z): blocks in N/m, N/rad
        and N m/rad.  Symmetric unless the load holds a dead couple.  Not finite where a
        motor leg lies on its axis (second-kind singularity, infinitely stiff there) or,
        under a load, where the load cannot be held (first kind).
    """
    arr, single = as_batch(poses, 6)
    out = np.empty((len(arr), 6, 6))

    def work(rows: slice, K: np.ndarray, legs: ElasticLegs) -> None:
        out[rows] = K

    over_chunks(design, arr, actuators, load, length_unit, stewart, work)
    return out[0] if single else out


def over_chunks(design, poses, actuators, load, length_unit, stewart, work) -> None:
    """Call ``work(rows, K, legs)`` with the equilibrium stiffness of every chunk of poses
    (N, 6) (design unit), over every core; see :func:`stiffness_matrix`."""
    ds, ps = si_design(design, length_unit), si_linear(poses, length_unit)

    def chunk(rows: slice) -> None:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            R = rotation_matrix(ps[rows])
            legs = ElasticLegs(ds, ps[rows, :3], R, stewart=stewart)
            k = actuators.values(legs.length, stewart=stewart)
            work(rows, equilibrium_stiffness(legs, k, load, R), legs)

    for_chunks(chunk, len(ps), CHUNK)


def equal_motor_stiffness(
    design: Design, piston_stiffness: float, length_unit=DEFAULT_LENGTH_UNIT
) -> float:
    """Motor stiffness (N m/rad) that makes a motor leg as stiff at its anchor as a piston
    of ``piston_stiffness`` (N/m) along its leg, at the reset pose.

    A motor of torsional stiffness k_theta resists a force at its anchor along the leg
    plane's normal n like a spring k_theta / rho^2 (rho the anchor's distance from the
    motor axis), so k_theta = k_p rho^2, averaged over the three motors (rho = the stroke
    in the thesis design).
    """
    ds = si_design(design, length_unit)
    reset = si_linear(design.reset_pose[None], length_unit)
    legs = ElasticLegs(ds, reset[:, :3], rotation_matrix(reset))
    return float(piston_stiffness * np.mean(legs.rho[0] ** 2))
