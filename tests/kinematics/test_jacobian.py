"""Jacobians against finite differences, velocity round trips and singularity classes."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import DEFAULT, IMIDAS, perturbed, random_poses, reachable_poses, zero_length_cases

from hybridpm import (
    conditioning,
    constraint_jacobians,
    forward_jacobian,
    forward_kinematics,
    forward_velocity,
    inverse_jacobian,
    inverse_kinematics,
    inverse_velocity,
    singularity,
)
from hybridpm.kinematics.inverse import leg_vectors
from hybridpm.kinematics.jacobian import (
    DIRECT_SVD,
    SINGULARITY_CLASSES,
    SINGULARITY_TOL,
    LegState,
    constraint_residuals,
    homogeneous_jacobian,
    motor_normals,
    pose_rate_from_twist,
    singularity_codes,
    surely_regular,
    twist_from_pose_rate,
)
from hybridpm.model.legs import ACTUATOR_LEGS
from hybridpm.model.pose import euler_rate_matrix, platform_anchors


def _residual(design, pose, act):
    state = LegState(design, np.atleast_2d(pose))
    act = np.atleast_2d(act)
    return constraint_residuals(design, state, motor_normals(design, act[:, :3]), act[:, 3:])[0]


def _central(fun, x, h):
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h[i]
        cols.append((fun(x + e) - fun(x - e)) / (2 * h[i]))
    return np.stack(cols, axis=-1)


STEPS = np.array([1e-3, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6])


@settings(max_examples=60, deadline=None)
@given(reachable_poses())
def test_jx_and_jq_match_central_differences_of_the_constraints(pose):
    act = inverse_kinematics(DEFAULT, pose)
    jx, jq = constraint_jacobians(DEFAULT, pose)
    # d f / d pose = J_x blockdiag(I, E): columns for the Euler angles go through E.
    numeric = _central(lambda p: _residual(DEFAULT, p, act), pose, STEPS)
    analytic = jx.copy()
    analytic[:, 3:] = jx[:, 3:] @ euler_rate_matrix(pose)
    np.testing.assert_allclose(numeric, analytic, atol=1e-6)
    # J_q = -d f / d q, diagonal.
    numeric_q = _central(
        lambda q: _residual(DEFAULT, pose, q), act, np.array([1e-7] * 3 + [1e-3] * 3)
    )
    np.testing.assert_allclose(-numeric_q, np.diag(jq), atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(reachable_poses())
def test_inverse_jacobian_is_the_derivative_of_the_closed_form_ik(pose):
    rate = np.array([0.3, -0.2, 0.5, 0.7, -0.4, 0.9])
    h = 1e-4
    numeric = (
        inverse_kinematics(DEFAULT, pose + h * rate) - inverse_kinematics(DEFAULT, pose - h * rate)
    ) / (2 * h)
    twist = twist_from_pose_rate(pose, rate)
    # Central differences err by O(h^2) relative to the largest rate.
    tol = 1e-8 * np.abs(numeric).max()
    np.testing.assert_allclose(inverse_velocity(DEFAULT, pose, twist), numeric, rtol=1e-6, atol=tol)
    np.testing.assert_allclose(pose_rate_from_twist(pose, twist), rate, atol=1e-12)


def test_forward_jacobian_is_the_derivative_of_the_newton_fk():
    for design in (DEFAULT, IMIDAS):
        for pose in random_poses(design, 5, seed=11):
            q = inverse_kinematics(design, pose)
            qdot = np.array([0.01, -0.02, 0.015, 3.0, -2.0, 1.0])
            h = 1e-3
            plus = forward_kinematics(design, q + h * qdot, pose).pose
            minus = forward_kinematics(design, q - h * qdot, pose).pose
            numeric_rate = (plus - minus) / (2 * h)
            twist = forward_velocity(design, pose, qdot)
            np.testing.assert_allclose(
                pose_rate_from_twist(pose, twist), numeric_rate, rtol=1e-5, atol=1e-8
            )
            np.testing.assert_allclose(
                forward_jacobian(design, pose) @ qdot, twist, rtol=1e-12, atol=1e-12
            )


def test_velocity_round_trips_in_batches():
    poses = random_poses(DEFAULT, 300, seed=3)
    rng = np.random.default_rng(4)
    twists = rng.normal(size=(300, 6))
    back = forward_velocity(DEFAULT, poses, inverse_velocity(DEFAULT, poses, twists))
    np.testing.assert_allclose(back, twists, rtol=1e-9, atol=1e-9)
    prod = forward_jacobian(DEFAULT, poses) @ inverse_jacobian(DEFAULT, poses)
    np.testing.assert_allclose(prod, np.broadcast_to(np.eye(6), prod.shape), atol=1e-9)


def _numeric_jx_sigma(design, pose):
    """Smallest relative singular value of the finite-difference J_x (rotations scaled)."""
    act = inverse_kinematics(design, pose)
    jac = _central(lambda p: _residual(design, p, act), pose, STEPS)
    jac[:, 3:] = jac[:, 3:] @ np.linalg.inv(euler_rate_matrix(pose)) / design.characteristic_length
    sv = np.linalg.svd(jac, compute_uv=False)
    return sv[-1] / sv[0]


def test_second_kind_motor_leg_along_its_radial_axis():
    # Roll by -30 degrees at z = 500 brings anchor 1 to (0, 866 + y, 0): on the y axis.
    pose = np.array([0.0, 400.0, 500.0, np.radians(-30.0), 0.0, 0.0])
    a1 = platform_anchors(DEFAULT.platform_points, pose)[0]
    assert abs(a1[0]) < 1e-12 and abs(a1[2]) < 1e-9
    assert _numeric_jx_sigma(DEFAULT, pose) > 1e-3
    assert singularity(DEFAULT, pose) == "second kind"
    assert conditioning(DEFAULT, pose)[0] < 1e-9


def test_first_kind_found_on_a_yaw_sweep():
    # det J_x changes sign along a pure yaw rotation: bisect to the root.
    def det(yaw):
        return np.linalg.det(constraint_jacobians(DEFAULT, [0, 0, 2000, 0, 0, yaw])[0])

    yaws = np.linspace(0, np.pi, 181)
    dets = np.array([det(y) for y in yaws])
    k = np.flatnonzero(np.sign(dets[:-1]) != np.sign(dets[1:]))[0]
    lo, hi = yaws[k], yaws[k + 1]
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if np.sign(det(mid)) == np.sign(det(lo)) else (lo, mid)
    pose = np.array([0, 0, 2000, 0, 0, (lo + hi) / 2])
    assert _numeric_jx_sigma(DEFAULT, pose) < 1e-6
    assert singularity(DEFAULT, pose) == "first kind"
    # Away from it, no singularity.
    assert singularity(DEFAULT, [0, 0, 2000, 0, 0, 0.1]) == "none"


def test_combined_flat_platform():
    # Platform flat in the base plane, shifted along y: parallel pistons and leg 1 on its axis.
    pose = np.array([0.0, 300.0, 0.0, 0.0, 0.0, 0.0])
    assert _numeric_jx_sigma(DEFAULT, pose) < 1e-9
    assert singularity(DEFAULT, pose) == "combined"


def test_batched_classes_and_conditioning():
    poses = np.array([[0, 0, 2000, 0, 0, 0], [0.0, 300.0, 0.0, 0.0, 0.0, 0.0]])
    assert list(singularity(DEFAULT, poses)) == ["none", "combined"]
    inv_cond, smin = conditioning(DEFAULT, poses)
    assert 0 < inv_cond[0] <= 1 and inv_cond[1] < 1e-9
    assert smin[0] > 0


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_degenerate_poses_count_as_singular():
    # Zero-length legs (platform in the base) and a motor leg on its radial axis.
    poses = np.array([[0.0, 0, 0, 0, 0, 0], [0.0, 400.0, 500.0, np.radians(-30.0), 0, 0]])
    inv_cond, smin = conditioning(DEFAULT, poses)
    assert inv_cond.tolist() == [0.0, 0.0] or (inv_cond[0] == 0.0 and inv_cond[1] < 1e-9)
    assert smin[0] == 0.0


@settings(max_examples=40, deadline=None)
@given(zero_length_cases())
def test_a_leg_of_zero_length_is_singular_without_warnings(case):
    design, _, pose = case
    batch = np.stack([pose, design.reset_pose])
    # Independent route: which actuator rows have a leg vector of exactly zero.
    zero = np.all(leg_vectors(design, pose)[ACTUATOR_LEGS] == 0.0, axis=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kinds = singularity(design, batch)
        inv_cond, smin = conditioning(design, batch)
        jinv = inverse_jacobian(design, batch)
        h = homogeneous_jacobian(design, batch)
        if zero[3:].any():
            for solve in (
                lambda: forward_jacobian(design, pose),
                lambda: forward_velocity(design, batch, np.ones((2, 6))),
            ):
                with pytest.raises(np.linalg.LinAlgError):
                    solve()
        else:
            # J_x is regular: the rate of a motor whose anchor is on its axis moves nothing.
            assert np.all(forward_jacobian(design, pose)[:, np.flatnonzero(zero)] == 0.0)
    # A piston leg has no direction (J_x), a motor leg's anchor is on its axis (J_q = 0).
    first, second = kinds[0] in ("first kind", "combined"), kinds[0] in ("second kind", "combined")
    assert (first or not zero[3:].any()) and (second or not zero[:3].any())
    assert inv_cond[0] == 0.0 and smin[0] == 0.0
    assert not np.isfinite(jinv[0, zero]).all() and not np.isfinite(h[0, zero]).all()
    # The regular pose of the same batch is untouched (to rounding: a batch and a single
    # pose may take other BLAS and LAPACK paths; hypothesis found one 1 ulp apart).
    assert kinds[1] == singularity(design, design.reset_pose)
    single = conditioning(design, design.reset_pose)[0]
    assert inv_cond[1] == pytest.approx(single, rel=1e-14) and inv_cond[1] > 0
    np.testing.assert_allclose(
        jinv[1], inverse_jacobian(design, design.reset_pose), rtol=1e-12, atol=1e-15
    )


@settings(max_examples=30, deadline=None)
@given(
    st.floats(-2000, 2000),
    st.floats(-2000, 2000),
    st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
    st.booleans(),
)
def test_poses_in_the_base_plane_give_no_warnings(x, y, angles, built):
    design = perturbed(DEFAULT, 7) if built else DEFAULT
    poses = np.array([[x, y, 0.0, *angles], [0.0, 0, 0, 0, 0, 0], [x, y, 0.0, 0, 0, 0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        jx, jq = constraint_jacobians(design, poses)
        kinds = singularity(design, poses)
        inv_cond, _ = conditioning(design, poses)
        inverse_jacobian(design, poses)
    # Independent route for the class: singular values of J_x and the motor entries of J_q.
    for i, kind in enumerate(kinds):
        finite = np.all(np.isfinite(jx[i]))
        if finite:
            jx_h = jx[i].copy()
            jx_h[:, 3:] /= design.characteristic_length
            sv = np.linalg.svd(jx_h, compute_uv=False)
            first = sv[-1] < SINGULARITY_TOL * sv[0]
        else:
            first = True
        second = np.min(np.abs(jq[i, :3])) < SINGULARITY_TOL * design.characteristic_length
        assert kind == SINGULARITY_CLASSES[int(first) + 2 * int(second)]
        assert (inv_cond[i] == 0.0) or (finite and np.all(jq[i] != 0))


def _codes_by_definition(jx, motor_jq, length, tol):
    """Singularity codes from the SVD of every weighted J_x (a non-finite one: first kind)."""
    out = []
    for m, q in zip(jx, motor_jq, strict=True):
        h = m / np.repeat([1.0, length], 3)
        if np.all(np.isfinite(h)):
            sv = np.linalg.svd(h, compute_uv=False)
            first = not sv[-1] >= tol * sv[0]
        else:
            first = True
        out.append(int(first) + 2 * int(not np.min(np.abs(q)) >= tol * length))
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 3 * DIRECT_SVD),
    st.integers(0, 2**32 - 1),
    st.sampled_from([SINGULARITY_TOL, 0.05, 0.3]),
)
def test_singularity_codes_are_the_svd_classes_for_few_and_many_matrices(count, seed, tol):
    # Matrices from regular to singular (one row scaled down), some not finite, and motor
    # entries on both sides of the threshold: the determinant test of a batch only spares
    # SVDs, it never changes a class.
    rng = np.random.default_rng(seed)
    length = 1500.0
    jx = rng.normal(size=(count, 6, 6)) * np.repeat([1.0, length], 3)
    jx[:, 0] *= 10.0 ** rng.uniform(-6, 0, count)[:, None]
    jx[rng.random(count) < 0.1, 2, 4] = rng.choice([np.nan, np.inf])
    motor_jq = length * rng.uniform(0.0, 2 * tol, (count, 3))
    codes = singularity_codes(jx, motor_jq, length, tol)
    np.testing.assert_array_equal(codes, _codes_by_definition(jx, motor_jq, length, tol))
    assert codes.dtype.kind == "i"


def test_singularity_codes_of_real_poses_are_the_same_one_by_one_and_in_a_batch():
    poses = random_poses(DEFAULT, 200, seed=7)
    jx, jq = constraint_jacobians(DEFAULT, poses)
    length = DEFAULT.characteristic_length
    batch = singularity_codes(jx, jq[:, :3], length, SINGULARITY_TOL)
    single = [
        singularity_codes(jx[k : k + 1], jq[k : k + 1, :3], length, SINGULARITY_TOL)[0]
        for k in range(200)
    ]
    np.testing.assert_array_equal(batch, single)
    np.testing.assert_array_equal(
        batch, _codes_by_definition(jx, jq[:, :3], length, SINGULARITY_TOL)
    )


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(-12, 3), st.sampled_from([1e-8, 1e-3, 0.1]))
def test_surely_regular_is_sure_and_the_same_for_one_matrix_and_a_batch(seed, log_scale, tol):
    rng = np.random.default_rng(seed)
    m = rng.normal(size=(6, 6)) * 10.0**log_scale
    m[0] *= rng.choice([1.0, 1e-6, 0.0])  # near singular or singular now and then
    det, frobenius_sq = float(np.linalg.det(m)), float(np.sum(m * m))
    one = surely_regular(det, frobenius_sq, tol)
    assert isinstance(one, bool)
    assert one == bool(surely_regular(np.array([det]), np.array([frobenius_sq]), tol)[0])
    if one:  # independent route: the singular values
        s = np.linalg.svd(m, compute_uv=False)
        assert s[-1] >= tol * s[0]
    # Not finite or overflowing: never sure.
    assert not surely_regular(float("nan"), frobenius_sq, tol)
    assert not surely_regular(det, 1e200, tol)
