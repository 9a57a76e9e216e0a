"""Shapes of the mechanism's parts (trimesh, in the design unit, z up), for drawing and export.

Moving parts are unit shapes placed by a pose and a scale at draw time: ``unit_rod`` runs
from z = 0 to z = 1 with radius 1, so scale (r, r, L) makes a rod of radius r and length L.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from .design import Design
from .legs import MOTOR_LEGS
from .pose import platform_anchors

_MOTOR = np.isin(np.arange(6), MOTOR_LEGS)


def unit_rod(sections: int = 24) -> trimesh.Trimesh:
    """Cylinder of radius 1 from z = 0 to z = 1, faces wound outwards.

    The caps have rim vertices of their own.  A renderer that averages the face normals
    at each vertex (as the browser does) then keeps the side's normals radial however
    unevenly the rod is scaled: a leg is drawn far longer than wide, and rim vertices
    shared with the caps would turn the side's normals nearly along the axis, which lights
    the legs as if edge-on and draws them almost black.
    """
    n = sections
    angle = 2.0 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(angle), np.sin(angle), np.zeros(n)], axis=1)
    top = ring + [0.0, 0.0, 1.0]
    # Side rings (0, n), cap rings (2n, 3n), then the cap centres (4n, 4n + 1).
    vertices = np.concatenate([ring, top, ring, top, [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    k, after = np.arange(n), (np.arange(n) + 1) % n
    centre = np.full(n, 4 * n)
    faces = np.concatenate(
        [
            np.stack([k, after, n + after], axis=1),
            np.stack([k, n + after, n + k], axis=1),
            np.stack([centre, 2 * n + after, 2 * n + k], axis=1),
            np.stack([centre + 1, 3 * n + k, 3 * n + after], axis=1),
        ]
    )
    return trimesh.Trimesh(vertices, faces, process=False)


def ball() -> trimesh.Trimesh:
    """Sphere of radius 1 at the origin (a spherical joint)."""
    return trimesh.creation.icosphere(subdivisions=2, radius=1.0)


def sizes(design: Design) -> dict[str, float]:
    """Part dimensions (mm) that scale with the construction."""
    r = design.outer_radius
    return {
        "rod": 0.018 * r,
        "housing": 0.04 * r,
        "piston_rod": 0.022 * r,
        "joint": 0.05 * r,
        "ball": 0.045 * r,
        "plate": 0.03 * r,
        "base": 0.04 * r,
    }


def base_top(design: Design) -> float:
    """Height of the base plate's top: under the lowest U-joint block."""
    return min(0.0, float(design.base_points[:, 2].min())) - sizes(design)["joint"]


def base_plate(design: Design) -> trimesh.Trimesh:
    """The fixed base: a hexagonal plate under the U-joints (:func:`base_top`), reaching a
    little beyond the farthest of them."""
    s = sizes(design)
    farthest = float(np.linalg.norm(design.base_points[:, :2], axis=1).max())
    radius = 1.12 * max(design.outer_radius, farthest)
    plate = trimesh.creation.cylinder(radius=radius, height=s["base"], sections=6)
    plate.apply_translation([0.0, 0.0, base_top(design) - s["base"] / 2])
    return plate


def universal_joints(design: Design) -> trimesh.Trimesh:
    """The six U-joint blocks, and on the inner legs the motor bodies on the radial axes."""
    s = sizes(design)
    parts = []
    for v, (point, axis) in enumerate(
        zip(design.base_points, design.derived.joint_axes, strict=True)
    ):
        block = trimesh.creation.box(extents=[2 * s["joint"]] * 3)
        block.apply_translation(point)
        parts.append(block)
        # The first U-joint axis (radial in the thesis design, the built machine's own
        # otherwise): drawn as a shaft, and on a motor leg as the motor that drives it.
        length = 4 * s["joint"] if v in MOTOR_LEGS else 2.6 * s["joint"]
        radius = 0.8 * s["joint"] if v in MOTOR_LEGS else 0.35 * s["joint"]
        shaft = trimesh.creation.cylinder(radius=radius, height=length, sections=24)
        shaft.apply_transform(_z_to(axis))
        offset = -0.5 * length - s["joint"] if v in MOTOR_LEGS else 0.0
        shaft.apply_translation(point + offset * axis)
        parts.append(shaft)
    return trimesh.util.concatenate(parts)


