"""Actuator setpoints of a motion at a fixed rate, for a drive controller.

A :class:`~hybridpm.kinematics.trajectory.Trajectory` is resampled at t0 + k / rate by
quintic Hermite interpolation of every pose coordinate between its samples (the pose, its
rate and its acceleration at both ends: exact for the quintic moves, O(h^6) for smooth
motions); the grid runs to the first period at or after the end, holding the final pose
there.  Poses may be commands in a tool frame (:mod:`hybridpm.model.toolframe`); the
setpoints are the actuator readings of the platform poses (inverse kinematics, offsets
included) and their rates (J^-1 times the platform twist).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.design import Design
from ..model.toolframe import ToolFrame, platform_from_commands, platform_twists
from .inverse import inverse_kinematics
from .jacobian import inverse_velocity, twist_from_pose_rate
from .trajectory import Trajectory

#: Most setpoints one call makes (a clean error instead of a MemoryError): checking and
#: writing a million takes about 1.7 GB and 100 s.
MAX_SETPOINTS = 1_000_000


def hermite(trajectory: Trajectory, times) -> Trajectory:
    """The trajectory at ``times`` (inside its span), by quintic Hermite interpolation."""
    t = np.asarray(times, dtype=float)
    tt = trajectory.times
    if t.ndim != 1 or t.size == 0 or t[0] < tt[0] or t[-1] > tt[-1] or np.any(np.diff(t) <= 0):
        raise ValueError("times must increase strictly within the trajectory's span")
    if tt.size == 1:
        raise ValueError("a trajectory of one sample cannot be resampled")
    i = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, tt.size - 2)
    h = (tt[i + 1] - tt[i])[:, None]
    s = (t - tt[i])[:, None] / h
    p0, p1 = trajectory.poses[i], trajectory.poses[i + 1]
    v0, v1 = trajectory.pose_rates[i] * h, trajectory.pose_rates[i + 1] * h
    a0, a1 = trajectory.pose_accelerations[i] * h**2, trajectory.pose_accelerations[i + 1] * h**2
    dp = p1 - p0
    c = [
        p0,
        v0,
        a0 / 2,
        10 * dp - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1,
        -15 * dp + 8 * v0 + 7 * v1 + 1.5 * a0 - a1,
        6 * dp - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1,
    ]
    pos = c[5]
    vel = 5 * c[5]
    acc = 20 * c[5]
    for k in (4, 3, 2, 1, 0):  # Horner for p, p' and p''
        pos = pos * s + c[k]
        if k >= 1:
            vel = vel * s + k * c[k]
        if k >= 2:
            acc = acc * s + k * (k - 1) * c[k]
    return Trajectory(t, pos, vel / h, acc / h**2)


def grid(trajectory: Trajectory, rate: float) -> np.ndarray:
    """Times t0 + k / rate from the start to the first period at or after the end."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    t0, t1 = float(trajectory.times[0]), float(trajectory.times[-1])
    periods = (t1 - t0) * rate
    if not periods <= MAX_SETPOINTS - 1:  # also an infinite product of a huge rate
        raise ValueError(
            f"{t1 - t0:.6g} s at {rate:g} Hz: at most {MAX_SETPOINTS:,} setpoints are allowed"
        )
    count = math.ceil(periods - 1e-9) + 1
    return t0 + np.arange(count) / rate


@dataclass(frozen=True)
class Setpoints:
    """Actuator setpoints at a fixed rate.

    Attributes
    ----------
    times : array (N,)
        Seconds, from the trajectory's start, one period apart.
    positions, velocities : arrays (N, 6)
        Readings (motors in radians, pistons in length) and their rates per second.
    poses, twists : arrays (N, 6)
        The platform poses they put the machine at and the platform twists (v, omega).
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    poses: np.ndarray
    twists: np.ndarray


def setpoints(
    design: Design, trajectory: Trajectory, rate: float, tool: ToolFrame | None = None
) -> Setpoints:
    """The setpoints of ``trajectory`` at ``rate`` Hz; with ``tool`` its poses are commands.

    After the end the final pose is held (zero rates) up to the last period.
    """
    t = grid(trajectory, rate)
    inside = t <= trajectory.times[-1]
    moving = hermite(trajectory, t[inside])
    commands = np.concatenate([moving.poses, np.repeat(trajectory.poses[-1:], (~inside).sum(), 0)])
    rates = np.concatenate([moving.pose_rates, np.zeros(((~inside).sum(), 6))])
    poses, twists = platform_motion(commands, rates, tool)
    return Setpoints(
        t, inverse_kinematics(design, poses), inverse_velocity(design, poses, twists), poses, twists
    )


def platform_motion(poses, pose_rates, tool: ToolFrame | None = None):
    """Platform poses and twists (N, 6) of poses and pose rates (N, 6): platform poses, or
    commands in ``tool``."""
    if tool is None:
        return np.asarray(poses, dtype=float), twist_from_pose_rate(poses, pose_rates)
    return (
        platform_from_commands(tool, poses).reshape(-1, 6),
        platform_twists(tool, poses, pose_rates).reshape(-1, 6),
    )
