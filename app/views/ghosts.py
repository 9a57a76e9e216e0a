"""Translucent "ghost" platforms: the other assembly modes of the current actuator inputs."""

from __future__ import annotations

import numpy as np
import viser

from hybridpm import Design, quaternion
from hybridpm.model import meshes
from hybridpm.model.pose import platform_anchors

#: Colours of successive ghosts (cycled).
GHOST_COLORS = ((168, 85, 247), (14, 165, 233), (236, 72, 153), (234, 179, 8), (20, 184, 166))
GHOST_OPACITY = 0.35


class GhostPlatforms:
    """Scene nodes of ghost platforms: the plate, its legs as thin lines and a label each.

    Node names: ``/ghosts/mode{i}`` (a frame at the ghost's pose, holding ``plate``),
    ``/ghosts/legs{i}`` and ``/ghosts/label{i}``, for i = 1, 2, ...
    """

    def __init__(self, scene: viser.SceneApi):
        self.scene = scene
        self.poses = np.zeros((0, 6))
        self._handles: list = []

    @property
    def count(self) -> int:
        """Number of ghosts shown."""
        return len(self.poses)

    @property
    def frames(self) -> list:
        """The frame handle of every ghost, in order (their position and wxyz give the pose)."""
        return self._handles[0::3]

    def show(self, design: Design, poses: np.ndarray) -> None:
        """Draw one ghost per pose (M, 6) in radians, replacing the ghosts shown before."""
        self.clear()
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        plate = meshes.platform_plate(design)
        anchors = platform_anchors(design.platform_points, poses)
        for i, (pose, tops) in enumerate(zip(poses, anchors, strict=True), start=1):
            color = GHOST_COLORS[(i - 1) % len(GHOST_COLORS)]
            frame = self.scene.add_frame(
                f"/ghosts/mode{i}", show_axes=False, position=pose[:3], wxyz=quaternion(pose)
            )
            # A child of the frame: removed with it.
            self.scene.add_mesh_simple(
                f"/ghosts/mode{i}/plate",
                plate.vertices,
                plate.faces,
                color=color,
                opacity=GHOST_OPACITY,
                side="double",
                cast_shadow=False,
                receive_shadow=False,
            )
            legs = self.scene.add_line_segments(
                f"/ghosts/legs{i}",
                np.stack([design.base_points, tops], axis=1),
                color,
                thickness=2.0,
                thickness_units="screen",
            )
            label = self.scene.add_label(f"/ghosts/label{i}", f"mode {i + 1}", position=pose[:3])
            self._handles += [frame, legs, label]
        self.poses = poses.copy()

    def clear(self) -> None:
        """Remove every ghost."""
        for handle in self._handles:
            handle.remove()
        self._handles = []
        self.poses = np.zeros((0, 6))
