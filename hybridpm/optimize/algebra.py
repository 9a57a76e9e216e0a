"""Structure-of-arrays algebra of many 6 x 6 matrices at once.

A LAPACK call per 6 x 6 matrix costs microseconds, more than the whole evaluation of a
(design, pose) pair may, so the batch evaluation keeps M matrices as one (6, 6, M) array
(entry (i, j) of every matrix is the row A[i, j]; symmetric matrices and triangular factors
use the lower triangle i >= j) and writes the factorisations out entry by entry.  The sums
of products are single ``einsum`` calls and every loop writes into its outputs in place:
a temporary per operation would cost about as much as the operation.
"""

from __future__ import annotations

import numpy as np

_LOWER = [(i, j) for i in range(6) for j in range(i + 1)]


def _dot(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Sum over the first axis of a * b, for (k, M) arrays, into ``out`` (M,)."""
    return np.einsum("km,km->m", a, b, out=out)


def gram(H: np.ndarray) -> np.ndarray:
    """Q = H H^T (lower triangle) of matrices H (6, 6, M)."""
    Q = np.empty_like(H)
    for i, j in _LOWER:
        _dot(H[i], H[j], Q[i, j])
    return Q


def trace(Q: np.ndarray) -> np.ndarray:
    """Trace (M,) of matrices (6, 6, M): an upper bound of the largest eigenvalue of a
    positive semi-definite matrix."""
    return np.einsum("iim->m", Q)


def largest_bound(Q: np.ndarray) -> np.ndarray:
    """A tighter upper bound of lambda_max of symmetric Q (lower triangle; (6, 6, M)):
    the smaller of Gershgorin's and the Frobenius norm, (M,)."""
    full = np.abs(symmetric(Q))
    gershgorin = np.max(np.sum(full, axis=1), axis=0)
    frobenius = np.sqrt(np.einsum("ijm,ijm->m", full, full))
    return np.minimum(gershgorin, frobenius)


def symmetric(Q: np.ndarray) -> np.ndarray:
    """The full matrices (6, 6, M) of lower triangles Q."""
    full = Q.copy()
    for i, j in _LOWER:
        if i != j:
            full[j, i] = Q[i, j]
    return full


def cholesky(Q: np.ndarray, shift: np.ndarray | None = None):
    """Cholesky factor of A = Q - shift I for symmetric Q (lower triangle; (6, 6, M)).

    Returns (L (6, 6, M), lower triangle, 1 / diag(L) (6, M), ok (M,)): ok is False where
    A is not positive definite (or not finite); L is then not meaningful there.  A pivot
    that is not positive makes its inverse infinite or NaN and every later one with it, so
    one test at the end finds them.
    """
    L = np.empty_like(Q)
    inv = np.empty(Q.shape[1:])
    with np.errstate(invalid="ignore", divide="ignore"):
        _factor(Q, shift, L, inv)
    ok = np.all((inv > 0.0) & (inv < np.inf), axis=0)
    return L, inv, ok


def _factor(Q: np.ndarray, shift, L: np.ndarray, inv: np.ndarray) -> None:
    for j in range(6):
        for i in range(j, 6):
            t = L[i, j]
            if j:
                _dot(L[i, :j], L[j, :j], t)
                np.subtract(Q[i, j], t, out=t)
            else:
                t[:] = Q[i, j]
            if i == j:
                if shift is not None:
                    t -= shift
                np.sqrt(t, out=t)
                np.divide(1.0, t, out=inv[j])
            else:
                t *= inv[j]


def cho_solve(factor, x: np.ndarray) -> np.ndarray:
    """A^-1 x for the factor of :func:`cholesky` and vectors x (6, M) (a new array)."""
    L, inv, _ = factor
    w = np.empty(x.shape)
    for i in range(6):
        if i:
            _dot(L[i, :i], w[:i], w[i])
            np.subtract(x[i], w[i], out=w[i])
        else:
            w[0] = x[0]
        w[i] *= inv[i]
    w[5] *= inv[5]
    tmp = np.empty(x.shape[1:])
    for i in reversed(range(5)):
        _dot(L[i + 1 :, i], w[i + 1 :], tmp)
        w[i] -= tmp
        w[i] *= inv[i]
    return w


def exact_conditioning(Q: np.ndarray) -> np.ndarray:
    """sqrt(lambda_min / lambda_max) of symmetric Q (lower triangle; (6, 6, K)) by LAPACK;
    0 where not finite."""
    full = np.moveaxis(symmetric(Q), -1, 0)
    finite = np.all(np.isfinite(full), axis=(1, 2))
    lam = np.linalg.eigvalsh(np.where(finite[:, None, None], full, 0.0))
    out = np.sqrt(np.clip(lam[:, 0], 0.0, None) / np.where(lam[:, -1] > 0, lam[:, -1], np.inf))
    return np.where(finite, out, 0.0)


def largest_eigenvalue3(c: dict) -> np.ndarray:
    """Largest eigenvalue of symmetric 3 x 3 matrices with entries c[(i, j)], i <= j, in
    closed form (the trigonometric solution of the characteristic cubic)."""
    q = (c[0, 0] + c[1, 1] + c[2, 2]) / 3.0
    off = c[0, 1] ** 2 + c[0, 2] ** 2 + c[1, 2] ** 2
    p2 = (c[0, 0] - q) ** 2 + (c[1, 1] - q) ** 2 + (c[2, 2] - q) ** 2 + 2.0 * off
    p = np.sqrt(p2 / 6.0)
    safe = np.where(p > 0, p, 1.0)
    b00, b11, b22 = ((c[k, k] - q) / safe for k in range(3))
    b01, b02, b12 = c[0, 1] / safe, c[0, 2] / safe, c[1, 2] / safe
    det = (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    phi = np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0
    return np.where(p > 0, q + 2.0 * p * np.cos(phi), q)
