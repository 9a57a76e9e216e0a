"""6 x 6 algebra one matrix at a time, compiled: the building blocks of the per-pair
kernels of :mod:`.jacobians`.

The routines work on small scratch arrays the caller owns (a kernel allocates them once
and reuses them pair after pair), so nothing is allocated per matrix.  A 6 x 6 matrix is
a flat array of 36 entries, row by row: with constant strides the unrolled loops address
every entry directly.  They are written
out entry by entry in a fixed order with IEEE arithmetic (no fastmath): the conditioning
certificates rely on the rounding being that of plain float64 operations.  A division by
zero gives inf and a square root of a negative number NaN, as in numpy (the ``numpy``
error model), so a failed factorisation shows in its pivots instead of raising.

:func:`exact_conditioning` is the exception: an eigenproblem per matrix, by LAPACK, for
the few pairs the certificates leave open.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.extending import intrinsic

#: Options of every compiled routine: machine code cached on disk next to the module (one
#: compilation per machine, not per process), numpy's handling of 1 / 0 and sqrt(-1).
JIT = dict(cache=True, error_model="numpy")
#: The same for the routines a kernel calls per pair, inlined into it: a call that passes
#: arrays costs reference counting (atomic operations) on each, more than the routine.
INLINE = dict(JIT, inline="always")


@intrinsic
def select(typingctx, condition, a, b):
    """``a if condition else b`` as one LLVM select: no branch, so that a loop of them
    vectorises and compiles quickly (``if`` makes two blocks per choice)."""
    if a != b:
        return None

    def codegen(context, builder, signature, args):
        return builder.select(args[0], args[1], args[2])

    return a(condition, a, b), codegen


@njit(**INLINE)
def gram(H: np.ndarray, Q: np.ndarray) -> None:
    """Q = H H^T (both triangles) of H, into Q."""
    for i in range(6):
        for j in range(i + 1):
            s = H[6 * i] * H[6 * j]
            for c in range(1, 6):
                s += H[6 * i + c] * H[6 * j + c]
            Q[6 * i + j] = s
            Q[6 * j + i] = s


@njit(**INLINE)
def trace(Q: np.ndarray) -> float:
    """Trace of Q: an upper bound of the largest eigenvalue of a positive
    semi-definite matrix."""
    s = Q[0]
    for i in range(1, 6):
        s += Q[6 * i + i]
    return s


@njit(**INLINE)
def largest_bound(Q: np.ndarray) -> float:
    """A tighter upper bound of lambda_max of symmetric Q: the smaller of
    Gershgorin's and the Frobenius norm."""
    gershgorin, frobenius = 0.0, 0.0
    for i in range(6):
        row = 0.0
        for j in range(6):
            a = abs(Q[6 * i + j])
            row += a
            frobenius += a * a
        gershgorin = max(gershgorin, row)
    return min(gershgorin, math.sqrt(frobenius))


@njit(**INLINE)
def cholesky(Q: np.ndarray, shift: float, F: np.ndarray, inv: np.ndarray) -> bool:
    """Cholesky factor of A = Q - shift I for symmetric Q, into the lower triangle of F
    and 1 / diag(F) into inv (6,).

    Returns False where A is not positive definite (or not finite); F is then not
    meaningful.  A pivot that is not positive makes its inverse infinite or NaN and every
    later one with it, as the solves that use F show.
    """
    ok = True
    for j in range(6):
        for i in range(j, 6):
            s = Q[6 * i + j]
            if j:
                dot = F[6 * i] * F[6 * j]
                for c in range(1, j):
                    dot += F[6 * i + c] * F[6 * j + c]
                s = s - dot
            if i == j:
                s = np.sqrt(s - shift)
                F[6 * j + j] = s
                inv[j] = 1.0 / s
                ok = ok and 0.0 < inv[j] < np.inf
            else:
                F[6 * i + j] = s * inv[j]
    return ok


@njit(**INLINE)
def lu_transposed(H: np.ndarray, A: np.ndarray, perm: np.ndarray) -> None:
    """LU factorisation with partial pivoting of H^T, into A (L below
    the diagonal, unit diagonal implied; U on and above it) and the row order perm (6,).
    A zero pivot makes the solves infinite or NaN."""
    for i in range(6):
        perm[i] = i
        for j in range(6):
            A[6 * i + j] = H[6 * j + i]
    for j in range(6):
        p, top = j, abs(A[6 * j + j])
        for i in range(j + 1, 6):
            if abs(A[6 * i + j]) > top:
                p, top = i, abs(A[6 * i + j])
        if p != j:
            perm[j], perm[p] = perm[p], perm[j]
            for c in range(6):
                A[6 * j + c], A[6 * p + c] = A[6 * p + c], A[6 * j + c]
        inv = 1.0 / A[6 * j + j]
        for i in range(j + 1, 6):
            f = A[6 * i + j] * inv
            A[6 * i + j] = f
            for c in range(j + 1, 6):
                A[6 * i + c] -= f * A[6 * j + c]


@njit(**INLINE)
def lu_solve(A: np.ndarray, perm: np.ndarray, y: np.ndarray, x: np.ndarray) -> None:
    """H^-T y for the factor (A, perm) of :func:`lu_transposed` and y (6,), into x (6,)."""
    for i in range(6):
        s = y[perm[i]]
        for c in range(i):
            s -= A[6 * i + c] * x[c]
        x[i] = s
    for i in range(5, -1, -1):
        s = x[i]
        for c in range(i + 1, 6):
            s -= A[6 * i + c] * x[c]
        x[i] = s / A[6 * i + i]


@njit(**INLINE)
def largest_eigenvalue3(c00, c11, c22, c01, c02, c12) -> float:
    """Largest eigenvalue of the symmetric 3 x 3 matrix of entries c_ij in closed form
    (the trigonometric solution of the characteristic cubic)."""
    q = (c00 + c11 + c22) / 3.0
    off = c01 * c01 + c02 * c02 + c12 * c12
    p2 = (c00 - q) ** 2 + (c11 - q) ** 2 + (c22 - q) ** 2 + 2.0 * off
    p = math.sqrt(p2 / 6.0)
    if not p > 0:
        return q
    b00, b11, b22 = (c00 - q) / p, (c11 - q) / p, (c22 - q) / p
    b01, b02, b12 = c01 / p, c02 / p, c12 / p
    det = (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    phi = math.acos(min(max(det / 2.0, -1.0), 1.0)) / 3.0
    return q + 2.0 * p * math.cos(phi)


def exact_conditioning(Q: np.ndarray) -> np.ndarray:
    """sqrt(lambda_min / lambda_max) of symmetric Q (K, 6, 6) by LAPACK; 0 where not
    finite."""
    finite = np.all(np.isfinite(Q), axis=(1, 2))
    lam = np.linalg.eigvalsh(np.where(finite[:, None, None], Q, 0.0))
    out = np.sqrt(np.clip(lam[:, 0], 0.0, None) / np.where(lam[:, -1] > 0, lam[:, -1], np.inf))
    return np.where(finite, out, 0.0)
