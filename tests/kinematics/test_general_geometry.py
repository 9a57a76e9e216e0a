"""A built machine's own geometry: base points, platform anchors, U-joint axes, offsets.

The thesis design must come out exactly as before when its geometry is given explicitly;
perturbed geometries must pass the same independent checks as the thesis design: IK/FK
round trips, Jacobians against central differences of the closed-form IK, the lean limit
path against the detailed one, and the two dynamics formulations against each other.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from support import DEFAULT, perturbed, random_poses

from hybridpm import (
    Design,
    constraint_jacobians,
    forward_kinematics,
    inverse_jacobian,
    inverse_kinematics,
    reachability,
)
from hybridpm.analysis.limits import check_limits
from hybridpm.analysis.reachable import reachable_grid, reachable_mask, reachable_positions
from hybridpm.analysis.workspace import search_box
from hybridpm.dynamics import MassProperties, inverse_dynamics
from hybridpm.kinematics.trajectory import circle
from hybridpm.model.derived import axis_frames
from hybridpm.model.design import LegGeometry
from hybridpm.model.legs import BRANCH_ANGLES, RADIAL_AXES, ring_points
from hybridpm.model.pose import euler_from_matrix, rotation_matrix


def reference_ik(design: Design, poses) -> np.ndarray:
    """Actuator readings from the definitions, written independently of the core's basis."""
    g = design.geometry
    B, p = np.array(g.base_points), np.array(g.platform_points)
    u = np.array(g.joint_axes)
    off = np.array(g.actuator_offsets) if g.actuator_offsets is not None else np.zeros(6)
    out = []
    for pose in np.atleast_2d(poses):
        R = Rotation.from_euler("ZYX", pose[[5, 4, 3]]).as_matrix()
        d = (p @ R.T + pose[:3]) - B
        motors = []
        for v in (0, 2, 4):
            e1 = np.cross(u[v], [0.0, 0.0, 1.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(e1, u[v])
            motors.append(math.atan2(d[v] @ e2, d[v] @ e1))
        pistons = [np.linalg.norm(d[v]) for v in (1, 3, 5)]
        out.append(np.array(motors + pistons) + off)
    out = np.array(out)
    out[:, :3] = np.angle(np.exp(1j * out[:, :3]))  # into (-pi, pi]
    return out


def test_the_thesis_geometry_given_explicitly_gives_the_same_numbers():
    explicit = DEFAULT.with_changes(
        geometry=LegGeometry(
            base_points=ring_points(1000.0, 1500.0),
            platform_points=ring_points(1000.0, 1500.0),
            joint_axes=RADIAL_AXES,
            actuator_offsets=np.zeros(6),
        )
    )
    poses = random_poses(DEFAULT, 200, seed=4)
    np.testing.assert_array_equal(
        inverse_kinematics(explicit, poses), inverse_kinematics(DEFAULT, poses)
    )
    for a, b in zip(
        constraint_jacobians(explicit, poses), constraint_jacobians(DEFAULT, poses), strict=True
    ):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(reachability(explicit, poses).ok, reachability(DEFAULT, poses).ok)
    assert explicit != DEFAULT and not explicit.is_nominal and DEFAULT.is_nominal


def test_leg_frames_are_orthonormal_and_the_thesis_ones_are_tangent_and_up():
    rng = np.random.default_rng(1)
    axes = rng.normal(size=(6, 3))
    axes[0] = (0.0, 0.0, 1.0)  # an axis along z still gets a frame
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    e1, e2 = axis_frames(axes)
    frames = np.stack([axes, e1, e2], axis=1)
    np.testing.assert_allclose(
        frames @ frames.transpose(0, 2, 1), np.broadcast_to(np.eye(3), (6, 3, 3)), atol=1e-15
    )
    # e1 x e2 = -u: the motor angle turns e1 towards e2, about -u (the thesis's sense).
    np.testing.assert_allclose(np.cross(e1, e2), -axes, atol=1e-15)
    t1, t2 = axis_frames(RADIAL_AXES)
    tangent = np.stack([np.sin(BRANCH_ANGLES), -np.cos(BRANCH_ANGLES), 0 * BRANCH_ANGLES], axis=1)
    np.testing.assert_allclose(t1, tangent, atol=1e-15)
    np.testing.assert_allclose(t2, np.tile([0.0, 0.0, 1.0], (6, 1)), atol=1e-15)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_closed_form_ik_of_a_perturbed_machine_matches_its_definition(seed):
    design = perturbed(DEFAULT, seed)
    poses = random_poses(DEFAULT, 20, seed=seed)
    np.testing.assert_allclose(
        inverse_kinematics(design, poses), reference_ik(design, poses), rtol=0, atol=1e-9
    )


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_ik_and_fk_round_trip_on_a_perturbed_machine(seed):
    design = perturbed(DEFAULT, seed)
    poses = random_poses(DEFAULT, 30, seed=seed)
    q = inverse_kinematics(design, poses)
    start = poses + np.array([5.0, -5.0, 5.0, 0.01, -0.01, 0.01])
    batch = forward_kinematics(design, q, start)
    ok = batch.converged
    assert ok.mean() > 0.9
    np.testing.assert_allclose(batch.pose[ok], poses[ok], atol=1e-9)
    one = forward_kinematics(design, q[0], start[0])
    assert one.converged
    np.testing.assert_allclose(one.pose, poses[0], atol=1e-9)


def _moved(pose: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """The pose moved by a small twist: position + v, rotation exp(omega) R."""
    R = Rotation.from_rotvec(twist[3:]).as_matrix() @ rotation_matrix(pose)
    return np.concatenate([pose[:3] + twist[:3], euler_from_matrix(R)])


@pytest.mark.parametrize("seed", [3, 17, 29])
def test_inverse_jacobian_of_a_perturbed_machine_matches_differences_of_the_ik(seed):
    design = perturbed(DEFAULT, seed, size=0.03)
    length = design.characteristic_length
    for pose in random_poses(DEFAULT, 5, seed=seed):
        jinv = inverse_jacobian(design, pose)
        h = 1e-6
        numeric = np.empty((6, 6))
        for j in range(6):
            e = np.zeros(6)
            e[j] = h * (length if j < 3 else 1.0)
            dq = inverse_kinematics(design, _moved(pose, e)) - inverse_kinematics(
                design, _moved(pose, -e)
            )
            numeric[:, j] = dq / (2 * e[j])
        np.testing.assert_allclose(jinv, numeric, rtol=1e-6, atol=1e-9 * np.abs(jinv).max())


@pytest.mark.parametrize("seed", [5, 11])
def test_lean_limit_paths_agree_with_the_detailed_check_on_a_perturbed_machine(seed):
    design = perturbed(DEFAULT, seed, size=0.05)
    rng = np.random.default_rng(seed)
    s = DEFAULT.stroke
    poses = rng.uniform(
        [-0.6 * s, -0.6 * s, 0.2 * s, -0.6, -0.6, -1.5],
        [0.6 * s, 0.6 * s, 1.8 * s, 0.6, 0.6, 1.5],
        (20_000, 6),
    )
    detailed = check_limits(design, poses).ok
    assert 0.05 < detailed.mean() < 0.95
    np.testing.assert_array_equal(reachable_mask(design, poses), detailed)
    rpy = np.array([0.1, -0.05, 0.2])
    axes = [
        np.linspace(-0.6 * s, 0.6 * s, 17),
        np.linspace(-0.6 * s, 0.6 * s, 15),
        np.linspace(0.2 * s, 1.8 * s, 19),
    ]
    grid = reachable_grid(design, rpy, axes)
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    np.testing.assert_array_equal(grid.reshape(-1), reachable_positions(design, rpy, points))
    np.testing.assert_array_equal(
        grid.reshape(-1),
        check_limits(design, np.concatenate([points, np.broadcast_to(rpy, points.shape)], 1)).ok,
    )


def test_the_search_box_holds_every_reachable_position_of_a_perturbed_machine():
    design = perturbed(DEFAULT, 8, size=0.05)
    rpy = np.array([0.05, 0.1, -0.2])
    box = search_box(design, rpy)
    rng = np.random.default_rng(2)
    s = DEFAULT.stroke
    points = rng.uniform([-2 * s, -2 * s, -0.5 * s], [2 * s, 2 * s, 3 * s], (200_000, 3))
    inside = reachable_positions(design, rpy, points)
    assert inside.sum() > 100
    assert np.all(points[inside] >= box[:, 0]) and np.all(points[inside] <= box[:, 1])


@pytest.mark.parametrize("seed", [2, 9])
def test_newton_euler_and_lagrange_agree_on_a_perturbed_machine(seed):
    design = perturbed(DEFAULT, seed)
    mass = MassProperties.uniform(
        80.0, 1.5, payload=5.0, payload_com=[0.01, -0.02, 0.05], motor_inertia=0.2, rod_mass=3.0
    )
    traj = circle(design.reset_pose, 250.0, 1.5, 61)
    ne = inverse_dynamics(design, mass, traj).efforts
    la = inverse_dynamics(design, mass, traj, method="lagrange").efforts
    np.testing.assert_allclose(la, ne, rtol=1e-9, atol=1e-9 * np.abs(ne).max())


def test_bad_geometry_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="base_points must have shape"):
        LegGeometry(base_points=np.zeros((5, 3)))
    with pytest.raises(ValueError, match="joint_axes must be non-zero"):
        LegGeometry(joint_axes=np.zeros((6, 3)))
    with pytest.raises(ValueError, match="actuator_offsets must be finite"):
        LegGeometry(actuator_offsets=[0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="geometry must be a LegGeometry"):
        DEFAULT.with_changes(geometry={"base_points": []})
