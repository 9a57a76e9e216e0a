"""The batched kernel of the stiffness analysis, with the batch of poses last.

Every array is laid out (component, leg, pose) or (row, column, pose), so each numpy
operation runs over contiguous memory, as the closed-form inverse kinematics does; one BLAS
product gives every linear leg quantity (the arms R p, the leg vectors and the motor legs'
in-plane components) from the pose features (R, t, 1).  Small dense problems are solved in
closed form over the batch: symmetric positive definite 6 x 6 systems by Cholesky, 3 x 3
inverses by the adjugate and symmetric 3 x 3 eigenvalues by the trigonometric formula.  For
a handful of poses LAPACK's single calls are cheaper than the dozens of vector operations,
so these switch to LAPACK below ``SMALL_BATCH`` poses.  Lengths are in m, angles in rad.
"""

from __future__ import annotations

import weakref

import numpy as np

from ..kinematics.jacobian import SINGULARITY_TOL, singularity_codes, surely_regular
from ..model.design import Design
from .elastic import PlatformLoad

#: Below this many poses the 6 x 6 solves go to LAPACK instead of the vectorised Cholesky.
SMALL_BATCH = 64

_WEIGHTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _weights(data) -> np.ndarray:
    """W (42, 13) with W (R00..R22, t, 1) = (arm components (3 x 6), leg vector components
    (3 x 6), motor legs' d . e1 (3), d . e2 (3)); kept per design."""
    W = _WEIGHTS.get(data)
    if W is None:
        P, B = data.act_platform, data.act_base
        W = np.zeros((42, 13))
        for c in range(3):
            for j in range(3):
                W[6 * c : 6 * c + 6, 3 * c + j] = P[:, j]
            W[18 + 6 * c : 24 + 6 * c] = W[6 * c : 6 * c + 6]
            W[18 + 6 * c : 24 + 6 * c, 9 + c] = 1.0
            W[18 + 6 * c : 24 + 6 * c, 12] = -B[:, c]
        legs = W[18:36].reshape(3, 6, 13)[:, :3]
        W[36:39] = np.einsum("cmf,mc->mf", legs, data.act_tangents[:3])
        W[39:42] = np.einsum("cmf,mc->mf", legs, data.act_normals[:3])
        W.flags.writeable = False
        _WEIGHTS[data] = W
    return W


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for vectors along the first axis (3, ...)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


class ElasticLegs:
    """Leg geometry of platform poses (t, R) in SI, in actuator order, with the first
    derivatives of the actuator coordinates with respect to x = (dp, dphi).

    Parameters
    ----------
    design : Design
        In metres (an SI twin).
    t : array (n, 3)
        Positions of the platform origin.
    R : array (n, 3, 3)
        Rotations of the platform.
    stewart : bool
        Six pistons (the Stewart counterpart).

    Attributes (batch last)
    -----------------------
    arm : (3, 6, n)
        r_i = R p_i.
    length : (6, n)
        Leg lengths |d_i| (m), d_i = t + r_i - B_i.
    coordinates : (6, n)
        Geometric actuator coordinates: the motor angles atan2(d . e2, d . e1) (rad, the
        reading without its offset), then the piston lengths (m); six lengths for the
        Stewart counterpart.
    grad : (3, 6, n)
        a_i = dq_i / dd_i: n / rho on a motor (n the normal of the leg's plane through its
        axis, rho the anchor's distance from the axis), u = d / |d| on a piston.
    rows : (6, 6, n)
        rows[:, i] = (a_i, r_i x a_i): row i of A = dq/dx, the inverse Jacobian in SI.
    rho, normal, inplane : (3, n), (3, 3, n), (3, 3, n)
        On the motor legs (not for the Stewart counterpart): rho, n and the in-plane
        direction w = -dn/dtheta.
    """

    def __init__(self, design: Design, t: np.ndarray, R: np.ndarray, *, stewart: bool = False):
        data = design.derived
        n = len(t)
        self.stewart = stewart
        features = np.empty((13, n))
        features[:9] = R.reshape(n, 9).T
        features[9:12] = t.T
        features[12] = 1.0
        out = _weights(data) @ features
        self.arm = out[:18].reshape(3, 6, n)
        d = out[18:36].reshape(3, 6, n)
        self.length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        grad = np.empty((3, 6, n))
        pistons = self.pistons
        with np.errstate(invalid="ignore", divide="ignore"):
            np.divide(d[:, pistons], self.length[pistons], out=grad[:, pistons])
            if stewart:
                self.coordinates = self.length
            else:
                alpha, beta = out[36:39], out[39:42]
                self.rho = np.sqrt(alpha * alpha + beta * beta)
                c, s = alpha / self.rho, beta / self.rho
                e1 = data.act_tangents[:3].T[:, :, None]
                e2 = data.act_normals[:3].T[:, :, None]
                self.normal = c * e2 - s * e1
                self.inplane = c * e1 + s * e2
                np.divide(self.normal, self.rho, out=grad[:, :3])
                self.coordinates = np.concatenate([np.arctan2(beta, alpha), self.length[3:]])
        self.grad = grad
        self.rows = np.concatenate([grad, cross(self.arm, grad)])

    @property
    def pistons(self) -> slice:
        """The actuators that are pistons: 3..5, or all six for the Stewart counterpart."""
        return slice(0, 6) if self.stewart else slice(3, 6)

    def wrench_of(self, tension: np.ndarray) -> np.ndarray:
        """A^T s (6, n): the wrench that spring tensions s (6, n) balance."""
        return (self.rows * tension).sum(axis=1)

    def first_kind(self, k: np.ndarray, det_gram: np.ndarray, length: float) -> np.ndarray:
        """True (n,) where J_x is singular as :func:`hybridpm.singularity` judges it (first
        kind or combined), given the spring constants k (6, n), the determinant of
        A^T diag(k) A (n,) and the characteristic length (m).

        J_x = diag(J_q) A, so det J_x = sqrt(det(A^T k A) / prod k) prod J_q: the house's
        sufficient test needs no factorisation of its own; the poses it leaves unsure go
        to :func:`hybridpm.kinematics.jacobian.singularity_codes`.
        """
        n = self.length.shape[1]
        jq = np.ones((6, n))
        if not self.stewart:
            jq[:3] = self.rho
        rows = self.rows.copy()
        rows[3:] /= length
        frobenius = ((rows * rows).sum(axis=0) * jq * jq).sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            det = np.sqrt(det_gram / k.prod(axis=0)) * jq.prod(axis=0) / length**3
        unsure = np.flatnonzero(~surely_regular(det, frobenius, SINGULARITY_TOL))
        out = np.zeros(n, dtype=bool)
        if len(unsure):
            jx = (self.rows[:, :, unsure] * jq[:, unsure]).transpose(2, 1, 0)
            with np.errstate(invalid="ignore", over="ignore"):
                codes = singularity_codes(jx, jq[:3, unsure].T, length, SINGULARITY_TOL)
            out[unsure] = codes % 2 == 1
        return out

    def second_kind(self, length: float) -> np.ndarray:
        """True (n,) where a motor leg lies on its axis (:func:`hybridpm.singularity`'s
        test, ``length`` in m)."""
        if self.stewart:
            return np.zeros(self.length.shape[1], dtype=bool)
        return ~(self.rho.min(axis=0) >= SINGULARITY_TOL * length)


