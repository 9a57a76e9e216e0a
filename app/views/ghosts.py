"""Translucent "ghost" platforms: the other assembly modes of the current actuator inputs,
and the commanded platform of a simulation played back."""

from __future__ import annotations

import numpy as np
import viser

from hybridpm import Design, quaternion
from hybridpm.model.pose import platform_anchors

from .parts import design_parts

#: Colours of successive ghosts (cycled).
GHOST_COLORS = ((168, 85, 247), (14, 165, 233), (236, 72, 153), (234, 179, 8), (20, 184, 166))
GHOST_OPACITY = 0.35
#: Colour of the commanded platform of a simulation.
COMMANDED_COLOR = (14, 165, 233)


def _add_ghost(
    scene: viser.SceneApi, names: tuple[str, str, str], design: Design, pose, color, text
):
    """Scene nodes of one ghost at ``pose`` (radians): a frame holding the plate (``plate``),
    the legs as thin lines and a label, named by ``names`` (frame, legs, label)."""
    frame_name, legs_name, label_name = names
    plate = design_parts(design)["plate"]
    frame = scene.add_frame(frame_name, show_axes=False, position=pose[:3], wxyz=quaternion(pose))
    # A child of the frame: removed with it.
    scene.add_mesh_simple(
        f"{frame_name}/plate",
        plate.vertices,
        plate.faces,
        color=color,
        opacity=GHOST_OPACITY,
        side="double",
        cast_shadow=False,
        receive_shadow=False,
    )
    legs = scene.add_line_segments(
        legs_name, _leg_points(design, pose), color, thickness=2.0, thickness_units="screen"
    )
    label = scene.add_label(label_name, text, position=pose[:3])
    return frame, legs, label


def _leg_points(design: Design, pose) -> np.ndarray:
    """Segments (6, 2, 3) from every base joint to its platform anchor at ``pose``."""
    return np.stack([design.base_points, platform_anchors(design.platform_points, pose)], axis=1)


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
        for i, pose in enumerate(poses, start=1):
            color = GHOST_COLORS[(i - 1) % len(GHOST_COLORS)]
            names = (f"/ghosts/mode{i}", f"/ghosts/legs{i}", f"/ghosts/label{i}")
            self._handles += _add_ghost(self.scene, names, design, pose, color, f"mode {i + 1}")
        self.poses = poses.copy()

    def clear(self) -> None:
        """Remove every ghost."""
        for handle in self._handles:
            handle.remove()
        self._handles = []
        self.poses = np.zeros((0, 6))


class MovingGhost:
    """One ghost platform that follows a pose: the commanded platform of a simulation.

    Its nodes (``/simulation/commanded`` holding ``plate``, ``/simulation/commanded_legs``
    and ``/simulation/commanded_label``) are made once per construction and then only moved.

    Attributes
    ----------
    pose : array (6,) or None
        The pose drawn; None while hidden.
    """

    NAMES = ("/simulation/commanded", "/simulation/commanded_legs", "/simulation/commanded_label")

    def __init__(self, scene: viser.SceneApi, text: str = "commanded"):
        self.scene, self.text = scene, text
        self.design: Design | None = None
        self.pose: np.ndarray | None = None
        self._handles: tuple = ()

    @property
    def frame(self):
        """The frame handle (its position and wxyz give the pose), None before the first show."""
        return self._handles[0] if self._handles else None

    @property
    def legs(self):
        """The legs' line-segments handle, None before the first show."""
        return self._handles[1] if self._handles else None

    def show(self, design: Design, pose) -> None:
        """Draw the ghost at ``pose`` (radians) of ``design``."""
        pose = np.asarray(pose, dtype=float)
        if design != self.design:
            self.remove()
            self._handles = _add_ghost(
                self.scene, self.NAMES, design, pose, COMMANDED_COLOR, self.text
            )
            self.design = design
        else:
            frame, legs, label = self._handles
            frame.position, frame.wxyz = pose[:3], quaternion(pose)
            legs.points = _leg_points(design, pose)
            label.position = pose[:3]
        for handle in self._handles:
            handle.visible = True
        self.pose = pose.copy()

    def hide(self) -> None:
        """Hide the ghost (its nodes stay for the next show)."""
        for handle in self._handles:
            handle.visible = False
        self.pose = None

    def remove(self) -> None:
        """Remove the ghost's nodes."""
        for handle in self._handles:
            handle.remove()
        self._handles, self.design, self.pose = (), None, None
