"""Design validation and pose conventions."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from viser.transforms import SO3

from hybridpm import Design, quaternion, rotation_matrix
from hybridpm.model.pose import euler_from_matrix, euler_rate_matrix


def test_default_design_is_the_thesis_design():
    d = Design(1000, 1500, 2000)
    np.testing.assert_allclose(d.platform_points, d.base_points)
    np.testing.assert_allclose(np.linalg.norm(d.base_points, axis=1), [1000, 1500] * 3)
    np.testing.assert_allclose(d.base_points[:, 2], 0)
    # Leg 1 and 2 at 90 degrees, 3 and 4 at 210, 5 and 6 at 330.
    angles = np.degrees(np.arctan2(d.base_points[:, 1], d.base_points[:, 0])) % 360
    np.testing.assert_allclose(angles, [90, 90, 210, 210, 330, 330])
    assert d.piston_range == (1000.0, 3000.0)
    np.testing.assert_allclose(d.reset_pose, [0, 0, 2000, 0, 0, 0])


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(inner_radius=1500, outer_radius=1000), "outer_radius"),
        (dict(inner_radius=1000, outer_radius=1000), "outer_radius"),
        (dict(inner_radius=float("nan"), outer_radius=1000), "inner_radius"),
        (dict(inner_radius=1000, outer_radius=float("inf")), "outer_radius"),
        (dict(inner_radius=-1, outer_radius=1000), "inner_radius"),
        (dict(inner_radius=1000, outer_radius=1500, stroke=0), "stroke"),
        (dict(inner_radius=1000, outer_radius=1500, platform_inner_radius=-3), "platform_inner_radius"),
        (dict(inner_radius=1000, outer_radius=1500, platform_outer_radius=900), "platform_outer_radius"),
        (dict(inner_radius=1000, outer_radius=1500, motor_range=(2.0, 1.0)), "motor_range"),
        (dict(inner_radius=1000, outer_radius=1500, piston_range=(100.0, 100.0)), "piston_range"),
        (dict(inner_radius=1000, outer_radius=1500, ujoint_range=(0.5, float("nan"))), "ujoint_range"),
        (dict(inner_radius=1000, outer_radius=1500, sphere_cone=0.0), "sphere_cone"),
        (dict(inner_radius="a", outer_radius=1500), "inner_radius"),
    ],
)
def test_invalid_designs_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Design(**kwargs)


def test_with_changes_validates_and_follows_the_stroke():
    d = Design(1000, 1500, 2000).with_changes(stroke=1000)
    assert d.piston_range == (500.0, 1500.0)
    with pytest.raises(ValueError, match="outer_radius"):
        d.with_changes(outer_radius=800)


def test_separate_platform_radii():
    d = Design(1000, 1500, 2000, platform_inner_radius=400, platform_outer_radius=600)
    np.testing.assert_allclose(np.linalg.norm(d.platform_points, axis=1), [400, 600] * 3)


angles = st.floats(-math.pi, math.pi)


@given(angles, angles, angles)
def test_rotation_is_rz_ry_rx_and_matches_viser(roll, pitch, yaw):
    def rx(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    pose = [1, 2, 3, roll, pitch, yaw]
    R = rotation_matrix(pose)
    np.testing.assert_allclose(R, rz(yaw) @ ry(pitch) @ rx(roll), atol=1e-14)
    q = quaternion(pose)
    q_viser = SO3.from_rpy_radians(roll, pitch, yaw).wxyz
    assert min(np.abs(q - q_viser).max(), np.abs(q + q_viser).max()) < 1e-14
    np.testing.assert_allclose(SO3(q).as_matrix(), R, atol=1e-14)


@given(angles, st.floats(-1.5, 1.5), angles)
def test_euler_round_trip(roll, pitch, yaw):
    R = rotation_matrix([0, 0, 0, roll, pitch, yaw])
    np.testing.assert_allclose(rotation_matrix([0, 0, 0, *euler_from_matrix(R)]), R, atol=1e-12)


def test_batches_match_single_poses():
    rng = np.random.default_rng(3)
    poses = rng.uniform(-2, 2, (7, 6))
    R = rotation_matrix(poses)
    for i in range(7):
        np.testing.assert_allclose(R[i], rotation_matrix(poses[i]))
    assert quaternion(poses).shape == (7, 4)


def test_euler_rate_matrix_gives_angular_velocity():
    # omega from the finite difference of R: skew(omega) = dR/dt R^T.
    rng = np.random.default_rng(5)
    pose, rate = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    h = 1e-6
    dR = (rotation_matrix(pose + h * rate) - rotation_matrix(pose - h * rate)) / (2 * h)
    W = dR @ rotation_matrix(pose).T
    omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(euler_rate_matrix(pose) @ rate[3:], omega, atol=1e-8)


def test_bad_pose_shape():
    with pytest.raises(ValueError, match="shape"):
        rotation_matrix([1, 2, 3])


def test_pose_distance_resolves_tiny_rotations():
    from hybridpm.model.pose import pose_distance

    a = np.array([1.0, 2.0, 3.0, 0.2, -0.1, 0.3])
    b = a + [0, 0, 0, 0, 0, 1e-10]
    assert pose_distance(a, b, 1000.0) == pytest.approx(1e-7, rel=1e-6)
    assert pose_distance(a, a + [3e-9, 4e-9, 0, 0, 0, 0], 1.0) == pytest.approx(5e-9, rel=1e-9)