def gram(rows: np.ndarray, k: np.ndarray) -> np.ndarray:
    """A^T diag(k) A (6, 6, n) for rows (6, 6, n) and weights k (6, n)."""
    return np.einsum("ain,bin->abn", rows * k, rows)


#: LEVI_CIVITA[i, j, c] v[c] = [v]x[i, j]: cross-product matrices in one product.
LEVI_CIVITA = np.zeros((3, 3, 3))
LEVI_CIVITA[1, 2, 0], LEVI_CIVITA[2, 0, 1], LEVI_CIVITA[0, 1, 2] = -1.0, -1.0, -1.0
LEVI_CIVITA[2, 1, 0], LEVI_CIVITA[0, 2, 1], LEVI_CIVITA[1, 0, 2] = 1.0, 1.0, 1.0
_LEVI_ROWS = LEVI_CIVITA.reshape(9, 3)
_EYE = np.eye(3)[:, :, None]


def tangent_stiffness(
    legs: ElasticLegs,
    k: np.ndarray,
    tension: np.ndarray,
    load: PlatformLoad | None = None,
    R: np.ndarray | None = None,
    unloaded: np.ndarray | None = None,
) -> np.ndarray:
    """-dW/dx (6, 6, n): the tangent stiffness at any state, equilibrium or not.

    Parameters
    ----------
    legs : ElasticLegs
    k : array (6, n)
        Spring constants (N m/rad, N/m).
    tension : array (6, n)
        Spring tensions s_i = k_i (q_i - q0_i) (N m, N).
    load : PlatformLoad, optional
        The load, with the rotations ``R`` (n, 3, 3) of the poses.
    unloaded : array (6, 6, n), optional
        A^T diag(k) A when already at hand.

    The second derivatives of the coordinates are d^2 q/dx^2 = Jd^T G Jd +
    [[0, 0], [0, sym(a r^T) - (a . r) I]] with Jd = [I, -[r]x] and G = d^2 q/dd^2:
    (I - u u^T) / L on a piston, -(w n^T + n w^T) / rho^2 on a motor.  Summed with the
    -[A^T s]x / 2 of the moving moment arm, the rotation block collects
    sum_i s_i (r_i a_i^T - (a_i . r_i) I), and a force f at arm r adds (f . r) I - r f^T.
    """
    pistons = legs.pistons
    beta = tension[pistons] / legs.length[pistons]
    K = gram(legs.rows, k) if unloaded is None else unloaded.copy()
    K -= gram(legs.rows[:, pistons], beta)
    # Pistons: beta Jd^T Jd = beta [[I, -[r]x], [[r]x, |r|^2 I - r r^T]]; |r| = |p|.
    arm_p = legs.arm[:, pistons]
    skew = (_LEVI_ROWS @ (arm_p * beta).sum(axis=1)).reshape(3, 3, -1)
    K[:3, 3:] -= skew
    K[3:, :3] += skew
    K[:3, :3] += beta.sum(axis=0) * _EYE
    rot = np.einsum("cin,din->cdn", legs.arm * tension, legs.grad)
    if load is not None:
        rot -= np.einsum("ncj,jd->cdn", R, load.first_moment)
    radii = (arm_p[:, :, 0] ** 2).sum(axis=0) if arm_p.shape[2] else np.zeros(arm_p.shape[1])
    diag = radii @ beta - (rot[0, 0] + rot[1, 1] + rot[2, 2])
    rot -= np.einsum("cin,din->cdn", arm_p * beta, arm_p)
    K[3:, 3:] += rot + diag * _EYE
    if not legs.stewart:
        # Motors: s Jd^T G Jd = -(s / rho) (W A_i^T + A_i W^T), W = (w, r x w).
        w = legs.inplane
        W = np.concatenate([w, cross(legs.arm[:, :3], w)]) * (tension[:3] / legs.rho)
        X = np.einsum("ain,bin->abn", W, legs.rows[:, :3])
        K -= X
        K -= X.transpose(1, 0, 2)
    return K


