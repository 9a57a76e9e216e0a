"""Design validation and pose conventions."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from viser.transforms import SO3

from hybridpm import Design, quaternion, rotation_matrix
from hybridpm.model.design import LegGeometry
from hybridpm.model.pose import box_grid, euler_from_matrix, euler_rate_matrix
from hybridpm.model.units import si_design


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
        (
            dict(inner_radius=1000, outer_radius=1500, platform_inner_radius=-3),
            "platform_inner_radius",
        ),
        (
            dict(inner_radius=1000, outer_radius=1500, platform_outer_radius=900),
            "platform_outer_radius",
        ),
        (dict(inner_radius=1000, outer_radius=1500, motor_range=(2.0, 1.0)), "motor_range"),
        (dict(inner_radius=1000, outer_radius=1500, piston_range=(100.0, 100.0)), "piston_range"),
        (
            dict(inner_radius=1000, outer_radius=1500, ujoint_range=(0.5, float("nan"))),
            "ujoint_range",
        ),
        (dict(inner_radius=1000, outer_radius=1500, sphere_cone=0.0), "sphere_cone"),
        (dict(inner_radius="a", outer_radius=1500), "inner_radius"),
        # Documented ranges: lengths in [1e-9, 1e9], within 1e6 of each other.
        (dict(inner_radius=1e307, outer_radius=1e308), "inner_radius must lie within"),
        (dict(inner_radius=1000, outer_radius=1e308), "outer_radius must lie within"),
        (dict(inner_radius=1e-10, outer_radius=1e-9), "inner_radius must lie within"),
        (dict(inner_radius=1000, outer_radius=1500, stroke=2e9), "stroke must lie within"),
        (dict(inner_radius=1e-3, outer_radius=1e4), "outer_radius .* at most 1e\\+06 times inner"),
        (dict(inner_radius=1, outer_radius=2, stroke=1e7), "stroke .* at most 1e\\+06 times"),
        (
            dict(inner_radius=1000, outer_radius=1500, platform_inner_radius=1e-4),
            "stroke .* at most 1e\\+06 times platform_inner_radius",
        ),
        (dict(inner_radius=1000, outer_radius=1500, piston_range=(0, 1e300)), "piston_range"),
        (dict(inner_radius=1000, outer_radius=1500, leg_length_range=(1, 3e9)), "leg_length_range"),
        (
            dict(
                inner_radius=1000,
                outer_radius=1500,
                geometry=LegGeometry(base_points=np.full((6, 3), 1e300)),
            ),
            "base_points must be at most",
        ),
        (
            dict(
                inner_radius=1000,
                outer_radius=1500,
                geometry=LegGeometry(actuator_offsets=[0, 0, 0, 0, 0, -3e9]),
            ),
            "actuator_offsets must be at most",
        ),
    ],
)
def test_invalid_designs_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Design(**kwargs)


@pytest.mark.parametrize("scale", [1e-9, 1e-3, 1.0, 1e3, 1e9 / 2000])
def test_designs_across_the_documented_ranges_compute_finite_values(scale):
    d = Design(1000 * scale, 1500 * scale, 2000 * scale)
    assert d.max_extent == pytest.approx(1.5e9 * scale)
    pose = d.reset_pose + np.array([100, -50, 0, 0.1, 0.05, 0.2]) * np.array([scale] * 3 + [1] * 3)
    from hybridpm import conditioning, inverse_kinematics, reachability

    with np.errstate(all="raise"):
        act = inverse_kinematics(d, pose)
        assert np.all(np.isfinite(act)) and reachability(d, pose).ok[0]
        assert np.isfinite(conditioning(d, pose)[0])
    assert si_design(d).inner_radius == pytest.approx(1e-3 * d.inner_radius)


def test_check_extent_names_the_value():
    d = Design(1000, 1500)
    d.check_extent("x", [1.5e9, -1.5e9])
    with pytest.raises(ValueError, match="x must be at most 1.5e\\+09 in size"):
        d.check_extent("x", [0.0, -1.6e9])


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


@given(st.integers(0, 2**32 - 1), st.integers(1, 5))
def test_batched_and_broadcast_pose_distances_are_those_of_the_rotation_matrices(seed, n):
    from hybridpm.model.pose import pose_distance, rotation_angle

    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-3, 3, (n, 6)), rng.uniform(-3, 3, (n, 6))
    # The angle of R_a^T R_b from its trace (accurate away from 0 and pi).
    relative = np.einsum("nji,njk->nik", rotation_matrix(a), rotation_matrix(b))
    angle = np.arccos(np.clip((np.trace(relative, axis1=1, axis2=2) - 1) / 2, -1, 1))
    np.testing.assert_allclose(rotation_angle(a, b), angle, atol=1e-7)
    shift = np.linalg.norm(a[:, :3] - b[:, :3], axis=1)
    np.testing.assert_allclose(pose_distance(a, b, 2.0), shift + 2.0 * angle, atol=1e-6)
    # One pose (1, 6) against each of a batch, either way round.
    one = [rotation_angle(a[0], row) for row in b]
    np.testing.assert_array_equal(rotation_angle(a[:1], b), one)
    np.testing.assert_array_equal(rotation_angle(b, a[:1]), one)


@pytest.mark.parametrize("points", [1, 2, 4])
def test_a_box_grid_is_every_triple_of_the_edge_points_x_slowest(points):
    center, size = np.array([10.0, -20.0, 1500.0]), np.array([100.0, 40.0, 0.0])
    edges = [
        [c + s * (k / (points - 1) - 0.5) for k in range(points)] if points > 1 else [c]
        for c, s in zip(center, size, strict=True)
    ]
    expected = [[x, y, z] for x in edges[0] for y in edges[1] for z in edges[2]]
    np.testing.assert_allclose(box_grid(center, size, points), expected, rtol=0, atol=1e-9)
