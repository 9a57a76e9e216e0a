"""Trajectories: derivatives against finite differences, twists against rotation matrices."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from support import DEFAULT, random_poses

from hybridpm.kinematics.trajectory import (
    MAX_SAMPLES,
    Trajectory,
    circle,
    from_samples,
    hermite,
    hold,
    quintic,
    sine,
)
from hybridpm.model.pose import rotation_matrix


def _central(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Central differences at the interior samples of an evenly sampled series."""
    return (values[2:] - values[:-2]) / (t[2] - t[0])


def _check_derivatives(traj: Trajectory, rtol: float) -> None:
    t = traj.times
    for series, rate in ((traj.poses, traj.pose_rates), (traj.pose_rates, traj.pose_accelerations)):
        scale = np.max(np.abs(rate), axis=0) + 1e-12
        err = np.abs(_central(series, t) - rate[1:-1]) / scale
        assert np.max(err) < rtol


def _twist_by_differences(traj: Trajectory) -> np.ndarray:
    """(v, omega) from positions and from R(t+h) R(t-h)^T at the interior samples."""
    R = rotation_matrix(traj.poses)
    dt = traj.times[2] - traj.times[0]
    turn = Rotation.from_matrix(R[2:] @ np.swapaxes(R[:-2], 1, 2)).as_rotvec() / dt
    return np.concatenate([_central(traj.poses[:, :3], traj.times), turn], axis=1)


@st.composite
def pose_pairs(draw):
    seed = draw(st.integers(0, 2**31))
    a, b = random_poses(DEFAULT, 2, seed)
    return a, b


@settings(max_examples=25, deadline=None)
@given(pose_pairs(), st.floats(0.5, 5.0))
def test_quintic_is_rest_to_rest_with_consistent_derivatives(pair, duration):
    start, goal = pair
    traj = quintic(start, goal, duration, 4001)
    np.testing.assert_allclose(traj.poses[0], start, atol=1e-12)
    np.testing.assert_allclose(traj.poses[-1], goal, atol=1e-9)
    for arr in (traj.pose_rates, traj.pose_accelerations):
        np.testing.assert_allclose(arr[[0, -1]], 0, atol=1e-9)
    # Peak speed of the quintic profile is 15/8 of the mean speed.
    np.testing.assert_allclose(
        np.max(np.abs(traj.pose_rates), axis=0), 1.875 * np.abs(goal - start) / duration, rtol=1e-6
    )
    _check_derivatives(traj, 1e-5)
    tw = traj.twists
    np.testing.assert_allclose(
        _twist_by_differences(traj), tw[1:-1], atol=1e-5 * np.max(np.abs(tw))
    )
    dtw = traj.twist_rates
    np.testing.assert_allclose(_central(tw, traj.times), dtw[1:-1], atol=1e-5 * np.max(np.abs(dtw)))


def test_circle_keeps_its_radius_and_speed():
    center = DEFAULT.reset_pose + np.array([10.0, -20.0, 0.0, 0.1, -0.05, 0.3])
    traj = circle(center, 150.0, 2.0, 2001, turns=1.5)
    assert traj.times[-1] == pytest.approx(3.0)
    offset = traj.poses[:, :3] - center[:3]
    np.testing.assert_allclose(np.linalg.norm(offset[:, :2], axis=1), 150.0)
    np.testing.assert_allclose(offset[:, 2], 0.0)
    np.testing.assert_allclose(traj.poses[:, 3:], np.tile(center[3:], (len(traj), 1)))
    np.testing.assert_allclose(np.linalg.norm(traj.pose_rates[:, :3], axis=1), 150.0 * np.pi)
    np.testing.assert_allclose(traj.poses[0, :3], center[:3] + [150.0, 0.0, 0.0])
    np.testing.assert_allclose(traj.poses[-1, :2], center[:2] - [150.0, 0.0], atol=1e-9)
    _check_derivatives(traj, 1e-5)
    np.testing.assert_allclose(traj.twist_rates[:, 3:], 0.0)


@pytest.mark.parametrize("coordinate", ["x", "y", "z", "roll", "pitch", "yaw", 4])
def test_sine_moves_one_coordinate(coordinate):
    center = DEFAULT.reset_pose + np.array([0.0, 0.0, 0.0, 0.1, 0.2, 0.3])
    amplitude = 0.2 if coordinate in ("roll", "pitch", "yaw", 4) else 100.0
    traj = sine(center, coordinate, amplitude, 1.5, 2.0, 4001)
    index = (
        ["x", "y", "z", "roll", "pitch", "yaw"].index(coordinate)
        if isinstance(coordinate, str)
        else coordinate
    )
    moved = traj.poses - center
    assert np.max(np.abs(moved[:, index])) == pytest.approx(amplitude, rel=1e-6)
    np.testing.assert_allclose(np.delete(moved, index, axis=1), 0.0)
    _check_derivatives(traj, 1e-5)
    tw = traj.twists
    np.testing.assert_allclose(
        _twist_by_differences(traj), tw[1:-1], atol=1e-5 * np.max(np.abs(tw))
    )
    np.testing.assert_allclose(
        _central(tw, traj.times),
        traj.twist_rates[1:-1],
        atol=1e-5 * np.max(np.abs(traj.twist_rates)),
    )


def test_hold_is_at_rest():
    traj = hold(DEFAULT.reset_pose, 2.0, 5)
    np.testing.assert_allclose(traj.poses, np.tile(DEFAULT.reset_pose, (5, 1)))
    assert not traj.twists.any() and not traj.twist_rates.any()


