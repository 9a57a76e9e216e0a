"""An ellipsoid drawn at the platform: a unit ball under a frame, turned to its principal
directions and scaled to its semi-axes times an enlargement (the accuracy and the
compliance ellipsoids)."""

from __future__ import annotations

import numpy as np
from viser.transforms import SO3

from .parts import unit_parts


class DrawnEllipsoid:
    """The scene nodes ``name`` (a frame, shown or hidden as a whole) and ``name/ellipsoid``.

    Attributes
    ----------
    frame, mesh
        The frame (at the centre, turned to the directions) and the scaled ball.
    """

    def __init__(self, scene, name: str, color, opacity: float):
        ball = unit_parts()["ball"]
        self.frame = scene.add_frame(name, show_axes=False)
        self.mesh = scene.add_mesh_simple(
            f"{name}/ellipsoid", ball.vertices, ball.faces, color=color, opacity=opacity
        )

    def draw(self, centre, axes, directions, factor: float, target: float) -> None:
        """Show semi-axes ``axes`` (3,) along the columns of ``directions`` (3, 3) times
        ``factor`` at ``centre`` (3,); ``target`` is the drawing's size (design unit)."""
        turn = np.array(directions, dtype=float)
        if np.linalg.det(turn) < 0:
            turn[:, 2] = -turn[:, 2]
        self.frame.position = np.asarray(centre, dtype=float)
        self.frame.wxyz = SO3.from_matrix(turn).wxyz
        # A zero axis would flatten the sphere's normals: keep a sliver of it.
        drawn = np.maximum(factor * np.asarray(axes, dtype=float), 1e-6 * target)
        self.mesh.scale = tuple(float(a) for a in drawn)
        self.mesh.visible = True

    def hide(self) -> None:
        """Nothing to draw (the frame's own visibility is the caller's toggle)."""
        self.mesh.visible = False
