"""The 3D view of one session: base, U-joints, legs, spherical joints and platform, and the
tool frame with its pivot point when one is set.

Every part stands where the design says: the U-joints, bodies and labels at its base points
B_v, the motor bodies on its first U-joint axes, the balls at its platform anchors and the
plate in the plane of its outer anchors (a built machine's leg geometry included).

The six legs are drawn as one batched mesh of twelve instances: the bodies (a sleeve on a
motor leg, a housing on a piston leg) at the U-joint centres turning with the legs, then the
moving rods sliding along them, both a scaled unit rod.  The balls of the spherical joints
are a batched mesh in the platform's frame, where they do not move.  A pose change then
sends one update for the legs (their turns, places and lengths at once) and the platform's
pose: viser queues a message per assigned value, and messages are most of a redraw's cost.
"""

from __future__ import annotations

import numpy as np
import viser

from hybridpm import Design, quaternion
from hybridpm.model import meshes
from hybridpm.model.legs import ACTUATOR_LEGS, ACTUATOR_NAMES, MOTOR_LEGS
from hybridpm.model.toolframe import ToolFrame

from ..viser_hooks import assign
from .base import View
from .parts import design_parts, unit_parts

MOTOR_COLOR = (52, 110, 200)
SLEEVE_COLOR = (34, 70, 130)
HOUSING_COLOR = (70, 74, 82)
ROD_COLOR = (200, 204, 212)
BALL_COLOR = (232, 150, 40)
PLATE_COLOR = (96, 168, 112)
BASE_COLOR = (150, 150, 156)
JOINT_COLOR = (90, 90, 96)
BAD_COLOR = (220, 38, 38)
PIVOT_COLOR = (236, 72, 153)

_MOTOR = np.isin(np.arange(6), MOTOR_LEGS)
#: The instances of the legs' batched mesh: the bodies of legs 1..6, then their rods.
BODIES, RODS = slice(0, 6), slice(6, 12)
#: Colours of the legs' instances (motor legs blue, piston legs grey) and of the balls.
LEG_COLORS = np.concatenate(
    [
        np.where(_MOTOR[:, None], SLEEVE_COLOR, HOUSING_COLOR),
        np.where(_MOTOR[:, None], MOTOR_COLOR, ROD_COLOR),
    ]
).astype(np.uint8)
BALL_COLORS = np.tile(np.array(BALL_COLOR, dtype=np.uint8), (6, 1))


