"""The motions a player moves the platform along, as functions of time.

A player asks for the pose at the time its frame runs (see :class:`app.jobs.Player`), so a
motion here only has to answer :meth:`pose_at`; a busy machine shows fewer frames of the
same motion.
"""

from __future__ import annotations

import numpy as np

from hybridpm.io.ikd import IKDData
from hybridpm.kinematics.motion import quintic_blend, random_segment, safe_poses
from hybridpm.model.design import Design
from hybridpm.optimize import Task

#: Samples per second of the demonstration's segments.
DEMO_RATE = 30.0
#: Seconds of the walk back into the workspace when a demonstration starts outside it.
RETURN_SECONDS = 2.0
#: Segments that may fail in a row (no safe target found) before the demonstration gives up.
MAX_FAILED_SEGMENTS = 3
#: Seconds each untimed pose of a design task is shown in its replay, and the most an
#: untimed part (a pose list, a workspace grid) takes: more poses are shown faster.
TASK_POSE_SECONDS = 0.25
TASK_PART_SECONDS = 15.0


class DemoStuck(Exception):
    """The demonstration cannot go on from where it is; the message says why."""


class DemoMotion:
    """Smooth random motion through reachable, well-conditioned poses, without end.

    Segments come from :func:`hybridpm.kinematics.motion.random_segment`, each checked at
    every sample.  Started outside the limits (say after a construction change), it first
    walks back to the reset pose; if that is not safe either, or no segment can be found,
    :meth:`pose_at` raises :class:`DemoStuck`.
    """

    def __init__(self, design: Design, start: np.ndarray, rng: np.random.Generator):
        self.design = design
        self._rng = rng
        self._failures = 0
        self.returning = not safe_poses(design, np.asarray(start, dtype=float)[None])[0]
        if self.returning:
            goal = design.reset_pose
            if not safe_poses(design, goal[None])[0]:
                raise DemoStuck(
                    "the reset pose of this construction is not reachable and well-conditioned either"
                )
            n = int(RETURN_SECONDS * DEMO_RATE) + 1
            self._path = start + quintic_blend(n)[:, None] * (goal - start)
        else:
            self._path = np.asarray(start, dtype=float)[None].copy()
        self._t0 = 0.0

    def pose_at(self, t: float) -> np.ndarray:
        """The pose at motion time ``t`` (s, not decreasing between calls)."""
        while True:
            index = int((t - self._t0) * DEMO_RATE)
            if index < len(self._path):
                return self._path[index]
            self._next_segment(self._t0 + (len(self._path) - 1) / DEMO_RATE)

    def _next_segment(self, t_start: float) -> None:
        start = self._path[-1]
        path = random_segment(self.design, start, self._rng, rate=DEMO_RATE)
        if len(path) == 1:
            self._failures += 1
            if self._failures >= MAX_FAILED_SEGMENTS:
                raise DemoStuck("no reachable, well-conditioned motion was found from this pose")
            # Hold the pose for a moment and draw again.
            path = np.repeat(start[None], int(0.2 * DEMO_RATE) + 1, axis=0)
        else:
            self._failures = 0
            self.returning = False
        self._path, self._t0 = path, t_start


class Timeline:
    """Poses shown at given times from 0: ``times`` (M,) and ``poses`` (M, 6)."""

    times: np.ndarray
    poses: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def last(self) -> int:
        return len(self.times) - 1

    def index_at(self, t: float) -> int:
        """The last sample at or before time ``t`` (the first one before 0)."""
        return min(max(int(np.searchsorted(self.times, t, side="right")) - 1, 0), self.last)


class ReplayMotion(Timeline):
    """The samples of an ``.ikd`` file at their recorded times, from 0.

    Attributes
    ----------
    data : IKDData
    name : str
        The file name (as uploaded; shown only as text).
    times : array (M,)
        Seconds from the first sample.
    poses : array (M, 6)
        Platform poses, design length unit and radians (converted from the commands of a
        file recorded in a tool frame).
    """

    def __init__(self, name: str, data: IKDData):
        if len(data.samples) == 0:
            raise ValueError("the file holds no samples")
        self.name, self.data = name, data
        self.times = data.times - data.times[0]
        self.poses = data.platform_poses


class TaskMotion(Timeline):
    """Every pose of a design task in order, on a time line, ending at one chosen pose.

    The timed parts of the task (its trajectory, its recording) keep their own times; the
    other poses (the explicit list, the workspace grid) are shown one after the other,
    :data:`TASK_POSE_SECONDS` each, a part lasting at most :data:`TASK_PART_SECONDS`.

    Attributes
    ----------
    task : hybridpm.optimize.Task
    end : int
        The index into ``task.poses`` shown when the motion is over (a worst pose).
    times : array (N,)
        Seconds from the start at which each task pose is shown.
    poses : array (N, 6)
        The task's poses (mm and radians).
    """

    def __init__(self, task: Task, end: int):
        if not 0 <= end < len(task.poses):
            raise ValueError(f"pose index {end} outside 0..{len(task.poses) - 1}")
        self.task, self.end = task, int(end)
        timed = {m.name: m.trajectory.times for m in task.motions}
        parts, offset = [], 0.0
        for name, start, stop in task.sources:
            n = stop - start
            if name in timed:
                t = timed[name] - timed[name][0]
                step = t[-1] / (n - 1) if n > 1 else TASK_POSE_SECONDS
            else:
                step = min(TASK_POSE_SECONDS, TASK_PART_SECONDS / n)
                t = step * np.arange(n)
            parts.append(offset + t)
            offset += t[-1] + step
        self.times = np.concatenate(parts)
        self.poses = task.poses
