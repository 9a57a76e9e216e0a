"""Inverse dynamics: Lagrange-Euler against Newton-Euler, energy balance, rest, mass matrix."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid, simpson
from support import DEFAULT, IMIDAS, random_poses, well_posed, zero_length_cases
from test_statics import MM, _random_massprops

from hybridpm import forward_jacobian, inverse_kinematics
from hybridpm.dynamics import (
    actuator_motion,
    inverse_dynamics,
    kinetic_energy,
    lagrange_euler,
    mass_matrix,
    newton_euler,
)
from hybridpm.dynamics.legbodies import LegFrames
from hybridpm.dynamics.massprops import LegBody, MassProperties, RigidBody
from hybridpm.dynamics.statics import holding_efforts
from hybridpm.kinematics.inverse import leg_vectors
from hybridpm.kinematics.trajectory import Trajectory, hold, quintic
from hybridpm.model.legs import ACTUATOR_LEGS
from hybridpm.model.pose import rotation_matrix
from hybridpm.model.units import si_design, si_linear


def random_motion(design, seed: int, n: int = 64, duration: float = 1.5) -> Trajectory:
    """A smooth multi-sine motion about a random well-posed pose, with exact derivatives."""
    rng = np.random.default_rng(seed)
    while True:
        centre = random_poses(design, 1, int(rng.integers(1 << 31)))[0]
        s = design.stroke
        amp = rng.uniform(-1, 1, (2, 6)) * np.array(
            [0.05 * s, 0.05 * s, 0.05 * s, 0.08, 0.08, 0.15]
        )
        omega = 2 * np.pi * rng.uniform(0.3, 2.0, (2, 6))
        phase = rng.uniform(0, 2 * np.pi, (2, 6))
        t = np.linspace(0, duration, n)
        arg = omega[:, None] * t[None, :, None] + phase[:, None]
        poses = centre + np.sum(amp[:, None] * np.sin(arg), axis=0)
        if well_posed(design, poses).all():
            break
    rates = np.sum((amp * omega)[:, None] * np.cos(arg), axis=0)
    accels = -np.sum((amp * omega**2)[:, None] * np.sin(arg), axis=0)
    return Trajectory(t, poses, rates, accels)


def assert_relative(got, expected, rel):
    """|got - expected| <= rel * the peak |expected| of each column (actuator)."""
    scale = np.max(np.abs(expected), axis=0)
    err = np.max(np.abs(got - expected) / scale)
    assert err <= rel, f"largest error {err:.3g} of the peak, allowed {rel:g}"


def _both(design, mp, traj, length_unit=MM):
    a = inverse_dynamics(design, mp, traj, length_unit, method="lagrange")
    b = inverse_dynamics(design, mp, traj, length_unit, method="newton-euler")
    return a, b


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.booleans())
def test_lagrange_euler_agrees_with_newton_euler(seed, imidas):
    design = IMIDAS if imidas else DEFAULT
    traj = random_motion(design, seed)
    mp = _random_massprops(np.random.default_rng(seed + 1))
    a, b = _both(design, mp, traj)
    assert np.all(np.max(np.abs(b.efforts), axis=0) > 1.0)
    assert_relative(a.efforts, b.efforts, 1e-9)
    # Lagrange's accelerations come from Jdot, Newton-Euler's from the closed-form IK.
    assert_relative(a.accelerations, b.accelerations, 1e-9)
    assert_relative(a.rates, b.rates, 1e-9)


@pytest.mark.parametrize("part", ["platform", "payload", "motors", "rods", "cylinder", "rod"])
def test_formulations_agree_for_each_part_alone(part):
    # Each part on its own, so no term can hide behind another.
    traj = random_motion(DEFAULT, 11)
    fields = {
        "platform": {
            "platform": RigidBody(
                40.0, [0.1, -0.2, 0.05], [[3, 0.2, -0.1], [0.2, 4, 0.3], [-0.1, 0.3, 5]]
            )
        },
        "payload": {"payload": RigidBody.point(25.0, [0.2, 0.1, 0.4])},
        "motors": {"motor_inertia": [0.8, 1.1, 1.4]},
        "rods": {"rod_mass": [3.0, 5.0, 7.0]},
        "cylinder": {"cylinder": LegBody(9.0, 0.6, 0.05, 0.4)},
        "rod": {"rod": LegBody(5.0, 0.7, 0.03, 0.2)},
    }[part]
    mp = MassProperties(gravity=[0, 0, 0], **fields)
    a, b = _both(DEFAULT, mp, traj)
    scale = np.max(np.abs(b.efforts))
    assert scale > 0.1
    np.testing.assert_allclose(a.efforts, b.efforts, atol=1e-9 * scale)


def _gravity_work(design, mp, traj, rates):
    """Work (J) of gravity from t0 to each sample: potential drop plus the thesis rods."""
    g = mp.gravity
    body = mp.moving
    poses = traj.poses
    com = poses[:, :3] * MM + rotation_matrix(poses) @ body.com
    legs = leg_vectors(design, poses) * MM
    unit = legs / np.linalg.norm(legs, axis=-1, keepdims=True)
    base = design.base_points * MM
    height = body.mass * com @ g
    height += mp.cylinder.mass * ((base + mp.cylinder.offset * unit) @ g).sum(axis=1)
    height += mp.rod.mass * ((base + legs - mp.rod.offset * unit) @ g).sum(axis=1)
    # The thesis rods move only along their legs: their weight works through the piston speed.
    rod_power = (mp.rod_mass * (unit[:, [1, 3, 5]] @ g) * rates[:, 3:]).sum(axis=1)
    return height - height[0], rod_power


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_energy_balance_over_a_trajectory(seed):
    traj = random_motion(DEFAULT, seed, n=2001, duration=2.0)
    mp = _random_massprops(np.random.default_rng(seed))
    res = inverse_dynamics(DEFAULT, mp, traj)
    energy = kinetic_energy(DEFAULT, mp, traj.poses, traj.twists)
    height_work, rod_power = _gravity_work(DEFAULT, mp, traj, res.rates)
    power = np.sum(res.efforts * res.rates, axis=1) + rod_power
    # Actuator work + gravity work = change of kinetic energy.
    work = simpson(power, x=traj.times) + height_work[-1]
    swing = np.ptp(energy)
    assert swing > 1.0
    assert abs(work - (energy[-1] - energy[0])) < 1e-7 * swing
    running = cumulative_trapezoid(power, traj.times, initial=0) + height_work
    np.testing.assert_allclose(running, energy - energy[0], atol=1e-4 * swing)


def test_kinetic_energy_is_the_mass_matrix_quadratic_form():
    traj = random_motion(DEFAULT, 21)
    mp = _random_massprops(np.random.default_rng(4))
    M = mass_matrix(DEFAULT, mp, traj.poses)
    _, qdot, _ = actuator_motion(DEFAULT, traj.poses, traj.twists, traj.twist_rates)
    np.testing.assert_allclose(
        0.5 * np.einsum("ni,nij,nj->n", qdot, M, qdot),
        kinetic_energy(DEFAULT, mp, traj.poses, traj.twists),
        rtol=1e-10,
    )
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), rtol=1e-12, atol=1e-9 * np.abs(M).max())
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_mass_matrix_matches_the_thesis_inertia_factors():
    # Eq. 5.8: I_ki = m (J1k J1i + J2k J2i + J3k J3i) + I_x J4k J4i + I_y J5k J5i
    # + I_z J6k J6i (+ I_k or m_k on the diagonal), for the centre of mass at the reference
    # point and principal axes; with a level platform the body and base axes coincide.
    design = DEFAULT
    pose = np.array([120.0, -80.0, 2100.0, 0.0, 0.0, 0.0])
    m, moments, inputs = 75.0, np.array([6.0, 7.0, 9.0]), np.array([0.5, 0.6, 0.7, 3.0, 4.0, 5.0])
    mp = MassProperties(
        platform=RigidBody(m, np.zeros(3), moments), motor_inertia=inputs[:3], rod_mass=inputs[3:]
    )
    J = forward_jacobian(si_design(design), si_linear(pose))
    weights = np.concatenate([[m, m, m], moments])
    thesis = np.einsum("r,rk,ri->ki", weights, J, J) + np.diag(inputs)
    np.testing.assert_allclose(mass_matrix(design, mp, pose), thesis, rtol=1e-12)


def test_actuator_motion_matches_differences_of_the_inverse_kinematics():
    traj = random_motion(DEFAULT, 5, n=4001)
    q, qdot, qddot = actuator_motion(DEFAULT, traj.poses, traj.twists, traj.twist_rates)
    np.testing.assert_allclose(q, inverse_kinematics(DEFAULT, traj.poses) * [1, 1, 1, MM, MM, MM])
    dt = traj.times[2] - traj.times[0]
    for value, rate in ((q, qdot), (qdot, qddot)):
        assert_relative((value[2:] - value[:-2]) / dt, rate[1:-1], 1e-5)


def test_leg_frames_give_the_leg_rotation_of_a_u_joint():
    traj = random_motion(DEFAULT, 8, n=2001)
    tw = si_linear(traj.twists)
    legs = leg_vectors(DEFAULT, traj.poses)[:, [0, 2, 4, 1, 3, 5]] * MM
    arm = (
        legs
        + si_design(DEFAULT).base_points[[0, 2, 4, 1, 3, 5]]
        - si_linear(traj.poses)[:, None, :3]
    )
    adot = (tw[:, None, :3] + np.cross(tw[:, None, 3:], arm))[:, :, None]
    axes = DEFAULT.derived.act_axes
    frames = LegFrames(legs, axes)
    udot, omega = frames.rates(adot)
    u = frames.u
    dt = traj.times[2] - traj.times[0]
    np.testing.assert_allclose((u[2:] - u[:-2]) / dt, udot[1:-1], atol=1e-5 * np.abs(udot).max())
    np.testing.assert_allclose(np.cross(omega, u), udot, atol=1e-12)
    # The leg turns about the radial axis and the U-joint's second axis only: omega is
    # normal to the leg-plane direction perpendicular to the radial axis.
    beta = np.radians([90, 210, 330, 90, 210, 330])
    radial = np.stack([np.cos(beta), np.sin(beta), 0 * beta], axis=1)
    inplane = u[:, :, 0] - np.sum(u[:, :, 0] * radial, axis=-1, keepdims=True) * radial
    np.testing.assert_allclose(np.sum(omega[:, :, 0] * inplane, axis=-1), 0, atol=1e-12)
    # Derivatives of the rates when the anchors move, against differences in the leg vectors.
    rng = np.random.default_rng(0)
    x, z, h = rng.normal(size=(1, 6, 2, 3)), rng.normal(size=(1, 6, 2, 3)), 1e-6
    plus = LegFrames(legs[:1] + h * x[:, :, 0], axes)
    minus = LegFrames(legs[:1] - h * x[:, :, 0], axes)
    dpz, domega = LegFrames(legs[:1], axes).rate_derivatives(x[:, :, :1], z[:, :, :1])
    for got, i in ((dpz, 0), (domega, 1)):
        numeric = (plus.rates(z[:, :, :1])[i] - minus.rates(z[:, :, :1])[i]) / (2 * h)
        np.testing.assert_allclose(got, numeric, atol=1e-6)


@pytest.mark.parametrize("method", ["newton-euler", "lagrange"])
def test_at_rest_the_dynamics_are_the_statics(method):
    mp = _random_massprops(np.random.default_rng(7))
    poses = random_poses(DEFAULT, 5, 3)
    traj = Trajectory(np.arange(5.0), poses, np.zeros((5, 6)), np.zeros((5, 6)))
    res = inverse_dynamics(DEFAULT, mp, traj, method=method)
    np.testing.assert_allclose(
        res.efforts, holding_efforts(DEFAULT, mp, poses), rtol=1e-10, atol=1e-9
    )


def test_home_pose_at_rest_by_hand():
    m, payload = 150.0, 50.0
    mp = MassProperties.uniform(m, 1.5, payload=payload)
    res = inverse_dynamics(DEFAULT, mp, hold(DEFAULT.reset_pose, 1.0, 3))
    third = 9.81 * (m + payload) / 3
    np.testing.assert_allclose(
        res.efforts, np.tile([0, 0, 0, third, third, third], (3, 1)), atol=1e-9
    )
    assert not res.rates.any()


def test_vertical_acceleration_at_home_adds_m_a_over_three():
    # z'' = a at the home pose: every piston pushes m (g + a) / 3; the motors stay idle.
    m, a = 90.0, 2.0
    home = DEFAULT.reset_pose
    traj = Trajectory([0.0], home[None], np.zeros((1, 6)), np.array([[0, 0, a / MM, 0, 0, 0]]))
    for method in ("newton-euler", "lagrange"):
        res = inverse_dynamics(DEFAULT, MassProperties.uniform(m, 1.5), traj, method=method)
        np.testing.assert_allclose(res.efforts[0], [0, 0, 0] + [m * (9.81 + a) / 3] * 3, atol=1e-9)


def test_same_motion_in_millimetres_and_metres():
    traj_mm = random_motion(DEFAULT, 13)
    design_m = DEFAULT.with_changes(inner_radius=1.0, outer_radius=1.5, stroke=2.0)
    scale = [MM, MM, MM, 1, 1, 1]
    traj_m = Trajectory(
        traj_mm.times,
        traj_mm.poses * scale,
        traj_mm.pose_rates * scale,
        traj_mm.pose_accelerations * scale,
    )
    mp = _random_massprops(np.random.default_rng(2))
    a = inverse_dynamics(DEFAULT, mp, traj_mm)
    b = inverse_dynamics(design_m, mp, traj_m, length_unit="m")
    assert_relative(b.efforts, a.efforts, 1e-10)
    np.testing.assert_allclose(a.positions, b.positions, rtol=1e-12)


def test_quintic_peaks_and_result_fields():
    traj = quintic(DEFAULT.reset_pose, DEFAULT.reset_pose + [0, 0, 300, 0, 0, 0], 1.0, 1001)
    res = inverse_dynamics(DEFAULT, MassProperties.uniform(100.0, 1.5), traj)
    # A vertical quintic of 0.3 m in 1 s: peak speed 15/8 * 0.3, peak acceleration
    # 10 / sqrt(3) * 0.3 m/s^2 at the start; the pistons share it equally.
    np.testing.assert_allclose(res.peak_rates[3:], 1.875 * 0.3, rtol=1e-6)
    np.testing.assert_allclose(
        res.peak_efforts[3:], 100 * (9.81 + 10 / np.sqrt(3) * 0.3) / 3, rtol=1e-5
    )
    np.testing.assert_allclose(res.peak_efforts[:3], 0, atol=1e-9)
    np.testing.assert_allclose(res.torques, res.efforts[:, :3])
    np.testing.assert_allclose(res.forces, res.efforts[:, 3:])


def test_array_functions_match_the_trajectory_api():
    traj = random_motion(DEFAULT, 17)
    mp = _random_massprops(np.random.default_rng(1))
    args = (DEFAULT, mp, traj.poses, traj.twists, traj.twist_rates)
    assert_relative(lagrange_euler(*args), newton_euler(*args), 1e-9)
    np.testing.assert_allclose(newton_euler(*args), inverse_dynamics(DEFAULT, mp, traj).efforts)


def test_bad_input_is_rejected():
    traj = hold(DEFAULT.reset_pose, 1.0)
    mp = MassProperties()
    with pytest.raises(ValueError, match="unknown method 'euler'"):
        inverse_dynamics(DEFAULT, mp, traj, method="euler")
    with pytest.raises(ValueError, match="massprops must be MassProperties"):
        inverse_dynamics(DEFAULT, {"mass": 1}, traj)
    with pytest.raises(ValueError, match="trajectory must be a Trajectory"):
        inverse_dynamics(DEFAULT, mp, traj.poses)
    with pytest.raises(ValueError, match=r"twists must be finite with shape \(2, 6\)"):
        newton_euler(DEFAULT, mp, traj.poses, np.zeros((3, 6)), np.zeros((2, 6)))


def test_mass_properties_are_validated():
    with pytest.raises(ValueError, match="mass must be finite and >= 0"):
        RigidBody(-1.0)
    with pytest.raises(ValueError, match="mass must be at most 1e\\+12"):
        MassProperties.uniform(1e308, 1.5)
    with pytest.raises(ValueError, match="com must be at most 1e\\+12"):
        RigidBody.point(1.0, [0, 0, 1e300])
    with pytest.raises(ValueError, match="gravity must be at most 1e\\+12"):
        MassProperties(gravity=[0, 0, -1e308])
    with pytest.raises(ValueError, match="rod_mass must be at most 1e\\+12"):
        MassProperties(rod_mass=1e13)
    with pytest.raises(ValueError, match="symmetric"):
        RigidBody(1.0, inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="positive semi-definite"):
        RigidBody(1.0, inertia=[-1, 1, 1])
    with pytest.raises(ValueError, match="triangle inequality"):
        RigidBody(1.0, inertia=[1, 1, 3])
    with pytest.raises(ValueError, match="massless body cannot have inertia"):
        RigidBody(0.0, inertia=[1, 1, 1])
    with pytest.raises(ValueError, match="com must be 3 finite numbers"):
        RigidBody(1.0, com=[0, 0])
    with pytest.raises(ValueError, match="rod_mass must be three finite numbers >= 0"):
        MassProperties(rod_mass=[1, -1, 1])
    with pytest.raises(ValueError, match="gravity must be 3 finite numbers"):
        MassProperties(gravity=[0, np.inf, 0])
    with pytest.raises(ValueError, match="platform must be a RigidBody"):
        MassProperties(platform=5.0)
    with pytest.raises(ValueError, match="axial_inertia must not exceed"):
        LegBody(1.0, 0.5, 3.0, 1.0)


def test_combined_body_uses_the_parallel_axis_theorem():
    a = RigidBody(2.0, [1.0, 0, 0], [1, 2, 3])
    b = RigidBody.point(2.0, [-1.0, 0, 0])
    both = a.combined(b)
    assert both.mass == 4.0
    np.testing.assert_allclose(both.com, 0.0)
    np.testing.assert_allclose(both.inertia, np.diag([1, 2 + 4, 3 + 4]))
    plate = RigidBody.triangular_plate(8.0, 1.5)
    np.testing.assert_allclose(np.diag(plate.inertia), [8 * 2.25 / 8, 8 * 2.25 / 8, 8 * 2.25 / 4])


@settings(max_examples=15, deadline=None)
@given(zero_length_cases(), st.sampled_from(["newton-euler", "lagrange"]))
def test_a_motion_through_a_leg_of_zero_length_is_refused_without_warnings(case, method):
    design, _, pose = case
    unit = 1.0  # metres per design unit: the SI legs stay exactly of zero length
    zero = np.all(leg_vectors(design, pose)[ACTUATOR_LEGS] == 0.0, axis=1)
    mp = MassProperties.of_design(design, 50.0, length_unit=unit)
    motion = quintic(pose, design.reset_pose, 1.0, 11)
    twists = np.zeros((2, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, rates, _ = actuator_motion(
            design, np.stack([pose, design.reset_pose]), twists, twists, unit
        )
        if zero[3:].any():  # no direction for a piston leg: J_x is not finite
            with pytest.raises(ValueError, match="singular pose at t = 0 s"):
                inverse_dynamics(design, mp, motion, unit, method=method)
            with pytest.raises(np.linalg.LinAlgError):
                holding_efforts(design, mp, pose, length_unit=unit)
    # The rate of an actuator whose leg has zero length is undefined, the others are not.
    assert np.isnan(rates[0, zero]).all() and np.isfinite(rates[0, ~zero]).all()
    assert np.isfinite(rates[1]).all()