class MechanismView:
    """Scene nodes of the mechanism for one client, redrawn by :meth:`update`.

    Attributes
    ----------
    legs : batched mesh handle
        The bodies (instances :data:`BODIES`) and the rods (:data:`RODS`) of legs 1..6,
        placed by ``batched_positions``, ``batched_wxyzs`` and ``batched_scales``.
    balls : batched mesh handle
        The balls of legs 1..6 at the platform anchors, in the platform frame.
    base, joints, plate : mesh handles
        The base plate, the U-joints with the motor bodies, and the platform plate (in the
        platform frame).
    platform : frame handle
        At the platform pose; holds the plate and the tool frame.
    tool : frame handle
        The tool frame on the platform (hidden without a tool); holds ``pivot``, a ball
        at the pivot point.
    """

    def __init__(self, scene: viser.SceneApi, design: Design):
        self.scene = scene
        self.design: Design | None = None
        self.bad = np.zeros(6, dtype=bool)
        scene.set_up_direction("+z")
        self.platform = scene.add_frame("/platform", axes_length=1.0, axes_radius=1.0)
        self.base_frame = scene.add_frame("/base_frame", axes_length=1.0, axes_radius=1.0)
        self.tool = scene.add_frame("/platform/tool", axes_length=1.0, visible=False)
        self.pivot = scene.add_icosphere(
            "/platform/tool/pivot", radius=1.0, color=PIVOT_COLOR, visible=False
        )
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
            position=(0.0, 0.0, meshes.base_top(design) - s["base"] - 1.0),
        )
        parts = design_parts(design)
        base, joints, plate = parts["base"], parts["ujoints"], parts["plate"]
        self.base = self.scene.add_mesh_simple("/base", base.vertices, base.faces, color=BASE_COLOR)
        self.joints = self.scene.add_mesh_simple(
            "/ujoints", joints.vertices, joints.faces, color=JOINT_COLOR
        )
        self.plate = self.scene.add_mesh_simple(
            "/platform/plate", plate.vertices, plate.faces, color=PLATE_COLOR, opacity=0.9
        )
        axes = 0.5 * design.platform_inner
        for frame in (self.platform, self.base_frame):
            frame.axes_length = axes
            frame.axes_radius = 0.02 * axes
        self.tool.axes_length = 0.6 * axes
        self.tool.axes_radius = 0.03 * axes
        self.pivot.radius = 0.6 * s["ball"]
        closed = design.piston_range[0]
        B = design.base_points
        rest = meshes.leg_parts(design, design.reset_pose)
        rod, ball = unit_parts()["rod"], unit_parts()["ball"]
        up = np.tile([1.0, 0.0, 0.0, 0.0], (12, 1))
        self.legs = self.scene.add_batched_meshes_simple(
            "/legs/parts", rod.vertices, rod.faces, up, np.concatenate([B, B]),
            batched_scales=np.concatenate([rest.body_scales, np.ones((6, 3))]),
            batched_colors=LEG_COLORS,
        )  # fmt: skip
        self.balls = self.scene.add_batched_meshes_simple(
            "/platform/balls", ball.vertices, ball.faces, up[:6], design.platform_points,
            batched_scales=rest.ball_scales, batched_colors=BALL_COLORS,
        )  # fmt: skip
        names = dict(zip(ACTUATOR_LEGS.tolist(), ACTUATOR_NAMES, strict=True))
        for v in range(6):
            self.scene.add_label(
                f"/legs/label{v + 1}", names[v], position=B[v] + [0, 0, 0.3 * closed]
            )
        self.bad[:] = False

    def update(self, pose: np.ndarray, bad_legs: np.ndarray) -> None:
        """Place every moving part for ``pose`` (radians) and colour out-of-limit legs red.

        ``bad_legs`` (6,) flags the legs whose actuator or joints are outside their limits.
        """
        parts = meshes.leg_parts(self.design, pose)
        bad = np.asarray(bad_legs, dtype=bool)
        colors = {}
        if not np.array_equal(bad, self.bad):
            self.bad = bad.copy()
            red = bad[:, None]
            colors["batched_colors"] = np.where(np.tile(red, (2, 1)), BAD_COLOR, LEG_COLORS)
            assign(self.balls, batched_colors=np.where(red, BAD_COLOR, BALL_COLORS))
        assign(
            self.legs,
            batched_wxyzs=np.concatenate([parts.wxyz, parts.wxyz]),
            batched_positions=np.concatenate([parts.body_positions, parts.rod_positions]),
            batched_scales=np.concatenate([parts.body_scales, parts.rod_scales]),
            **colors,
        )
        self.platform.position = pose[:3]
        self.platform.wxyz = quaternion(pose)

    def set_tool(self, tool: ToolFrame | None) -> None:
        """Show the tool frame and its pivot on the platform (hide them for None)."""
        shown = tool is not None
        self.tool.visible = self.pivot.visible = shown
        if shown:
            self.tool.position = tool.tcp
            self.tool.wxyz = quaternion(tool.placement)
            self.pivot.position = tool.pivot


class SceneView(View):
    """The mechanism in the 3D view, following the pose and the construction."""

    def build(self) -> None:
        state = self.state
        # Plain lights, no image-based environment: its map is filtered on the GPU when the
        # page opens, which takes seconds where WebGL runs in software.  No shadows: their
        # map is one more pass over the scene in every frame, and viser draws continuously.
        self.scene.configure_environment_map(hdri=None)
        self.scene.configure_default_lights(cast_shadow=False)
        # Without the environment map, the default lights leave what faces the viewer
        # sideways (the legs) nearly black: a sky-and-ground light shows their colours.
        self.scene.add_light_hemisphere(
            "/lights/hemisphere", sky_color=(255, 255, 255), ground_color=(110, 110, 120),
            intensity=1.5,
        )  # fmt: skip
        self.mechanism = MechanismView(self.scene, state.design)
        self.mechanism.update(state.pose, state.pose_state.bad_legs)
        self.mechanism.set_tool(state.tool)
        self.on("design", lambda _: self.mechanism.set_design(self.state.design))
        self.on("pose", self._show)
        self.on("tool", lambda _: self.mechanism.set_tool(self.state.tool))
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
