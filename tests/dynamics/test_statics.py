"""Statics: tau = J^T w against virtual work of the kinematics, and hand-checkable loads."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from support import DEFAULT, IMIDAS, perturbed, random_poses, reachable_poses

from hybridpm import constraint_jacobians, forward_kinematics, inverse_kinematics
from hybridpm.dynamics.massprops import LegBody, MassProperties, RigidBody
from hybridpm.dynamics.statics import gravity_wrench, holding_efforts, load_wrench, reduced_efforts
from hybridpm.kinematics.inverse import leg_vectors
from hybridpm.model.pose import rotation_matrix

G = 9.81
MM = 1e-3
# Actuator steps for central differences: rad for motors, mm for pistons.
STEPS = np.array([1e-5, 1e-5, 1e-5, 1e-2, 1e-2, 1e-2])


def _pose_derivatives(design, pose):
    """d x / d q_i by central differences of the forward kinematics, SI twist coordinates.

    Column i holds (dp/dq_i in m, d phi/dq_i in rad) per rad or per m of actuator i.
    """
    q = inverse_kinematics(design, pose)
    steps = np.diag(STEPS)
    res = forward_kinematics(design, np.concatenate([q + steps, q - steps]), np.tile(pose, (12, 1)))
    assert np.all(res.converged)
    plus, minus = res.pose[:6], res.pose[6:]
    turn = Rotation.from_matrix(
        rotation_matrix(plus) @ np.swapaxes(rotation_matrix(minus), 1, 2)
    ).as_rotvec()
    dq_si = 2 * STEPS * np.array([1, 1, 1, MM, MM, MM])
    cols = np.concatenate([(plus[:, :3] - minus[:, :3]) * MM, turn], axis=1) / dq_si[:, None]
    return cols.T


@settings(max_examples=30, deadline=None)
@given(reachable_poses(), st.integers(0, 2**31))
def test_reduced_efforts_equal_virtual_work_by_forward_kinematics(pose, seed):
    w = np.random.default_rng(seed).normal(size=6) * np.array([1e3, 1e3, 1e3, 1e3, 1e3, 1e3])
    dxdq = _pose_derivatives(DEFAULT, pose)
    expected = w @ dxdq  # tau_i = w . dx/dq_i
    np.testing.assert_allclose(
        reduced_efforts(DEFAULT, pose, w), expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max()
    )


def _potential(design, mp, poses):
    """Gravitational potential energy (J) of platform, payload and leg bodies, (N,)."""
    g = mp.gravity
    body = mp.moving
    com = poses[:, :3] * MM + rotation_matrix(poses) @ body.com
    energy = -body.mass * com @ g
    legs = leg_vectors(design, poses) * MM
    length = np.linalg.norm(legs, axis=-1, keepdims=True)
    base = design.base_points * MM
    cyl = base + mp.cylinder.offset * legs / length
    rod = base + legs - mp.rod.offset * legs / length
    energy -= mp.cylinder.mass * (cyl @ g).sum(axis=1) + mp.rod.mass * (rod @ g).sum(axis=1)
    return energy


def _holding_by_differences(design, mp, pose):
    """dV/dq by central differences of the potential along forward-kinematics steps."""
    q = inverse_kinematics(design, pose)
    steps = np.diag(STEPS)
    res = forward_kinematics(design, np.concatenate([q + steps, q - steps]), np.tile(pose, (12, 1)))
    assert np.all(res.converged)
    v = _potential(design, mp, res.pose)
    return (v[:6] - v[6:]) / (2 * STEPS * np.array([1, 1, 1, MM, MM, MM]))


def _random_massprops(rng, rods=True) -> MassProperties:
    spread = rng.uniform(0.5, 3, 3)  # second moments of a mass distribution: physical inertia
    inertia = spread.sum() - spread
    rot = Rotation.random(random_state=rng.integers(1 << 31)).as_matrix()
    return MassProperties(
        platform=RigidBody(
            rng.uniform(10, 200), rng.uniform(-0.3, 0.3, 3), rot @ np.diag(inertia) @ rot.T
        ),
        payload=RigidBody.point(rng.uniform(0, 50), rng.uniform(-0.3, 0.3, 3)),
        motor_inertia=rng.uniform(0, 2, 3),
        rod_mass=rng.uniform(0, 10, 3) if rods else 0.0,
        gravity=rng.normal(size=3) * 5,
        cylinder=LegBody(rng.uniform(1, 20), rng.uniform(0, 1), 0.1, 0.5),
        rod=LegBody(rng.uniform(1, 10), rng.uniform(0, 1), 0.05, 0.3),
    )


@settings(max_examples=25, deadline=None)
@given(reachable_poses(), st.integers(0, 2**31))
def test_holding_efforts_are_the_gradient_of_the_potential(pose, seed):
    # The thesis rods (point masses along the legs) are not a potential; leave them out here.
    mp = _random_massprops(np.random.default_rng(seed), rods=False)
    expected = _holding_by_differences(DEFAULT, mp, pose)
    got = holding_efforts(DEFAULT, mp, pose)
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())


def test_thesis_rods_hold_their_weight_along_the_leg():
    pose = random_poses(DEFAULT, 1, 5)[0]
    rods = np.array([2.0, 3.0, 4.0])
    mp = MassProperties(rod_mass=rods)
    legs = leg_vectors(DEFAULT, pose)[[1, 3, 5]]
    unit = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    np.testing.assert_allclose(
        holding_efforts(DEFAULT, mp, pose),
        np.concatenate([np.zeros(3), rods * G * unit[:, 2]]),
        atol=1e-12,
    )


@pytest.mark.parametrize("design", [DEFAULT, IMIDAS])
def test_home_pose_under_gravity_is_held_by_the_pistons_alone(design):
    # At home every leg is vertical: a motor leg can only push along its plane normal,
    # which is horizontal, so the pistons carry the weight in three equal parts.
    m, payload, rod, cyl, rod_body = 120.0, 30.0, 2.5, 7.0, 4.0
    mp = MassProperties.uniform(
        m,
        design.outer_radius * MM,
        payload=payload,
        rod_mass=rod,
        cylinder=LegBody(cyl, 0.5),
        rod=LegBody(rod_body, 0.3),
    )
    tau = holding_efforts(design, mp, design.reset_pose)
    # Each piston: a third of the platform, payload and all six sliding rods, plus its own
    # thesis rod; the cylinders stand on their U-joints.
    piston = G * (m + payload + 6 * rod_body) / 3 + G * rod
    np.testing.assert_allclose(tau, [0, 0, 0, piston, piston, piston], atol=1e-9)


def test_yaw_moment_at_home_is_held_by_the_motors_alone():
    # A motor turn d theta moves its anchor h d theta tangentially: with all three the
    # platform yaws by h d theta / r_a, so each motor holds M h / (3 r_a).
    design, moment = DEFAULT, 300.0
    h, ra = design.stroke * MM, design.inner_radius * MM
    w = load_wrench(design.reset_pose, [0, 0, 0], moment=[0, 0, moment])
    tau = reduced_efforts(design, design.reset_pose, w)
    np.testing.assert_allclose(tau, [moment * h / (3 * ra)] * 3 + [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(
        holding_efforts(design, MassProperties(gravity=[0, 0, 0]), design.reset_pose, w), -tau
    )


@settings(max_examples=20, deadline=None)
@given(st.floats(1500, 2500), st.floats(-0.6, 0.6), st.floats(1, 500))
def test_threefold_symmetric_poses_give_equal_efforts(z, yaw, mass):
    pose = np.array([0, 0, z, 0, 0, yaw])
    tau = holding_efforts(DEFAULT, MassProperties.uniform(mass, 1.5), pose)
    np.testing.assert_allclose(tau[:3], tau[0], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(tau[3:], tau[3], rtol=1e-9)
    assert tau[3] > 0


def test_load_wrench_moves_the_force_to_the_origin():
    pose = np.array([100.0, -50.0, 2000.0, 0.2, -0.1, 0.7])
    point, force, moment = (
        np.array([300.0, 200.0, -100.0]),
        np.array([10.0, -20.0, 30.0]),
        np.array([1.0, 2.0, 3.0]),
    )
    w = load_wrench(pose, force, point, moment)
    arm = rotation_matrix(pose) @ point * MM
    np.testing.assert_allclose(w, np.concatenate([force, moment + np.cross(arm, force)]))
    # The point is fixed to the platform: the same load on a turned platform has another moment.
    assert not np.allclose(load_wrench(pose * [1, 1, 1, 0, 0, 0], force, point, moment), w)


def test_gravity_wrench_of_an_offset_payload():
    mp = MassProperties(platform=RigidBody.point(10.0), payload=RigidBody.point(5.0, [0.3, 0, 0]))
    w = gravity_wrench(mp, np.array([0, 0, 2000.0, 0, 0, np.pi / 2]))
    # The payload sits at (0, 0.3, 0) after the 90 degree yaw: moment (-0.3 * 5 g, 0, 0).
    np.testing.assert_allclose(w, [0, 0, -15 * G, -0.3 * 5 * G, 0, 0], atol=1e-12)


def test_units_are_converted_explicitly():
    design_m = DEFAULT.with_changes(inner_radius=1.0, outer_radius=1.5, stroke=2.0)
    pose_mm = random_poses(DEFAULT, 1, 9)[0]
    pose_m = pose_mm * [MM, MM, MM, 1, 1, 1]
    mp = MassProperties.uniform(80.0, 1.5, payload=20.0, payload_com=[0.1, 0, 0.2])
    np.testing.assert_allclose(
        holding_efforts(DEFAULT, mp, pose_mm),
        holding_efforts(design_m, mp, pose_m, length_unit="m"),
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        holding_efforts(DEFAULT, mp, pose_mm, length_unit=1e-3),
        holding_efforts(DEFAULT, mp, pose_mm, length_unit="mm"),
    )


def test_bad_loads_are_rejected():
    home = DEFAULT.reset_pose
    with pytest.raises(ValueError, match="wrench must be finite with shape"):
        reduced_efforts(DEFAULT, home, [1, 2, 3])
    with pytest.raises(ValueError, match="point must be 3 finite numbers"):
        load_wrench(home, [0, 0, 1], point=[0, 0])
    with pytest.raises(ValueError, match="unknown length unit 'inch'"):
        holding_efforts(DEFAULT, MassProperties(), home, length_unit="inch")
    with pytest.raises(ValueError, match="length_unit must be positive"):
        reduced_efforts(DEFAULT, home, np.zeros(6), length_unit=-1.0)


def test_holding_efforts_from_jacobians_at_hand_equal_the_ones_computed_in_si():
    mass = MassProperties.uniform(90.0, 1.5, payload=4.0, payload_com=[0.02, 0.0, 0.1])
    for design in (DEFAULT, perturbed(DEFAULT, 3)):
        poses = random_poses(design, 40, seed=2)
        given = holding_efforts(design, mass, poses, jacobians=constraint_jacobians(design, poses))
        np.testing.assert_allclose(
            given, holding_efforts(design, mass, poses), rtol=1e-12, atol=1e-9
        )
