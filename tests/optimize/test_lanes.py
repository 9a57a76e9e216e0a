"""The generated lane solve (:mod:`hybridpm.optimize.lanes`) against LAPACK and, bit for
bit, against the one-matrix LU route of :mod:`hybridpm.optimize.algebra`."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hybridpm.optimize import lanes, unroll
from hybridpm.optimize.algebra import lu_solve, lu_transposed


def _one_by_one(H: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """H^-T y matrix by matrix through lu_transposed and lu_solve."""
    A, perm, X = np.empty(36), np.empty(6, dtype=np.int64), np.empty((len(H), 6))
    for h, y, x in zip(H, Y, X, strict=True):
        lu_transposed(np.ascontiguousarray(h), A, perm)
        lu_solve(A, perm, np.ascontiguousarray(y), x)
    return X


def _hard(count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random matrices (count, 36) with the cases the pivoting must get right."""
    rng = np.random.default_rng(seed)
    H = rng.standard_normal((count, 6, 6))
    H[1, 5] = H[1, 4] * (1 + 1e-12)  # nearly singular
    H[2, 0, 0] = 0.0  # a zero first pivot: only the row exchange solves it
    H[3, :, 2] = 0.0  # singular: a zero column of H^T's factor
    H[4, 3, 3] = np.nan
    H[5] = np.round(H[5])  # ties between pivot candidates
    H[6] = np.eye(6)[::-1]  # every pivot found by an exchange
    return H.reshape(count, 36), rng.standard_normal((count, 6))


def test_module_is_generated_from_unroll():
    assert unroll.TARGET.read_text() == unroll.module_source()
    assert lanes.LANES == unroll.LANES


def test_lane_solve_equals_lapack():
    H, Y = _hard(200, 1)
    X = lanes.solve_rows(H, Y)
    regular = np.arange(len(H)) >= 7
    regular[[0, 2, 5, 6]] = True
    M = H.reshape(-1, 6, 6)[regular]
    expected = np.linalg.solve(M.transpose(0, 2, 1), Y[regular][:, :, None])[:, :, 0]
    np.testing.assert_allclose(X[regular], expected, rtol=1e-9, atol=1e-12)


def test_lane_solve_is_the_one_matrix_route_bit_for_bit():
    # Counts below, at and past a multiple of the lanes: the padding lanes change nothing.
    for count in (3, lanes.LANES, 2 * lanes.LANES + 5):
        H, Y = _hard(max(count, 7), count)
        H, Y = H[:count], Y[:count]
        with np.errstate(all="ignore"):
            np.testing.assert_array_equal(lanes.solve_rows(H, Y), _one_by_one(H, Y))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_small_integer_matrices_same_pivots(seed):
    # Entries in {-2, ..., 2}: ties between pivot candidates and singular matrices are
    # common; the first largest candidate must win as in lu_transposed.
    rng = np.random.default_rng(seed)
    H = rng.integers(-2, 3, (100, 36)).astype(float)
    Y = rng.integers(-9, 10, (100, 6)).astype(float)
    with np.errstate(all="ignore"):
        np.testing.assert_array_equal(lanes.solve_rows(H, Y), _one_by_one(H, Y))
