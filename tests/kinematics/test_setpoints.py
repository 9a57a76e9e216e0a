"""Setpoints at a fixed rate: exact resampling of quintic moves, rates against differences."""

import numpy as np
import pytest
from support import DEFAULT, perturbed

from hybridpm import inverse_kinematics
from hybridpm.kinematics import trajectory as tr
from hybridpm.kinematics.setpoints import grid, hermite, platform_motion, setpoints
from hybridpm.model.toolframe import ToolFrame, platform_from_commands

GOAL = DEFAULT.reset_pose + [100.0, -50.0, 150.0, 0.05, -0.04, 0.2]


def test_hermite_reproduces_a_quintic_move_between_its_samples():
    coarse = tr.quintic(DEFAULT.reset_pose, GOAL, 2.0, 5)
    t = np.linspace(0.0, 2.0, 77)
    fine = tr.quintic(DEFAULT.reset_pose, GOAL, 2.0, 77)
    got = hermite(coarse, t)
    np.testing.assert_allclose(got.poses, fine.poses, atol=1e-9)
    np.testing.assert_allclose(got.pose_rates, fine.pose_rates, atol=1e-9)
    np.testing.assert_allclose(got.pose_accelerations, fine.pose_accelerations, atol=1e-8)


def test_grid_is_one_period_apart_and_holds_the_end():
    traj = tr.quintic(DEFAULT.reset_pose, GOAL, 1.0005, 50)
    t = grid(traj, 1000.0)
    assert t.size == 1002 and np.allclose(np.diff(t), 1e-3) and t[-1] >= 1.0005
    sp = setpoints(DEFAULT, traj, 1000.0)
    np.testing.assert_allclose(sp.poses[-1], GOAL, atol=1e-12)
    assert np.all(sp.velocities[-1] == 0)
    with pytest.raises(ValueError, match="rate must be a positive"):
        grid(traj, 0.0)
    with pytest.raises(ValueError, match="at most"):
        grid(traj, 1e9)
    with pytest.raises(ValueError, match="at most 1,000,000 setpoints"):
        grid(traj, 1e308)  # once an OverflowError


@pytest.mark.parametrize(
    "tool", [None, ToolFrame((20.0, 10.0, 300.0), (0.1, 0.2, -0.3), (0.0, 5.0, -40.0))]
)
def test_setpoints_are_the_ik_and_their_rates_its_derivative(tool):
    design = perturbed(DEFAULT, 4)
    traj = tr.circle(DEFAULT.reset_pose + [0, 0, 0, 0.05, 0, 0.1], 150.0, 2.0, 201)
    sp = setpoints(design, traj, 500.0, tool)
    commands = hermite(traj, sp.times[sp.times <= traj.times[-1]]).poses
    platform = commands if tool is None else platform_from_commands(tool, commands)
    np.testing.assert_allclose(
        sp.positions[: len(commands)], inverse_kinematics(design, platform), atol=1e-9
    )
    # Rates against central differences of the positions.
    dt = sp.times[1] - sp.times[0]
    fd = (sp.positions[2:-2] - sp.positions[:-4]) / (2 * dt)
    np.testing.assert_allclose(sp.velocities[1:-3], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


def test_platform_motion_with_a_tool_matches_differences_of_the_poses():
    tool = ToolFrame((20.0, 10.0, 300.0), (0.1, 0.2, -0.3), (0.0, 5.0, -40.0))
    traj = tr.sine(DEFAULT.reset_pose, "pitch", 0.2, 0.5, 2.0, 401)
    poses, twists = platform_motion(traj.poses, traj.pose_rates, tool)
    h = traj.times[1] - traj.times[0]
    velocity = (poses[2:, :3] - poses[:-2, :3]) / (2 * h)
    np.testing.assert_allclose(twists[1:-1, :3], velocity, atol=1e-3 * np.abs(velocity).max())