def platform_plate(design: Design) -> trimesh.Trimesh:
    """The moving platform in its own frame: a solid triangle through the outer anchors.

    The plate lies in the plane of the three outer anchors (z' = 0 in the thesis design),
    grown a little about their centroid so the balls sit on it.
    """
    corners = design.platform_points[1::2]
    s = sizes(design)
    centre = corners.mean(axis=0)
    normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    normal /= np.linalg.norm(normal)
    # The plane's frame: x towards the first corner (in the thesis design: the platform x
    # axis turned to leg 2), y = normal x x; both the identity's in-plane axes up to a turn.
    ex = np.cross([0.0, 1.0, 0.0], normal) if abs(normal[0]) > 0.9 else np.array([1.0, 0.0, 0.0])
    ex = ex - (ex @ normal) * normal
    ex /= np.linalg.norm(ex)
    frame = np.stack([ex, np.cross(normal, ex), normal], axis=1)
    local = (corners - centre) @ frame
    grown = local[:, :2] * (1 + 1.2 * s["ball"] / design.platform_outer)
    plate = trimesh.creation.extrude_triangulation(grown, np.array([[0, 1, 2]]), height=s["plate"])
    transform = np.eye(4)
    transform[:3, :3] = frame
    transform[:3, 3] = centre + s["ball"] * 0.2 * normal
    plate.apply_transform(transform)
    return plate


def _z_to(direction: np.ndarray) -> np.ndarray:
    """4x4 rotation taking +z to the unit ``direction``."""
    return trimesh.geometry.align_vectors([0.0, 0.0, 1.0], direction)


def quaternions_z_to(directions: np.ndarray) -> np.ndarray:
    """Quaternions (w, x, y, z) of the shortest rotations taking +z to unit directions (N, 3)."""
    d = np.asarray(directions, dtype=float)
    # q = (1 + z . d, z x d) normalised; z x d = (-d_y, d_x, 0).
    q = np.stack([1.0 + d[:, 2], -d[:, 1], d[:, 0], np.zeros(len(d))], axis=1)
    norm = np.linalg.norm(q, axis=1)
    flip = norm < 1e-9  # d = -z: turn half a revolution about x
    q[flip] = [0.0, 1.0, 0.0, 0.0]
    norm[flip] = 1.0
    return q / norm[:, None]


@dataclass(frozen=True)
class LegParts:
    """Where the moving parts of the six legs are at one pose (legs 1..6, design unit).

    Each part is a unit shape (:func:`unit_rod` or :func:`ball`) placed at ``*_positions``
    (6, 3), turned by ``wxyz`` (6, 4, +z along the leg) and scaled by ``*_scales`` (6, 3):
    the body (a sleeve on a motor leg, a housing on a piston leg) at the U-joint, the rod
    sliding along it up to the platform anchor, and the ball of the spherical joint.
    """

    wxyz: np.ndarray
    body_positions: np.ndarray
    body_scales: np.ndarray
    rod_positions: np.ndarray
    rod_scales: np.ndarray
    ball_positions: np.ndarray
    ball_scales: np.ndarray


def leg_parts(design: Design, pose) -> LegParts:
    """The leg parts of ``design`` at ``pose`` (6,) (design unit and radians)."""
    s = sizes(design)
    closed = design.piston_range[0]
    base = design.base_points
    anchors = platform_anchors(design.platform_points, np.asarray(pose, dtype=float))
    legs = anchors - base
    lengths = np.linalg.norm(legs, axis=1)
    units = legs / np.maximum(lengths, 1e-9)[:, None]
    # A motor leg's sliding part starts at the U-joint, a piston's rod inside its housing.
    rod_start = np.where(_MOTOR, 0.0, 0.4 * closed)
    rod_radius = np.where(_MOTOR, s["rod"], s["piston_rod"])
    body_radius = np.where(_MOTOR, 0.8, 1.0) * s["housing"]
    return LegParts(
        wxyz=quaternions_z_to(units),
        body_positions=base.copy(),
        body_scales=np.stack([body_radius, body_radius, np.full(6, 0.45 * closed)], axis=1),
        rod_positions=base + rod_start[:, None] * units,
        rod_scales=np.stack(
            [rod_radius, rod_radius, np.maximum(lengths - rod_start, 1e-6)], axis=1
        ),
        ball_positions=anchors,
        ball_scales=np.full((6, 3), s["ball"]),
    )
