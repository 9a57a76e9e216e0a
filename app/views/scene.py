"""The 3D view of one session: base, U-joints, legs, spherical joints and platform.

Each leg is a frame at its U-joint centre whose +z runs along the leg; its parts are
children placed along that axis.  A pose change then moves one rotation, one rod length
and one ball per leg: viser compares every assigned value, so fewer assignments are
what keeps a redraw cheap.
"""

from __future__ import annotations

import numpy as np
import viser

from hybridpm import Design, quaternion
from hybridpm.model import meshes
from hybridpm.model.legs import ACTUATOR_LEGS, ACTUATOR_NAMES, MOTOR_LEGS
from hybridpm.model.pose import platform_anchors

from .base import View

MOTOR_COLOR = (52, 110, 200)
SLEEVE_COLOR = (34, 70, 130)
HOUSING_COLOR = (70, 74, 82)
ROD_COLOR = (200, 204, 212)
BALL_COLOR = (232, 150, 40)
PLATE_COLOR = (96, 168, 112)
BASE_COLOR = (150, 150, 156)
JOINT_COLOR = (90, 90, 96)
BAD_COLOR = (220, 38, 38)


class _Leg:
    """Scene nodes of one leg: a frame along the leg, its body, its moving rod, its ball."""

    def __init__(self, scene: viser.SceneApi, v: int, label: str):
        motor = v in MOTOR_LEGS
        rod, ball = meshes.unit_rod(), meshes.ball()
        name = f"/legs/leg{v + 1}"
        self.frame = scene.add_frame(name, show_axes=False)
        # Motor legs: a sleeve and the sliding leg; pistons: a housing and the rod.
        self.body_color = SLEEVE_COLOR if motor else HOUSING_COLOR
        self.rod_color = MOTOR_COLOR if motor else ROD_COLOR
        self.body = scene.add_mesh_simple(
            f"{name}/body", rod.vertices, rod.faces, color=self.body_color
        )
        self.rod = scene.add_mesh_simple(
            f"{name}/rod", rod.vertices, rod.faces, color=self.rod_color
        )
        self.ball = scene.add_mesh_simple(
            f"{name}/ball", ball.vertices, ball.faces, color=BALL_COLOR
        )
        self.label = scene.add_label(f"{name}/label", label)
        self.motor = motor
        self.bad = False

    def configure(self, design: Design, base_point: np.ndarray) -> None:
        s = meshes.sizes(design)
        closed = design.piston_range[0]
        self.frame.position = base_point
        self.body.scale = (s["housing"] * (0.8 if self.motor else 1.0),) * 2 + (0.45 * closed,)
        self.rod_radius = s["rod"] if self.motor else s["piston_rod"]
        # A motor leg's sliding part starts at the U-joint; a piston rod starts inside
        # its housing and always ends at the spherical joint.
        self.rod_start = 0.0 if self.motor else 0.4 * closed
        self.rod.position = (0.0, 0.0, self.rod_start)
        self.ball.scale = s["ball"]
        self.label.position = (0.0, 0.0, 0.3 * closed)

    def place(self, wxyz: np.ndarray, length: float, bad: bool) -> None:
        self.frame.wxyz = wxyz
        self.rod.scale = (self.rod_radius, self.rod_radius, max(length - self.rod_start, 1e-6))
        self.ball.position = (0.0, 0.0, length)
        if bad != self.bad:
            self.bad = bad
            self.body.color = BAD_COLOR if bad else self.body_color
            self.rod.color = BAD_COLOR if bad else self.rod_color
            self.ball.color = BAD_COLOR if bad else BALL_COLOR


