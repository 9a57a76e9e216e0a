"""The batch kernels' closed forms against LAPACK, and large batches against single poses."""

import numpy as np
import pytest
from support import DEFAULT, first_kind_pose, perturbed, random_poses

from hybridpm import singularity
from hybridpm.analysis.compliance import compliance, weakest_stiffness
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.stiffness import stiffness_matrix
from hybridpm.analysis.stiffness_kernel import (
    SMALL_BATCH,
    ElasticLegs,
    gram,
    inverse3,
    spd_solve,
    symmetric_eigenvalues3,
)
from hybridpm.model.pose import rotation_matrix
from hybridpm.model.units import si_design, si_linear

N = 3 * SMALL_BATCH  # above the switch to the closed forms


def _spd(rng, n, size, spread=6.0):
    """Symmetric positive definite matrices (size, size, n) with eigenvalues over 10^spread."""
    Q = np.linalg.qr(rng.normal(size=(n, size, size)))[0]
    lam = 10.0 ** rng.uniform(0, spread, (n, size))
    return np.einsum("nij,nj,nkj->ikn", Q, lam, Q)


def test_vectorised_cholesky_solves_like_lapack():
    rng = np.random.default_rng(1)
    K = _spd(rng, N, 6)
    b = rng.normal(size=(6, N))
    expected = np.linalg.solve(K.transpose(2, 0, 1), b.T[..., None])[..., 0].T
    det = np.linalg.det(K.transpose(2, 0, 1))
    for n in (N, 5):  # the Cholesky, then LAPACK
        x, d = spd_solve(K[..., :n], b[:, :n])
        np.testing.assert_allclose(x, expected[:, :n], rtol=1e-8)
        np.testing.assert_allclose(d, det[:n], rtol=1e-8)
    # Not positive definite: NaN, not a wrong answer.
    K[:, :, 7] = -np.eye(6)
    assert np.isnan(spd_solve(K, b)[0][:, 7]).all()


def test_closed_form_3x3_inverse_and_eigenvalues_match_lapack():
    rng = np.random.default_rng(2)
    for n in (N, 5):
        M = rng.normal(size=(3, 3, n))
        inv = inverse3(M, np.zeros(n))
        np.testing.assert_allclose(
            inv, np.linalg.inv(M.transpose(2, 0, 1)).transpose(1, 2, 0), rtol=1e-9, atol=1e-12
        )
        S = _spd(rng, n, 3)
        S[:, :, 0] = np.diag([2.0, 2.0, 5.0])  # a repeated eigenvalue
        S[:, :, 1] = 3.0 * np.eye(3)  # all equal
        eig = symmetric_eigenvalues3(S)
        np.testing.assert_allclose(
            eig, np.linalg.eigvalsh(S.transpose(2, 0, 1)).T, rtol=1e-9, atol=1e-9 * S.max()
        )
    # A floor at the rounding level leaves regular matrices alone and inverts singular ones.
    singular = np.zeros((3, 3, N))
    singular[0, 0] = singular[1, 1] = 1.0
    inv = inverse3(singular, np.full(N, 1e-15))
    assert np.isfinite(inv).all() and inv[0, 0, 0] == pytest.approx(1.0)


@pytest.mark.parametrize("design", [DEFAULT, perturbed(DEFAULT, 4)])
def test_a_large_batch_equals_its_poses_one_by_one(design):
    poses = random_poses(design, N, seed=3)
    actuators = ActuatorStiffness(motor=[3e8, 4e8, 5e8], piston=[1e8, 2e8, 1.5e8])
    load = PlatformLoad.force([300.0, -200.0, -2500.0], [0.2, 0.1, 0.3])
    for each in (None, load):
        batch = stiffness_matrix(design, poses, actuators, each)
        t, r = weakest_stiffness(design, poses, actuators, each)
        for i in (0, N // 2, N - 1):
            one = stiffness_matrix(design, poses[i], actuators, each)
            np.testing.assert_allclose(batch[i], one, rtol=1e-9, atol=1e-9 * np.abs(one).max())
            c = compliance(design, poses[i], actuators, each)
            assert t[i] == pytest.approx(float(c.min_translational), rel=1e-8)
            assert r[i] == pytest.approx(float(c.min_rotational), rel=1e-8)


def test_singular_poses_are_classified_as_the_kinematics_does():
    # The determinant from the Cholesky of A^T k A gives singularity()'s verdicts.
    second_kind = [0.0, 400.0, 500.0, np.radians(-30.0), 0.0, 0.0]
    combined = [0.0, 300.0, 0.0, 0.0, 0.0, 0.0]
    poses = np.concatenate(
        [random_poses(DEFAULT, N - 3, seed=5), [first_kind_pose(), second_kind, combined]]
    )
    ps = si_linear(poses, 1e-3)
    k = ActuatorStiffness(motor=4e8, piston=1e8).values(np.ones((6, N)).T).T
    for n in (N, 2):  # both paths of the solve: all poses, then the last two
        rows = slice(N - n, None)
        legs = ElasticLegs(si_design(DEFAULT, 1e-3), ps[rows, :3], rotation_matrix(ps[rows]))
        det = spd_solve(gram(legs.rows, k[:, rows]), np.ones((6, n)))[1]
        classes = singularity(DEFAULT, poses[rows])
        first = np.isin(classes, ["first kind", "combined"])
        second = np.isin(classes, ["second kind", "combined"])
        assert first[-1] and second[-1] and second[-2] and (n == 2 or first[-3])
        np.testing.assert_array_equal(legs.first_kind(k[:, rows], det, 1.5), first)
        np.testing.assert_array_equal(legs.second_kind(1.5), second)