def spd_solve(K: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x (6, n) with K x = b for symmetric positive definite K (6, 6, n) and b (6, n), and
    det K (n,).  NaN where K is not positive definite (a singular pose)."""
    n = b.shape[1]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if n < SMALL_BATCH:
            M = K.transpose(2, 0, 1)
            return solve_batch(M, b.T).T, np.linalg.det(np.where(np.isfinite(M), M, np.nan))
        L = np.zeros_like(K)
        for j in range(6):
            L[j, j] = np.sqrt(K[j, j] - (L[j, :j] ** 2).sum(axis=0))
            for i in range(j + 1, 6):
                L[i, j] = (K[i, j] - (L[i, :j] * L[j, :j]).sum(axis=0)) / L[j, j]
        y = np.empty_like(b)
        for i in range(6):
            y[i] = (b[i] - (L[i, :i] * y[:i]).sum(axis=0)) / L[i, i]
        x = np.empty_like(b)
        for i in range(5, -1, -1):
            x[i] = (y[i] - (L[i + 1 :, i] * x[i + 1 :]).sum(axis=0)) / L[i, i]
        pivots = L[np.arange(6), np.arange(6)]
        return x, (pivots * pivots).prod(axis=0)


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


def inverse3(M: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """(M + floor I)^-1 (3, 3, n) by the adjugate, for M (3, 3, n) and floors (n,).

    A floor at the rounding level of M makes the inverse of a singular M finite, and acts
    like a pseudo-inverse on its null space.
    """
    a = M + floor * np.eye(3)[:, :, None]
    if a.shape[2] < SMALL_BATCH:
        return np.linalg.inv(a.transpose(2, 0, 1)).transpose(1, 2, 0)
    adj = np.empty_like(a)
    for i in range(3):
        for j in range(3):
            r, s = [k for k in range(3) if k != j], [k for k in range(3) if k != i]
            adj[i, j] = (-1) ** (i + j) * (
                a[r[0], s[0]] * a[r[1], s[1]] - a[r[0], s[1]] * a[r[1], s[0]]
            )
    det = a[0, 0] * adj[0, 0] + a[0, 1] * adj[1, 0] + a[0, 2] * adj[2, 0]
    return adj / det


def symmetric_eigenvalues3(M: np.ndarray) -> np.ndarray:
    """Eigenvalues (3, n), ascending, of symmetric matrices M (3, 3, n) (trigonometric form)."""
    if M.shape[2] < SMALL_BATCH:
        bad = ~np.all(np.isfinite(M), axis=(0, 1))
        values = np.linalg.eigvalsh(np.where(bad, 0.0, M).transpose(2, 0, 1)).T
        return np.where(bad, np.nan, values)
    off = M[0, 1] ** 2 + M[0, 2] ** 2 + M[1, 2] ** 2
    q = (M[0, 0] + M[1, 1] + M[2, 2]) / 3.0
    p = np.sqrt(((M[0, 0] - q) ** 2 + (M[1, 1] - q) ** 2 + (M[2, 2] - q) ** 2 + 2.0 * off) / 6.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        B = (M - q * np.eye(3)[:, :, None]) / np.where(p > 0, p, 1.0)
    det = (
        B[0, 0] * (B[1, 1] * B[2, 2] - B[1, 2] * B[2, 1])
        - B[0, 1] * (B[1, 0] * B[2, 2] - B[1, 2] * B[2, 0])
        + B[0, 2] * (B[1, 0] * B[2, 1] - B[1, 1] * B[2, 0])
    )
    phi = np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0
    high = q + 2.0 * p * np.cos(phi)
    low = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    return np.stack([low, 3.0 * q - high - low, high])
