"""The MJCF text of a design's MuJoCo model (see :mod:`.mjcf` for what it models).

Bodies, joints and meshes are written in SI units from the design's SI twin.  Element
names that the rest of hybridpm relies on: bodies ``platform``, ``leg1`` .. ``leg6`` (the
cylinder, on the U-joint) and ``leg1_rod`` ..; joints ``leg<n>_u1``, ``leg<n>_u2``,
``leg<n>_slide`` and the free joint ``platform``; sites ``leg<n>_ball`` (rod end) and
``leg<n>_anchor`` (on the platform); actuators and their sensors :data:`ACTUATORS`
(``motor1_pos``, ``motor1_vel``, ``motor1_force``, ...), the platform's ``platform_pos``
and ``platform_xaxis`` .. ``platform_zaxis``, and ``leg<n>_gap`` (rod end relative to its
anchor).
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET

import numpy as np
import trimesh

from ..kinematics.inverse import leg_joints
from ..model import meshes
from ..model.design import Design
from ..model.legs import ACTUATOR_LEGS, ACTUATOR_NAMES, MOTOR_LEGS
from ..model.units import si_design
from .massprops import LegBody, MassProperties, RigidBody

#: Actuator names in actuator order.
ACTUATORS = tuple(name.lower().replace(" ", "") for name in ACTUATOR_NAMES)
#: Impedance of the spherical-joint equalities.  MuJoCo's constraints are soft: at rest a
#: constraint opens by about (1 - d) / d times the acceleration the leg would have without
#: it, times (time constant)^2; d = 0.9999 is the largest impedance MuJoCo allows.
SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

_COLORS = {
    "base": (0.59, 0.59, 0.61),
    "joint": (0.35, 0.35, 0.38),
    "motor_body": (0.13, 0.27, 0.51),
    "piston_body": (0.27, 0.29, 0.32),
    "motor_rod": (0.20, 0.43, 0.78),
    "piston_rod": (0.78, 0.8, 0.83),
    "ball": (0.91, 0.59, 0.16),
    "plate": (0.38, 0.66, 0.44),
    "payload": (0.8, 0.3, 0.3),
}


def mjcf_text(
    design: Design,
    massprops: MassProperties,
    scale: float,
    limits: np.ndarray,
    timestep: float,
    gains: tuple[np.ndarray, np.ndarray] | None = None,
) -> str:
    """The MJCF of ``design`` (lengths in units of ``scale`` metres) with SI ``massprops``.

    ``limits`` (6,) are the |effort| limits (inf for none).  Without ``gains`` the
    actuators are plain motors (effort = ctrl); with ``gains`` = (kp, kd), arrays (6,), each
    adds the feedback -kp q - kd qdot of its joint to ctrl (MuJoCo's affine bias).
    """
    return _Writer(design, massprops, scale, limits, timestep, gains).xml()


def _numbers(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(values))


class _Writer:
    """Builds the MJCF tree of one design."""

    def __init__(self, design, massprops, scale, limits, timestep, gains):
        self.design, self.massprops, self.scale = design, massprops, scale
        self.limits, self.timestep, self.gains = limits, timestep, gains
        self.si = si_design(design, scale)
        self.sizes = {k: v * scale for k, v in meshes.sizes(design).items()}
        self.root = ET.Element("mujoco", model="hybridpm")
        self.assets = None

    def xml(self) -> str:
        root, si = self.root, self.si
        ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
        ET.SubElement(
            root,
            "option",
            timestep=f"{self.timestep:.17g}",
            gravity=_numbers(self.massprops.gravity),
            integrator="Euler",
        )
        visual = ET.SubElement(root, "visual")
        ET.SubElement(visual, "global", offwidth="1280", offheight="960")  # offscreen renders
        # The viewer frames the model and scales its markers by the statistic.
        ET.SubElement(
            root,
            "statistic",
            extent=f"{4 * si.outer_radius:.6g}",
            center=f"0 0 {0.5 * si.stroke:.6g}",
        )
        self.assets = ET.SubElement(root, "asset")
        world = ET.SubElement(root, "worldbody")
        ET.SubElement(
            world, "light", pos=f"0 0 {4 * si.stroke:.6g}", dir="0 0 -1", directional="true"
        )
        self._fixed_parts(world)
        joints = leg_joints(si, si.reset_pose)
        for v in range(6):
            self._leg(world, v, joints[v])
        self._platform(world)
        self._rods(root)
        self._equalities(root)
        self._actuators(root)
        self._sensors(root)
        ET.indent(root)
        return ET.tostring(root, encoding="unicode") + "\n"

    def _geom(self, parent, mesh: str, color: str) -> None:
        # Geoms only draw: none collides, so parts touching by construction make no contacts.
        rgba = _numbers((*_COLORS[color], 1.0))
        ET.SubElement(
            parent, "geom", type="mesh", mesh=mesh, rgba=rgba, contype="0", conaffinity="0"
        )

    def _fixed_parts(self, world) -> None:
        for name, vertex, face in _mesh_assets(self.design, self.scale):
            ET.SubElement(self.assets, "mesh", name=name, vertex=vertex, face=face)
        self._geom(world, "base", "base")
        self._geom(world, "ujoints", "joint")

    def _leg(self, world, v: int, joints: np.ndarray) -> None:
        data, mp, design = self.si.derived, self.massprops, self.design
        motor = v in MOTOR_LEGS
        kind = "motor" if motor else "piston"
        n = v + 1
        a13, a24, length = joints
        u = data.joint_axes[v]
        w = math.cos(a13) * data.tangents[v] + math.sin(a13) * data.normals[v]
        # The leg body's z axis runs along the leg in the reset pose, where the model is built.
        q = meshes.quaternions_z_to((math.cos(a24) * u + math.sin(a24) * w)[None])[0]
        to_body = trimesh.transformations.quaternion_matrix(q)[:3, :3].T
        k = int(np.flatnonzero(ACTUATOR_LEGS == v)[0])
        offset = data.offsets[k]
        body = ET.SubElement(
            world, "body", name=f"leg{n}", pos=_numbers(data.base_points[v]), quat=_numbers(q)
        )
        # Joint refs are the reset-pose values, so joint positions read like hybridpm's.
        first = {"ref": f"{a13 + (offset if motor else 0.0):.17g}"}
        if motor:
            first["armature"] = f"{mp.motor_inertia[k]:.17g}"
            first["range"] = _numbers(design.motor_range)
        # -u turns e1 towards e2, the sense of the motor angle.
        ET.SubElement(
            body, "joint", name=f"leg{n}_u1", type="hinge", axis=_numbers(to_body @ -u), **first
        )
        # The second axis u x w (turning with the first) turns the leg from u towards w.
        ET.SubElement(
            body,
            "joint",
            name=f"leg{n}_u2",
            type="hinge",
            axis=_numbers(to_body @ np.cross(u, w)),
            ref=f"{a24:.17g}",
            range=_numbers(design.ujoint_range),
        )
        _leg_inertial(body, mp.cylinder, mp.cylinder.offset)
        self._geom(body, f"{kind}_body", f"{kind}_body")
        # The rod is drawn from where the app starts it to the spherical joint: a tendon
        # between two sites, so it stretches with the leg like the app's rod.
        start = 0.0 if motor else 0.4 * design.piston_range[0] * self.scale
        ET.SubElement(body, "site", name=f"leg{n}_rod_start", pos=f"0 0 {start:.17g}", size="1e-3")
        travel = np.array(design.leg_length_range if motor else design.piston_range)
        shift = 0.0 if motor else offset
        rod = ET.SubElement(body, "body", name=f"leg{n}_rod", pos=f"0 0 {length:.17g}")
        ET.SubElement(
            rod,
            "joint",
            name=f"leg{n}_slide",
            type="slide",
            axis="0 0 1",
            ref=f"{length + shift:.17g}",
            range=_numbers(travel * self.scale + shift),
        )
        _leg_inertial(rod, mp.rod, -mp.rod.offset)
        self._geom(rod, "ball", "ball")
        ET.SubElement(rod, "site", name=f"leg{n}_ball", size=f"{0.5 * self.sizes['ball']:.6g}")

    def _platform(self, world) -> None:
        si, mp = self.si, self.massprops
        body = ET.SubElement(world, "body", name="platform", pos=_numbers(si.reset_pose[:3]))
        ET.SubElement(body, "freejoint", name="platform")
        # Platform and payload as one rigid body, as hybridpm's dynamics combine them.
        _inertial(body, mp.moving)
        self._geom(body, "plate", "plate")
        for v in range(6):
            ET.SubElement(
                body,
                "site",
                name=f"leg{v + 1}_anchor",
                pos=_numbers(si.platform_points[v]),
                size=f"{0.5 * self.sizes['ball']:.6g}",
            )
        if mp.payload.mass > 0:
            ET.SubElement(
                body,
                "geom",
                name="payload",
                type="sphere",
                size=f"{self.sizes['ball']:.6g}",
                pos=_numbers(mp.payload.com),
                rgba=_numbers((*_COLORS["payload"], 1.0)),
                contype="0",
                conaffinity="0",
            )

    def _rods(self, root) -> None:
        tendon = ET.SubElement(root, "tendon")
        for v in range(6):
            kind = "motor" if v in MOTOR_LEGS else "piston"
            radius = self.sizes["rod" if kind == "motor" else "piston_rod"]
            rgba = _numbers((*_COLORS[f"{kind}_rod"], 1.0))
            rod = ET.SubElement(
                tendon, "spatial", name=f"leg{v + 1}_rod", width=f"{radius:.6g}", rgba=rgba
            )
            ET.SubElement(rod, "site", site=f"leg{v + 1}_rod_start")
            ET.SubElement(rod, "site", site=f"leg{v + 1}_ball")

    def _equalities(self, root) -> None:
        eq = ET.SubElement(root, "equality")
        for v in range(6):
            ET.SubElement(
                eq,
                "connect",
                name=f"leg{v + 1}_sphere",
                site1=f"leg{v + 1}_ball",
                site2=f"leg{v + 1}_anchor",
                # The stiffest stable time constant: two time steps.
                solref=f"{2 * self.timestep:.17g} 1",
                solimp=_numbers(SOLIMP),
            )

    def _actuators(self, root) -> None:
        act = ET.SubElement(root, "actuator")
        for k, name in enumerate(ACTUATORS):
            v = int(ACTUATOR_LEGS[k]) + 1
            joint = f"leg{v}_u1" if k < 3 else f"leg{v}_slide"
            extra = {}
            bounds = _numbers((-self.limits[k], self.limits[k]))
            if math.isfinite(self.limits[k]):
                extra["forcerange"] = bounds
            if self.gains is None:
                if math.isfinite(self.limits[k]):
                    extra["ctrlrange"] = bounds
                ET.SubElement(act, "motor", name=name, joint=joint, gear="1", **extra)
                continue
            kp, kd = self.gains[0][k], self.gains[1][k]
            ET.SubElement(
                act,
                "general",
                name=name,
                joint=joint,
                gear="1",
                gainprm="1",
                biastype="affine",
                biasprm=_numbers((0.0, -kp, -kd)),
                **extra,
            )

    def _sensors(self, root) -> None:
        sensor = ET.SubElement(root, "sensor")
        for kind, tag in (("pos", "actuatorpos"), ("vel", "actuatorvel"), ("force", "actuatorfrc")):
            for name in ACTUATORS:
                ET.SubElement(sensor, tag, name=f"{name}_{kind}", actuator=name)
        platform = {"objtype": "xbody", "objname": "platform"}
        ET.SubElement(sensor, "framepos", name="platform_pos", **platform)
        for axis in "xyz":
            ET.SubElement(sensor, f"frame{axis}axis", name=f"platform_{axis}axis", **platform)
        for v in range(1, 7):
            ET.SubElement(
                sensor,
                "framepos",
                name=f"leg{v}_gap",
                objtype="site",
                objname=f"leg{v}_ball",
                reftype="site",
                refname=f"leg{v}_anchor",
            )


@functools.lru_cache(maxsize=16)
def _mesh_assets(design: Design, scale: float) -> tuple[tuple[str, str, str], ...]:
    """(name, vertex, face) of the mesh assets, the app's parts in metres (kept, since the
    meshes take longer to make than the rest of the model)."""
    size = {k: v * scale for k, v in meshes.sizes(design).items()}
    closed = design.piston_range[0] * scale
    body = meshes.unit_rod()
    parts = [
        ("base", meshes.base_plate(design), scale),
        ("ujoints", meshes.universal_joints(design), scale),
        ("plate", meshes.platform_plate(design), scale),
        ("ball", meshes.ball(), size["ball"]),
    ]
    for motor, kind in ((True, "motor"), (False, "piston")):
        radius = size["housing"] * (0.8 if motor else 1.0)
        parts.append((f"{kind}_body", body, np.array([radius, radius, 0.45 * closed])))
    return tuple(
        (
            name,
            " ".join(f"{v:.9g}" for v in (np.asarray(mesh.vertices) * factor).ravel()),
            " ".join(str(int(i)) for i in np.asarray(mesh.faces).ravel()),
        )
        for name, mesh, factor in parts
    )


def _leg_inertial(body, part: LegBody, offset: float) -> None:
    moments = (part.transverse_inertia, part.transverse_inertia, part.axial_inertia)
    ET.SubElement(
        body,
        "inertial",
        pos=f"0 0 {offset:.17g}",
        mass=f"{part.mass:.17g}",
        diaginertia=_numbers(moments),
    )


def _inertial(body, part: RigidBody) -> None:
    i = part.inertia
    ET.SubElement(
        body,
        "inertial",
        pos=_numbers(part.com),
        mass=f"{part.mass:.17g}",
        fullinertia=_numbers((i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])),
    )
