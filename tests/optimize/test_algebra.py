"""The structure-of-arrays 6 x 6 algebra against numpy's LAPACK, matrix by matrix."""

from __future__ import annotations

import numpy as np

from hybridpm.optimize.algebra import (
    cho_solve,
    cholesky,
    exact_conditioning,
    gram,
    largest_bound,
    largest_eigenvalue3,
    symmetric,
    trace,
)


def _stack(M: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    H = rng.standard_normal((6, 6, M))
    H[:, :, 0] = np.eye(6)  # the best conditioned matrix
    H[5, :, 1] = H[4, :, 1] * (1 + 1e-12)  # nearly singular
    return H


def test_gram_factor_and_solve_equal_lapack():
    H = _stack(50, 1)
    Q = gram(H)
    full = np.moveaxis(H, -1, 0) @ np.moveaxis(H, -1, 0).transpose(0, 2, 1)
    np.testing.assert_allclose(np.moveaxis(symmetric(Q), -1, 0), full, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(trace(Q), np.trace(full, axis1=1, axis2=2), rtol=1e-14)
    L, inv, ok = factor = cholesky(Q)
    assert ok.all()
    reference = np.linalg.cholesky(full[2:])
    np.testing.assert_allclose(np.tril(np.moveaxis(L, -1, 0))[2:], reference, rtol=1e-9, atol=1e-12)
    x = np.random.default_rng(2).standard_normal((6, 50))
    z = cho_solve(factor, x)
    expected = np.linalg.solve(full[2:], x.T[2:, :, None])[..., 0].T
    np.testing.assert_allclose(z[:, 2:], expected, rtol=1e-8, atol=1e-10)


def test_shifted_factor_tells_positive_definite_apart():
    H = _stack(200, 3)[..., 2:]  # condition numbers below 1e5: lambda_min to 1e-11
    Q = gram(H)
    lam = np.linalg.eigvalsh(np.moveaxis(symmetric(Q), -1, 0))
    below = np.arange(lam.shape[0]) % 2 == 1
    shift = lam[:, 0] * np.where(below, 0.999, 1.001)
    with np.errstate(invalid="ignore"):
        ok = cholesky(Q, shift)[2]
    np.testing.assert_array_equal(ok, below)


def test_bounds_and_condition_numbers():
    H = _stack(100, 5)
    Q = gram(H)
    lam = np.linalg.eigvalsh(np.moveaxis(symmetric(Q), -1, 0))
    assert np.all(largest_bound(Q) >= lam[:, -1] * (1 - 1e-12))
    assert np.all(largest_bound(Q) <= trace(Q) * (1 + 1e-12))
    sv = np.linalg.svd(np.moveaxis(H, -1, 0), compute_uv=False)
    np.testing.assert_allclose(exact_conditioning(Q), sv[:, -1] / sv[:, 0], rtol=1e-6, atol=1e-9)
    Q[0, 0, 7] = np.nan
    assert exact_conditioning(Q)[7] == 0.0
    with np.errstate(invalid="ignore"):
        assert not cholesky(Q)[2][7]


def test_closed_form_largest_eigenvalue():
    rng = np.random.default_rng(6)
    A = rng.standard_normal((300, 3, 3))
    S = A @ A.transpose(0, 2, 1)
    S[0] = np.diag([2.0, 2.0, 2.0])  # p = 0
    c = {(i, j): S[:, i, j] for i in range(3) for j in range(i, 3)}
    np.testing.assert_allclose(largest_eigenvalue3(c), np.linalg.eigvalsh(S)[:, -1], rtol=1e-10)
