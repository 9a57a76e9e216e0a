"""Tool frame and pivot point, as hexapod controllers have them.

A :class:`ToolFrame` puts a tool centre point (TCP) and a tool orientation on the platform,
and a pivot point for rotations.  Three kinds of pose appear:

- the *platform pose* (x, y, z, roll, pitch, yaw) of the platform frame in the base frame,
  the pose of every other core function;
- the *tool pose*: the pose of the tool frame, X_tool = X_platform T, with T the tool's
  placement on the platform (``tcp`` in the platform frame, ``orientation`` roll, pitch,
  yaw relative to the platform);
- the *command* (x, y, z, roll, pitch, yaw) that a user or a trajectory gives: the tool is
  turned by R(roll, pitch, yaw) about the pivot point and moved by (x, y, z), that is
  X_tool = Trans(x, y, z) Trans(c) Rot(roll, pitch, yaw) Trans(-c) with c the ``pivot`` in
  the tool frame.  The pivot then sits at (x, y, z) + c in the base frame whatever the
  orientation: rotations about the pivot keep it fixed.  With the pivot at the TCP (the
  default) the command is the tool pose itself.

The default ToolFrame (everything zero) makes every command a platform pose.  Batched over
poses (N, 6); lengths in the design unit, angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .pose import as_batch, euler_from_matrix, euler_rate_matrix, rotation_matrix


def _triple(name: str, value) -> tuple[float, float, float]:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers, got {value!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class ToolFrame:
    """A tool on the platform and a pivot point for rotations.

    Parameters
    ----------
    tcp : (3,)
        Tool centre point in the platform frame (design unit).
    orientation : (3,)
        Roll, pitch, yaw (radians) of the tool frame relative to the platform frame.
    pivot : (3,)
        Pivot point of rotation commands, in the tool frame (design unit); (0, 0, 0) turns
        about the TCP.
    """

    tcp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("tcp", "orientation", "pivot"):
            object.__setattr__(self, name, _triple(name, getattr(self, name)))

    @property
    def is_identity(self) -> bool:
        """True when commands are platform poses (no tool, pivot at the platform origin)."""
        return self.tcp == self.orientation == self.pivot == (0.0, 0.0, 0.0)

    @property
    def placement(self) -> np.ndarray:
        """The tool's placement on the platform as a pose (6,): tcp, then orientation."""
        return np.array(self.tcp + self.orientation)

    def as_dict(self) -> dict:
        """The three triples as lists (for JSON; orientation in radians)."""
        return {
            "tcp": list(self.tcp),
            "orientation": list(self.orientation),
            "pivot": list(self.pivot),
        }

    @classmethod
    def from_dict(cls, data: dict) -> ToolFrame:
        """The tool frame of :meth:`as_dict` (missing triples are zero)."""
        if not isinstance(data, dict):
            raise ValueError(
                f"a tool frame is an object with tcp, orientation, pivot, got {data!r}"
            )
        unknown = sorted(set(data) - {"tcp", "orientation", "pivot"})
        if unknown:
            raise ValueError(f"unknown tool field {unknown[0]!r}; use tcp, orientation, pivot")
        return cls(**data)

    @classmethod
    def from_display(cls, tool=None, pivot=None) -> ToolFrame:
        """From X Y Z ROLL PITCH YAW (design unit, degrees) and X Y Z, either optional."""
        tcp, orientation = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        if tool is not None:
            values = np.array(tool, dtype=float)
            if values.shape != (6,):
                raise ValueError(f"tool must be 6 numbers X Y Z ROLL PITCH YAW, got {tool!r}")
            tcp, orientation = values[:3], np.radians(values[3:])
        return cls(tcp, orientation, (0.0, 0.0, 0.0) if pivot is None else pivot)

    def to_display(self) -> list[float]:
        """The tool as X Y Z ROLL PITCH YAW (design unit, degrees)."""
        return list(self.tcp) + [math.degrees(a) for a in self.orientation]


def tool_poses(tool: ToolFrame, platform_poses) -> np.ndarray:
    """Poses of the tool frame for platform poses (6,) or (N, 6)."""
    arr, single = as_batch(platform_poses, 6)
    R = rotation_matrix(arr)
    R_tool = R @ rotation_matrix(tool.placement)
    out = np.concatenate(
        [arr[:, :3] + R @ np.array(tool.tcp), euler_from_matrix(R_tool) + 0.0], axis=1
    )
    return out[0] if single else out


def commands_from_platform(tool: ToolFrame, platform_poses) -> np.ndarray:
    """Commands (see the module docstring) that put the platform at poses (6,) or (N, 6)."""
    arr, single = as_batch(platform_poses, 6)
    R = rotation_matrix(arr)
    R_tool = R @ rotation_matrix(tool.placement)
    c = np.array(tool.pivot)
    position = arr[:, :3] + R @ np.array(tool.tcp) + R_tool @ c - c
    out = np.concatenate([position, euler_from_matrix(R_tool) + 0.0], axis=1)
    return out[0] if single else out


def platform_from_commands(tool: ToolFrame, commands) -> np.ndarray:
    """Platform poses (6,) or (N, 6) for commands (6,) or (N, 6) (the module docstring)."""
    arr, single = as_batch(commands, 6, "commands")
    R_tool = rotation_matrix(arr)
    placement = rotation_matrix(tool.placement)
    R = R_tool @ placement.T
    c = np.array(tool.pivot)
    tool_origin = arr[:, :3] + c - R_tool @ c
    out = np.concatenate([tool_origin - R @ np.array(tool.tcp), euler_from_matrix(R) + 0.0], axis=1)
    return out[0] if single else out


def pivot_position(tool: ToolFrame, platform_poses) -> np.ndarray:
    """The pivot point in the base frame at platform poses, (3,) or (N, 3)."""
    arr, single = as_batch(platform_poses, 6)
    R = rotation_matrix(arr)
    R_tool = R @ rotation_matrix(tool.placement)
    out = arr[:, :3] + R @ np.array(tool.tcp) + R_tool @ np.array(tool.pivot)
    return out[0] if single else out


def platform_twists(tool: ToolFrame, commands, command_rates) -> np.ndarray:
    """Platform twists (v, omega) (N, 6) for commands (N, 6) moving at ``command_rates``
    (x', y', z', roll', pitch', yaw') (N, 6).

    The tool and the platform turn together (omega = E(command) angle rates); the tool
    origin moves at (x', y', z') - omega x R_tool c and the platform origin at that less
    omega x R tcp.
    """
    arr, single = as_batch(commands, 6, "commands")
    rates, _ = as_batch(command_rates, 6, "command_rates")
    omega = np.einsum("nij,nj->ni", euler_rate_matrix(arr), rates[:, 3:])
    R_tool = rotation_matrix(arr)
    R = R_tool @ rotation_matrix(tool.placement).T
    arm = R_tool @ np.array(tool.pivot) + R @ np.array(tool.tcp)
    out = np.concatenate([rates[:, :3] - np.cross(omega, arm), omega], axis=1)
    return out[0] if single else out
