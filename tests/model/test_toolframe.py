"""Tool frame and pivot point: rotations about the pivot keep it fixed; conversions invert."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hybridpm.model.pose import rotation_matrix
from hybridpm.model.toolframe import (
    ToolFrame,
    commands_from_platform,
    pivot_position,
    platform_from_commands,
    tool_poses,
)


def _frame(seed: int) -> ToolFrame:
    rng = np.random.default_rng(seed)
    return ToolFrame(rng.normal(0, 200, 3), rng.uniform(-1, 1, 3), rng.normal(0, 100, 3))


def _commands(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed + 1)
    out = rng.uniform(-1, 1, (n, 6))
    out[:, :3] *= 500
    out[:, 2] += 2000
    return out


def _matrix(pose) -> np.ndarray:
    """4x4 transform of a pose, through scipy's rotations (an independent route)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("ZYX", pose[[5, 4, 3]]).as_matrix()
    T[:3, 3] = pose[:3]
    return T


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_rotations_about_the_pivot_keep_it_fixed(seed):
    tool = _frame(seed)
    commands = _commands(seed, 64)
    commands[:, :3] = commands[0, :3]  # one position, many orientations
    pivots = pivot_position(tool, platform_from_commands(tool, commands))
    np.testing.assert_allclose(
        pivots, np.broadcast_to(commands[0, :3] + tool.pivot, pivots.shape), rtol=0, atol=1e-9
    )


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_conversions_match_homogeneous_transforms_and_invert(seed):
    tool = _frame(seed)
    commands = _commands(seed, 16)
    platform = platform_from_commands(tool, commands)
    placement = _matrix(tool.placement)
    c = np.eye(4)
    c[:3, 3] = tool.pivot
    for cmd, plat in zip(commands, platform, strict=True):
        turned = np.eye(4)
        turned[:3, :3] = _matrix(cmd)[:3, :3]
        shift = np.eye(4)
        shift[:3, 3] = cmd[:3]
        expected_tool = shift @ c @ turned @ np.linalg.inv(c)
        np.testing.assert_allclose(_matrix(plat) @ placement, expected_tool, atol=1e-9)
    back = commands_from_platform(tool, platform)
    np.testing.assert_allclose(back[:, :3], commands[:, :3], atol=1e-9)
    np.testing.assert_allclose(rotation_matrix(back), rotation_matrix(commands), atol=1e-12)
    np.testing.assert_allclose(
        rotation_matrix(tool_poses(tool, platform)), rotation_matrix(commands), atol=1e-12
    )


def test_the_default_tool_leaves_poses_alone_and_single_poses_work():
    tool = ToolFrame()
    commands = _commands(0, 5)
    assert tool.is_identity
    np.testing.assert_allclose(platform_from_commands(tool, commands), commands, atol=1e-12)
    one = platform_from_commands(_frame(1), commands[0])
    assert one.shape == (6,)
    frame = ToolFrame.from_display([0, 0, 100, 90, 0, 0], [1, 2, 3])
    assert frame.orientation == (np.pi / 2, 0.0, 0.0) and frame.pivot == (1.0, 2.0, 3.0)
    np.testing.assert_allclose(frame.to_display(), [0, 0, 100, 90, 0, 0])
    assert ToolFrame.from_dict(frame.as_dict()) == frame


@pytest.mark.parametrize(
    "make, needle",
    [
        (lambda: ToolFrame(tcp=(1, 2)), "tcp must be 3"),
        (lambda: ToolFrame(pivot=(0, 0, np.nan)), "pivot must be 3 finite"),
        (lambda: ToolFrame.from_display([1, 2, 3]), "tool must be 6"),
        (
            lambda: ToolFrame.from_dict({"tcp": [0, 0, 0], "rot": [0, 0, 0]}),
            "unknown tool field 'rot'",
        ),
    ],
)
def test_bad_tool_frames_name_the_field(make, needle):
    with pytest.raises(ValueError, match=needle):
        make()
