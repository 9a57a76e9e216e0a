"""The 3D view of one browser tab: base, U-joints, legs, spherical joints and platform."""

from __future__ import annotations

import numpy as np
import viser

from hybridpm import Design, quaternion
from hybridpm.design import ACTUATOR_NAMES, MOTOR_LEGS, PISTON_LEGS
from hybridpm.pose import platform_anchors

from . import meshes

MOTOR_COLOR = (52, 110, 200)
SLEEVE_COLOR = (34, 70, 130)
HOUSING_COLOR = (70, 74, 82)
ROD_COLOR = (200, 204, 212)
BALL_COLOR = (232, 150, 40)
PLATE_COLOR = (96, 168, 112)
BASE_COLOR = (150, 150, 156)
JOINT_COLOR = (90, 90, 96)
BAD_COLOR = (220, 38, 38)


class MechanismView:
    """Scene nodes of the mechanism for one client, redrawn by :meth:`update`."""

    def __init__(self, scene: viser.SceneApi, design: Design):
        self.scene = scene
        self.design: Design | None = None
        scene.set_up_direction("+z")
        rod, ball = meshes.unit_rod(), meshes.ball()
        self._sleeves = [
            self._unit(f"/legs/leg{v + 1}/sleeve", rod, SLEEVE_COLOR) for v in MOTOR_LEGS
        ]
        self._rods = [self._unit(f"/legs/leg{v + 1}/rod", rod, MOTOR_COLOR) for v in MOTOR_LEGS]
        self._housings = [
            self._unit(f"/legs/leg{v + 1}/housing", rod, HOUSING_COLOR) for v in PISTON_LEGS
        ]
        self._piston_rods = [
            self._unit(f"/legs/leg{v + 1}/rod", rod, ROD_COLOR) for v in PISTON_LEGS
        ]
        self._balls = [self._unit(f"/joints/sphere{v + 1}", ball, BALL_COLOR) for v in range(6)]
        self.platform = scene.add_frame("/platform", axes_length=1.0, axes_radius=1.0)
        self._labels = [
            scene.add_label(f"/labels/{name.replace(' ', '_').lower()}", name)
            for name in ACTUATOR_NAMES
        ]
        self.base_frame = scene.add_frame("/base_frame", axes_length=1.0, axes_radius=1.0)
        self.set_design(design)

    def _unit(self, name: str, mesh, color) -> viser.MeshHandle:
        return self.scene.add_mesh_simple(name, mesh.vertices, mesh.faces, color=color)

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
        for ball in self._balls:
            ball.scale = s["ball"]

    def update(self, pose: np.ndarray, bad_legs: np.ndarray) -> None:
        """Place every moving part for ``pose`` (radians) and colour out-of-limit legs red.

        ``bad_legs`` (6,) flags the legs whose actuator or joints are outside their limits.
        """
        design = self.design
        s = meshes.sizes(design)
        anchors = platform_anchors(design.platform_points, pose)
        legs = anchors - design.base_points
        lengths = np.linalg.norm(legs, axis=1)
        units = legs / np.maximum(lengths, 1e-9)[:, None]
        wxyz = meshes.quaternions_z_to(units)
        closed = design.piston_range[0]
        for k, v in enumerate(MOTOR_LEGS):
            bad = bool(bad_legs[v])
            self._place(
                self._sleeves[k],
                design.base_points[v],
                wxyz[v],
                s["housing"] * 0.8,
                min(0.45 * closed, lengths[v]),
            )
            self._place(self._rods[k], design.base_points[v], wxyz[v], s["rod"], lengths[v])
            self._sleeves[k].color = BAD_COLOR if bad else SLEEVE_COLOR
            self._rods[k].color = BAD_COLOR if bad else MOTOR_COLOR
        for k, v in enumerate(PISTON_LEGS):
            bad = bool(bad_legs[v])
            housing = min(0.5 * closed, lengths[v])
            self._place(self._housings[k], design.base_points[v], wxyz[v], s["housing"], housing)
            # The rod slides out of the housing: it always ends at the spherical joint.
            rod_length = max(lengths[v] - 0.45 * closed, 0.05 * closed)
            self._place(
                self._piston_rods[k],
                anchors[v] - rod_length * units[v],
                wxyz[v],
                s["piston_rod"],
                rod_length,
            )
            self._housings[k].color = BAD_COLOR if bad else HOUSING_COLOR
            self._piston_rods[k].color = BAD_COLOR if bad else ROD_COLOR
        for v, ball in enumerate(self._balls):
            ball.position = anchors[v]
            ball.color = BAD_COLOR if bad_legs[v] else BALL_COLOR
        self.platform.position = pose[:3]
        self.platform.wxyz = quaternion(pose)
        for label, v in zip(self._labels, np.concatenate([MOTOR_LEGS, PISTON_LEGS]), strict=True):
            label.position = design.base_points[v] + 0.55 * legs[v]

    @staticmethod
    def _place(handle, start, wxyz, radius: float, length: float) -> None:
        handle.position = start
        handle.wxyz = wxyz
        handle.scale = (radius, radius, max(length, 1e-6))