class MechanismView:
    """Scene nodes of the mechanism for one client, redrawn by :meth:`update`."""

    def __init__(self, scene: viser.SceneApi, design: Design):
        self.scene = scene
        self.design: Design | None = None
        scene.set_up_direction("+z")
        names = dict(zip(ACTUATOR_LEGS.tolist(), ACTUATOR_NAMES, strict=True))
        self.legs = [_Leg(scene, v, names[v]) for v in range(6)]
        self.platform = scene.add_frame("/platform", axes_length=1.0, axes_radius=1.0)
        self.base_frame = scene.add_frame("/base_frame", axes_length=1.0, axes_radius=1.0)
        self.set_design(design)

    def set_design(self, design: Design) -> None:
        """Rebuild the parts whose shape depends on the construction parameters."""
        if design == self.design:
            return
        self.design = design
        s = meshes.sizes(design)
        extent = 4.0 * design.outer_radius
        self.scene.add_grid(
            "/grid",
            width=extent,
            height=extent,
            plane="xy",
            cell_size=extent / 32,
            section_size=extent / 8,
            # viser fades the grid out 100 units from the camera: far too near in mm.
            fade_distance=5.0 * extent,
            position=(0.0, 0.0, -s["joint"] - s["base"] - 1.0),
        )
        base, joints = meshes.base_plate(design), meshes.universal_joints(design)
        self.scene.add_mesh_simple("/base", base.vertices, base.faces, color=BASE_COLOR)
        self.scene.add_mesh_simple("/ujoints", joints.vertices, joints.faces, color=JOINT_COLOR)
        plate = meshes.platform_plate(design)
        self.plate = self.scene.add_mesh_simple(
            "/platform/plate", plate.vertices, plate.faces, color=PLATE_COLOR, opacity=0.9
        )
        axes = 0.5 * design.platform_inner
        for frame in (self.platform, self.base_frame):
            frame.axes_length = axes
            frame.axes_radius = 0.02 * axes
        for leg, point in zip(self.legs, design.base_points, strict=True):
            leg.configure(design, point)

    def update(self, pose: np.ndarray, bad_legs: np.ndarray) -> None:
        """Place every moving part for ``pose`` (radians) and colour out-of-limit legs red.

        ``bad_legs`` (6,) flags the legs whose actuator or joints are outside their limits.
        """
        design = self.design
        legs = platform_anchors(design.platform_points, pose) - design.base_points
        lengths = np.linalg.norm(legs, axis=1)
        wxyz = meshes.quaternions_z_to(legs / np.maximum(lengths, 1e-9)[:, None])
        for v, leg in enumerate(self.legs):
            leg.place(wxyz[v], float(lengths[v]), bool(bad_legs[v]))
        self.platform.position = pose[:3]
        self.platform.wxyz = quaternion(pose)


class SceneView(View):
    """The mechanism in the 3D view, following the pose and the construction."""

    def build(self) -> None:
        state = self.state
        # Plain lights, no image-based environment: its map is filtered on the GPU when the
        # page opens, which takes seconds where WebGL runs in software.
        self.scene.configure_environment_map(hdri=None)
        self.mechanism = MechanismView(self.scene, state.design)
        self.mechanism.update(state.pose, state.pose_state.bad_legs)
        self.on("design", lambda _: self.mechanism.set_design(self.state.design))
        self.on("pose", self._show)
        camera = self.ctx.surface.camera
        if camera is not None:
            frame_camera(camera, state.design)

    def _show(self, _change) -> None:
        ps = self.state.pose_state
        self.mechanism.update(ps.pose, ps.bad_legs)


def frame_camera(camera, design: Design) -> None:
    """Look at the mechanism from the front right, above the base."""
    r, s = design.outer_radius, design.stroke
    # The scene is in mm: widen viser's default clipping range (0.01 to 1000).
    camera.near = 0.01 * design.inner_radius
    camera.far = 50.0 * (r + 2 * s)
    camera.up_direction = (0.0, 0.0, 1.0)
    camera.position = (1.7 * r, -2.1 * r, 0.55 * r + 1.05 * s)
    camera.look_at = (0.0, 0.0, 0.5 * s)
