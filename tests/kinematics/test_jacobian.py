"""Jacobians against finite differences, velocity round trips and singularity classes."""

import numpy as np
import pytest
from hypothesis import given, settings
from support import DEFAULT, IMIDAS, random_poses, reachable_poses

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
from hybridpm.kinematics.jacobian import (
    LegState,
    constraint_residuals,
    motor_normals,
    pose_rate_from_twist,
    twist_from_pose_rate,
)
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
