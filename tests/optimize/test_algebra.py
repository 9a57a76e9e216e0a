"""The compiled 6 x 6 algebra against numpy's LAPACK, matrix by matrix."""

from __future__ import annotations

import numpy as np

from hybridpm.optimize.algebra import (
    cholesky,
    exact_conditioning,
    gram,
    largest_bound,
    largest_eigenvalue3,
    lu_solve,
    lu_transposed,
    trace,
)


def _stack(M: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    H = rng.standard_normal((M, 6, 6))
    H[0] = np.eye(6)  # the best conditioned matrix
    H[1, 5] = H[1, 4] * (1 + 1e-12)  # nearly singular
    return H


def _grams(H: np.ndarray) -> np.ndarray:
    Q = np.empty((len(H), 36))
    for h, q in zip(H, Q, strict=True):
        gram(h.reshape(-1), q)
    return Q.reshape(-1, 6, 6)


def _factor(Q: np.ndarray, shift: float = 0.0):
    F, inv = np.empty(36), np.empty(6)
    return cholesky(Q.reshape(-1), shift, F, inv), F.reshape(6, 6), inv


def test_gram_and_factors_equal_lapack():
    H = _stack(50, 1)
    Q = _grams(H)
    np.testing.assert_allclose(Q, H @ H.transpose(0, 2, 1), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(
        [trace(q.reshape(-1)) for q in Q], np.trace(Q, axis1=1, axis2=2), rtol=1e-14
    )
    for m in range(2, 50):
        ok, F, inv = _factor(Q[m])
        assert ok
        np.testing.assert_allclose(np.tril(F), np.linalg.cholesky(Q[m]), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(inv, 1.0 / np.diag(F), rtol=1e-15)


def test_transposed_lu_solves_equal_lapack():
    H = _stack(50, 7)
    y = np.random.default_rng(8).standard_normal((50, 6))
    A, perm, x = np.empty(36), np.empty(6, dtype=np.int64), np.empty(6)
    H[2, 0, 0] = 0.0  # a zero first pivot: only the row exchange solves it
    for m in range(50):
        if m != 1:  # the nearly singular one
            lu_transposed(H[m].reshape(-1), A, perm)
            lu_solve(A, perm, y[m], x)
            np.testing.assert_allclose(x, np.linalg.solve(H[m].T, y[m]), rtol=1e-9, atol=1e-12)


def test_shifted_factor_tells_positive_definite_apart():
    Q = _grams(_stack(200, 3)[2:])  # condition numbers below 1e5: lambda_min to 1e-11
    lam = np.linalg.eigvalsh(Q)
    below = np.arange(len(Q)) % 2 == 1
    shift = lam[:, 0] * np.where(below, 0.999, 1.001)
    ok = [_factor(q, s)[0] for q, s in zip(Q, shift, strict=True)]
    np.testing.assert_array_equal(ok, below)


def test_bounds_and_condition_numbers():
    H = _stack(100, 5)
    Q = _grams(H)
    lam = np.linalg.eigvalsh(Q)
    bound = np.array([largest_bound(q.reshape(-1)) for q in Q])
    assert np.all(bound >= lam[:, -1] * (1 - 1e-12))
    assert np.all(bound <= np.trace(Q, axis1=1, axis2=2) * (1 + 1e-12))
    sv = np.linalg.svd(H, compute_uv=False)
    # k from Q = H H^T keeps about half the digits: sqrt(1e-16) absolute at best.
    np.testing.assert_allclose(exact_conditioning(Q), sv[:, -1] / sv[:, 0], rtol=1e-6, atol=3e-8)
    Q[7, 0, 0] = np.nan
    assert exact_conditioning(Q)[7] == 0.0
    assert not _factor(Q[7])[0]


def test_closed_form_largest_eigenvalue():
    rng = np.random.default_rng(6)
    A = rng.standard_normal((300, 3, 3))
    S = A @ A.transpose(0, 2, 1)
    S[0] = np.diag([2.0, 2.0, 2.0])  # p = 0
    got = [largest_eigenvalue3(s[0, 0], s[1, 1], s[2, 2], s[0, 1], s[0, 2], s[1, 2]) for s in S]
    np.testing.assert_allclose(got, np.linalg.eigvalsh(S)[:, -1], rtol=1e-10)
