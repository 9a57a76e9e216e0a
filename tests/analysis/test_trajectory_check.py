"""Checking a motion before it runs: the first bad sample and why."""

import math

import numpy as np
from support import DEFAULT

from hybridpm import inverse_kinematics
from hybridpm.analysis.limits import check_limits
from hybridpm.analysis.trajectory_check import check_trajectory
from hybridpm.kinematics import trajectory as tr

# Wide passive ranges: a motion can then reach a singularity inside the limits.
LOOSE = DEFAULT.with_changes(
    ujoint_range=(0.01, math.pi - 0.01),
    sphere_cone=math.pi,
    piston_range=(10.0, 6000.0),
    leg_length_range=(10.0, 6000.0),
    motor_range=(0.01, math.pi - 0.01),
)


def test_a_good_motion_passes_and_a_bad_one_names_its_first_sample():
    good = tr.circle(DEFAULT.reset_pose, 200.0, 2.0, 101)
    check = check_trajectory(DEFAULT, good.times, good.poses)
    assert check.ok and check.first_bad is None and 0.1 < check.min_conditioning < 1
    bad = tr.quintic(DEFAULT.reset_pose, DEFAULT.reset_pose + [0, 0, 1400, 0, 0, 0], 2.0, 101)
    check = check_trajectory(DEFAULT, bad.times, bad.poses)
    first = int(np.argmin(check_limits(DEFAULT, bad.poses).ok))
    assert not check.ok and check.first_bad == first and check.time == bad.times[first]
    assert any(r.startswith("Piston 1:") for r in check.reasons)


def test_a_singularity_crossed_between_two_samples_is_found():
    poses = np.tile(LOOSE.reset_pose, (2, 1))
    poses[:, 4] = [1.13, 1.15]  # det J_x changes sign near pitch 1.14 rad
    check = check_trajectory(LOOSE, [0.0, 0.1], poses, leg_radius=0.0, min_conditioning=0.0)
    assert not check.ok and check.first_bad == 1
    assert check.reasons == ["crosses a singularity between t = 0 s and t = 0.1 s"]
    near = check_trajectory(LOOSE, [0.0], poses[:1], leg_radius=0.0, min_conditioning=0.5)
    assert "near a singularity" in near.reasons[0]


def test_speed_limits_use_the_actuator_rates():
    motion = tr.sine(DEFAULT.reset_pose, "z", 200.0, 1.0, 1.0, 1001)
    pistons = inverse_kinematics(DEFAULT, motion.poses)[:, 3:]
    peak = np.max(np.abs(np.diff(pistons, axis=0)) / np.diff(motion.times)[:, None])
    under = check_trajectory(
        DEFAULT, motion.times, motion.poses, twists=motion.twists, max_piston_speed=1.01 * peak
    )
    over = check_trajectory(
        DEFAULT, motion.times, motion.poses, twists=motion.twists, max_piston_speed=0.5 * peak
    )
    assert under.ok and not over.ok
    assert "Piston" in over.reasons[0] and f"above the maximum {0.5 * peak:.4g}" in over.reasons[0]