def test_from_samples_is_exact_for_cubic_motion_and_resamples():
    t = np.sort(np.random.default_rng(3).uniform(0, 2, 40))
    coef = np.random.default_rng(4).normal(size=(4, 6))
    poly = [np.polynomial.Polynomial(coef[:, k]) for k in range(6)]
    poses = np.stack([p(t) for p in poly], axis=1) * 0.1 + DEFAULT.reset_pose
    traj = from_samples(t, poses)
    np.testing.assert_allclose(traj.poses, poses, atol=1e-12)
    np.testing.assert_allclose(
        traj.pose_rates, np.stack([p.deriv()(t) for p in poly], axis=1) * 0.1, atol=1e-9
    )
    np.testing.assert_allclose(
        traj.pose_accelerations, np.stack([p.deriv(2)(t) for p in poly], axis=1) * 0.1, atol=1e-8
    )
    resampled = from_samples(t, poses, samples=11)
    np.testing.assert_allclose(resampled.times, np.linspace(t[0], t[-1], 11))
    expect = np.stack([p(resampled.times) for p in poly], axis=1) * 0.1 + DEFAULT.reset_pose
    np.testing.assert_allclose(resampled.poses, expect, atol=1e-10)


def test_from_samples_drops_a_repeated_sample():
    t = np.array([0.0, 0.5, 0.5, 1.0, 1.5])
    poses = np.tile(DEFAULT.reset_pose, (5, 1))
    poses[:, 0] = [0.0, 10.0, 10.0, 20.0, 30.0]
    traj = from_samples(t, poses)
    np.testing.assert_allclose(traj.times, [0.0, 0.5, 1.0, 1.5])
    np.testing.assert_allclose(traj.pose_rates[:, 0], 20.0)


def test_from_samples_unwraps_angles_across_pi():
    t = np.linspace(0, 1, 50)
    yaw = 3.0 + 0.5 * t  # crosses pi
    poses = np.tile(DEFAULT.reset_pose, (50, 1))
    poses[:, 5] = (yaw + np.pi) % (2 * np.pi) - np.pi
    traj = from_samples(t, poses)
    np.testing.assert_allclose(traj.poses[:, 5], yaw, atol=1e-12)
    np.testing.assert_allclose(traj.pose_rates[:, 5], 0.5, atol=1e-9)


def test_bad_input_is_rejected_with_a_clear_message():
    home = DEFAULT.reset_pose
    with pytest.raises(
        ValueError, match="times must not decrease: sample 2 at 0.5 s follows 1.0 s"
    ):
        from_samples([0.0, 1.0, 0.5], np.tile(home, (3, 1)))
    with pytest.raises(
        ValueError, match="samples 1 and 2 hold different poses at the same time 1.0 s"
    ):
        from_samples([0.0, 1.0, 1.0], np.stack([home, home, home + 1]))
    with pytest.raises(ValueError, match="at least 2 distinct times"):
        from_samples([1.0, 1.0], np.stack([home, home]))
    with pytest.raises(ValueError, match="poses must be finite with shape"):
        from_samples([0.0, 1.0], np.zeros((2, 5)))
    with pytest.raises(ValueError, match="duration must be positive"):
        quintic(home, home, -1.0)
    with pytest.raises(ValueError, match="samples must be an integer from 2 to 100,000"):
        quintic(home, home, 1.0, 1)
    with pytest.raises(ValueError, match="samples must be an integer from 2 to 100,000"):
        quintic(home, home, 1.0, MAX_SAMPLES + 1)
    with pytest.raises(ValueError, match="longer than the 100,000"):
        from_samples(np.arange(MAX_SAMPLES + 1.0), np.tile(home, (MAX_SAMPLES + 1, 1)))
    with pytest.raises(ValueError, match="radius must be positive"):
        circle(home, 0.0, 1.0)
    with pytest.raises(ValueError, match="unknown coordinate 'w'"):
        sine(home, "w", 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="frequency must be positive"):
        sine(home, "x", 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="goal must be 6 finite numbers"):
        quintic(home, [0, 0, np.nan, 0, 0, 0], 1.0)
    with pytest.raises(ValueError, match="pose_rates must be finite with shape"):
        Trajectory([0.0, 1.0], np.zeros((2, 6)), np.zeros((3, 6)), np.zeros((2, 6)))


def test_hermite_interpolation_is_exact_for_cubics_and_fourth_order_otherwise():
    rng = np.random.default_rng(3)
    coef = rng.normal(size=(4, 2))
    times = np.sort(rng.uniform(0.0, 2.0, 9))
    at = np.linspace(times[0], times[-1], 101)

    def cubic(t):
        return np.polyval(coef[:, 0], t), np.polyval(coef[:, 1], t)

    def cubic_rate(t):
        return np.polyval(np.polyder(coef[:, 0]), t), np.polyval(np.polyder(coef[:, 1]), t)

    values, rates = hermite(
        times, np.column_stack(cubic(times)), np.column_stack(cubic_rate(times)), at
    )
    np.testing.assert_allclose(values, np.column_stack(cubic(at)), atol=1e-12)
    np.testing.assert_allclose(rates, np.column_stack(cubic_rate(at)), atol=1e-11)
    errors = []
    for n in (11, 21):
        t = np.linspace(0.0, 2.0, n)
        v, _ = hermite(t, np.sin(t)[:, None], np.cos(t)[:, None], at)
        errors.append(np.abs(v[:, 0] - np.sin(at)).max())
    assert errors[0] / errors[1] > 12  # halving the spacing: about 16 times smaller
