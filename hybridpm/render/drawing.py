"""The mechanism drawn without a browser: matplotlib's Agg canvas, one image a pose.

The parts are those of the app's 3D view (:mod:`hybridpm.model.meshes`: the base plate, the
U-joints with the motor bodies, the platform plate, and each leg's body, rod and ball placed
by :func:`~hybridpm.model.meshes.leg_parts`), in its colours, legs out of their limits in
red, seen from the front right as the app's camera starts.  Every face is shaded by its
angle to the light and all of them are sorted together (one collection), so parts hide one
another properly but for the painter's-algorithm slips of matplotlib's 3D axes.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from ..kinematics.inverse import reachability
from ..model import meshes
from ..model.design import Design
from ..model.legs import MOTOR_LEGS
from ..model.pose import platform_anchors, rotation_matrix

#: The app's colours (app/views/scene.py), 0..255.
BASE_COLOR = (150, 150, 156)
JOINT_COLOR = (90, 90, 96)
PLATE_COLOR = (96, 168, 112)
SLEEVE_COLOR = (34, 70, 130)
HOUSING_COLOR = (70, 74, 82)
MOTOR_ROD_COLOR = (52, 110, 200)
PISTON_ROD_COLOR = (200, 204, 212)
BALL_COLOR = (232, 150, 40)
BAD_COLOR = (220, 38, 38)
#: Direction the light comes from (base frame; from the viewer's side, above).
LIGHT = np.array([0.45, -0.55, 0.7]) / np.linalg.norm([0.45, -0.55, 0.7])
#: Sections of the drawn rods (the app's 24 cost time here for nothing seen).
ROD_SECTIONS = 12
DPI = 100


def _triangles(mesh) -> np.ndarray:
    return np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]


def _placed(unit: np.ndarray, positions, wxyz, scales) -> np.ndarray:
    """Unit-shape triangles (T, 3, 3) scaled, turned and moved per leg: (6 * T, 3, 3)."""
    turns = Rotation.from_quat(np.asarray(wxyz)[:, [1, 2, 3, 0]]).as_matrix()
    scaled = unit[None] * np.asarray(scales)[:, None, None, :]
    moved = np.einsum("lij,ltvj->ltvi", turns, scaled) + np.asarray(positions)[:, None, None, :]
    return moved.reshape(-1, 3, 3)


class MechanismDrawing:
    """Draws ``design`` at poses on a ``width`` x ``height`` canvas.

    Parameters
    ----------
    design : Design
    width, height : int
        Pixels of every image drawn.
    poses : array (N, 6), optional
        The poses to be drawn: the view is framed to hold the platform at all of them (by
        default at the reset pose), so every frame of an animation has the same framing.
    """

    def __init__(self, design: Design, width: int, height: int, poses=None):
        # matplotlib is imported only here: drawing is the one job of the core that needs it.
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        self.design, self.width, self.height = design, int(width), int(height)
        poses = design.reset_pose[None] if poses is None else np.asarray(poses, dtype=float)
        base, joints = meshes.base_plate(design), meshes.universal_joints(design)
        self._fixed = np.concatenate([_triangles(base), _triangles(joints)])
        self._fixed_colors = np.concatenate(
            [
                np.tile(BASE_COLOR, (len(base.faces), 1)),
                np.tile(JOINT_COLOR, (len(joints.faces), 1)),
            ]
        )
        self._plate = _triangles(meshes.platform_plate(design))
        self._rod = _triangles(meshes.unit_rod(ROD_SECTIONS))
        self._ball = _triangles(meshes.ball())
        motor = np.isin(np.arange(6), MOTOR_LEGS)
        self._body_colors = np.where(motor[:, None], SLEEVE_COLOR, HOUSING_COLOR)
        self._rod_colors = np.where(motor[:, None], MOTOR_ROD_COLOR, PISTON_ROD_COLOR)

        self.figure = Figure(figsize=(self.width / DPI, self.height / DPI), dpi=DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        ax = self.figure.add_axes((0.0, 0.0, 1.0, 1.0), projection="3d")
        ax.set_axis_off()
        self._frame(ax, poses)
        self.collection = Poly3DCollection(np.zeros((0, 3, 3)), linewidths=0.0)
        ax.add_collection3d(self.collection)
        self.label = self.figure.text(0.01, 0.99, "", va="top", fontsize=9)
        self.axes = ax

    def _frame(self, ax, poses: np.ndarray) -> None:
        """Equal-scaled limits holding the base and the platform at every pose; the app's
        first camera direction."""
        design = self.design
        anchors = platform_anchors(design.platform_points, poses).reshape(-1, 3)
        points = np.concatenate([self._fixed.reshape(-1, 3), anchors])
        low, high = points.min(axis=0), points.max(axis=0)
        centre, half = 0.5 * (low + high), 0.5 * float(np.max(high - low)) * 1.05
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
            setter(c - half, c + half)
        ax.set_box_aspect((1.0, 1.0, 1.0), zoom=1.25)
        r, s = design.outer_radius, design.stroke
        # The camera of app/views/scene.py: at (1.7 r, -2.1 r, 0.55 r + 1.05 s), looking at
        # (0, 0, 0.5 s).
        ax.view_init(
            elev=math.degrees(math.atan2(0.55 * r + 0.55 * s, math.hypot(1.7 * r, 2.1 * r))),
            azim=math.degrees(math.atan2(-2.1, 1.7)),
        )

    def faces(self, pose, bad_legs) -> tuple[np.ndarray, np.ndarray]:
        """Every drawn triangle at ``pose`` (T, 3, 3) and its colour (T, 3) 0..255;
        ``bad_legs`` (6,) bool are drawn red."""
        design = self.design
        parts = meshes.leg_parts(design, pose)
        R, p = rotation_matrix(pose), np.asarray(pose, dtype=float)[:3]
        bad = np.asarray(bad_legs, dtype=bool)[:, None]

        def per_leg(colors, unit):
            return np.repeat(np.where(bad, BAD_COLOR, colors), len(unit), axis=0)

        tris = [
            self._fixed,
            self._plate @ R.T + p,
            _placed(self._rod, parts.body_positions, parts.wxyz, parts.body_scales),
            _placed(self._rod, parts.rod_positions, parts.wxyz, parts.rod_scales),
            _placed(self._ball, parts.ball_positions, parts.wxyz, parts.ball_scales),
        ]
        colors = [
            self._fixed_colors,
            np.tile(PLATE_COLOR, (len(self._plate), 1)),
            per_leg(self._body_colors, self._rod),
            per_leg(self._rod_colors, self._rod),
            per_leg(np.tile(BALL_COLOR, (6, 1)), self._ball),
        ]
        return np.concatenate(tris), np.concatenate(colors).astype(float)

    def draw(self, pose, bad_legs=None, label: str = "") -> np.ndarray:
        """The image (height, width, 3) uint8 of the mechanism at ``pose`` (6,), with
        ``label`` in the top left corner; ``bad_legs`` default to the pose's own."""
        if bad_legs is None:
            bad_legs = reachability(self.design, pose).legs(0)
        tris, colors = self.faces(pose, bad_legs)
        normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        lengths = np.linalg.norm(normals, axis=1)
        shade = np.abs(normals @ LIGHT) / np.where(lengths > 0, lengths, 1.0)
        rgb = colors / 255.0 * (0.45 + 0.55 * shade)[:, None]
        self.collection.set_verts(tris)
        self.collection.set_facecolor(np.clip(rgb, 0.0, 1.0))
        self.label.set_text(label)
        self.canvas.draw()
        image = np.asarray(self.canvas.buffer_rgba())[..., :3]
        # The canvas is the figure's size in whole pixels; the asked size exactly.
        out = np.full((self.height, self.width, 3), 255, dtype=np.uint8)
        h, w = min(self.height, image.shape[0]), min(self.width, image.shape[1])
        out[:h, :w] = image[:h, :w]
        return out


def draw_poses(design: Design, poses, width: int, height: int, labels=None):
    """Images (height, width, 3) uint8 of ``design`` at each of ``poses`` (N, 6), one at a
    time (a generator), framed alike, each with its ``labels`` entry (optional)."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 6)
    drawing = MechanismDrawing(design, width, height, poses)
    bad = reachability(design, poses)
    for k, pose in enumerate(poses):
        yield drawing.draw(pose, bad.legs(k), "" if labels is None else labels[k])
