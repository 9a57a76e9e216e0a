"""The MuJoCo model of a design (MJCF text, SI units, meshes embedded) and its state map.

Every leg is a chain from the base: a body at the U-joint centre B_v with two hinges (the
first U-joint axis u_v, then the second axis, which turns with the first) carrying the
leg's cylinder, and a child body on a slide along the leg carrying its rod.  The rod's end
is closed on the platform (a free body) by a ``connect`` equality at the spherical-joint
centre, so the six chains and the platform form the closed mechanism.

The joints read like hybridpm's actuator values: the first hinge turns about -u_v, the
sense in which the motor angle atan2(d . e2, d . e1) grows (:mod:`hybridpm.model.derived`),
and each joint's ``ref`` is its value in the reset pose, in which the model is built; so
the motor hinges read motor angles (radians, pi/2 at home, plus the offset), the piston
slides piston lengths (metres, plus the offset), and ``qpos0`` is the reset pose.  Positive
efforts are hybridpm's: torques towards increasing motor angle, forces extending a piston.
The actuators are Motor 1-3, then Piston 1-3 (``motor1`` .. ``piston3``).

Mass properties come from :class:`~hybridpm.dynamics.massprops.MassProperties`: the
platform and payload as one body (as hybridpm's dynamics combine them), the leg bodies
(cylinder, rod) on every leg, and the motor inertias I_1..3 as the armature of the motor
hinges (a rotor about a fixed axis, as in the thesis model).  MuJoCo needs positive mass on
every moving body, and its soft equalities hold well only if the legs are not too light (a
constraint opens in proportion to the acceleration a leg would have without it): massless
leg bodies (the thesis model) become light *stand-ins*, each ``STAND_IN_FRACTION`` of the
moving mass, and :attr:`MjcfModel.massprops` holds what the model carries, so hybridpm's
dynamics of that exact model can be compared or fed forward.  With the default fraction
the stand-ins change the efforts of a thesis-model motion by about 0.6 % of their peaks.
The thesis's point masses of the piston rods (``rod_mass``: kinetic energy m Ldot^2 / 2,
weight along the leg) have no rigid-body equivalent and are refused.

Geoms are the app's meshes (:mod:`hybridpm.model.meshes`), for drawing only: no geom
collides, so parts that touch by construction make no contacts; the rods are drawn as
tendons that stretch with their legs.  The spherical joints' cone limit is not a MuJoCo
joint limit (they are equalities); :mod:`hybridpm.dynamics.simulate` watches it with the
other limits.  Sensors give the actuator positions, speeds and efforts, the platform's
frame and every spherical joint's gap (names in :mod:`.mjcf_writer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from ..kinematics.inverse import leg_joints
from ..model import meshes
from ..model.design import Design
from ..model.legs import ACTUATOR_LEGS, MOTOR_LEGS
from ..model.pose import as_batch, euler_from_matrix, quaternion, wrap_angle
from ..model.units import DEFAULT_LENGTH_UNIT, length_scale, si_design
from .massprops import LegBody, MassProperties
from .mjcf_writer import mjcf_text

#: Mass of each stand-in leg body as a fraction of the moving mass (platform and payload).
STAND_IN_FRACTION = 1e-3
#: Default physics time step (s).
DEFAULT_TIMESTEP = 1e-3


@dataclass(frozen=True, eq=False)
class MjcfModel:
    """A design's MuJoCo model and the map between its state and hybridpm's.

    Attributes
    ----------
    xml : str
        The MJCF text: one self-contained file for ``mujoco.MjModel.from_xml_path``.
    model : mujoco.MjModel
        The compiled model.
    design : Design
        The design, in its own length unit.
    scale : float
        Metres per design length unit.
    massprops : MassProperties
        The mass properties the model carries (with the stand-in leg bodies, if any).
    stand_in : bool
        True when massless leg bodies were replaced by stand-ins.
    effort_limits : array (6,)
        |effort| limits (N m, N; inf when unlimited).
    """

    xml: str
    model: mujoco.MjModel
    design: Design
    scale: float
    massprops: MassProperties
    stand_in: bool
    effort_limits: np.ndarray
    _index: dict = field(repr=False)

    @property
    def platform_body(self) -> int:
        """Body id of ``platform``."""
        return self._index["platform_body"]

    @property
    def actuated_qpos(self) -> np.ndarray:
        """qpos addresses (6,) of the actuated joints, in actuator order."""
        return self._index["act_qpos"]

    @property
    def actuated_dofs(self) -> np.ndarray:
        """qvel addresses (6,) of the actuated joints, in actuator order."""
        return self._index["act_dof"]

    def sensor(self, name: str) -> slice:
        """Where sensor ``name`` (see :mod:`.mjcf_writer`) lies in ``MjData.sensordata``."""
        s = self.model.sensor(name)
        return slice(int(s.adr[0]), int(s.adr[0]) + int(s.dim[0]))

    def to_bytes(self) -> bytes:
        """The MJCF file's content (UTF-8), e.g. for a download."""
        return self.xml.encode("utf-8")

    def write(self, path) -> None:
        """Write the MJCF file to ``path``."""
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.xml)

    def qpos(self, poses) -> np.ndarray:
        """Generalized positions (nq,) or (N, nq) of the mechanism in ``poses``.

        ``poses`` (6,) or (N, 6) in the design unit and radians; every leg joint takes the
        value of the inverse kinematics, so the equalities hold exactly.
        """
        arr, single = as_batch(poses, 6)
        sd = si_design(self.design, self.scale)
        si = arr.copy()
        si[:, :3] *= self.scale
        reading = leg_joints(sd, si)  # a13, a24, a35 of every leg
        reading[:, MOTOR_LEGS, 0] += sd.derived.offsets[:3]
        reading[:, ACTUATOR_LEGS[3:], 2] += sd.derived.offsets[3:]
        idx = self._index
        # Each hinge stays on the turn of its reference value.
        ref = self.model.qpos0[idx["leg_qpos"][:, :2]]
        reading[..., :2] = ref + wrap_angle(reading[..., :2] - ref)
        q = np.tile(self.model.qpos0, (arr.shape[0], 1))
        q[:, idx["platform_qpos"][:3]] = si[:, :3]
        q[:, idx["platform_qpos"][3:]] = quaternion(si)
        q[:, idx["leg_qpos"]] = reading
        return q[0] if single else q

    def pose(self, data: mujoco.MjData) -> np.ndarray:
        """Platform pose (6,) from the body pose of ``data`` (kinematics computed)."""
        body = self.platform_body
        pose = np.empty(6)
        pose[:3] = data.xpos[body] / self.scale
        pose[3:] = euler_from_matrix(data.xmat[body].reshape(3, 3))
        return pose

    def set_state(self, data: mujoco.MjData, pose, twist=None) -> None:
        """Put ``data`` in ``pose`` moving with ``twist`` (design unit and radians, per s).

        The leg joint rates solve the velocity constraints of the equalities, so the state
        is consistent; ``mj_forward`` is run on it.
        """
        model, idx = self.model, self._index
        mujoco.mj_resetData(model, data)
        data.qpos[:] = self.qpos(pose)
        mujoco.mj_forward(model, data)
        if twist is None:
            return
        t = np.array(twist, dtype=float)
        t[:3] *= self.scale
        free = idx["platform_dof"]
        R = data.xmat[self.platform_body].reshape(3, 3)
        data.qvel[free[:3]] = t[:3]
        data.qvel[free[3:]] = R.T @ t[3:]  # a free joint's angular velocity is local
        jac = self.equality_jacobian(data)
        legs = idx["leg_dof"].ravel()
        data.qvel[legs] = np.linalg.solve(jac[:, legs], -jac[:, free] @ data.qvel[free])
        mujoco.mj_forward(model, data)

    def equality_jacobian(self, data: mujoco.MjData) -> np.ndarray:
        """Jacobian (18, nv) of the spherical-joint equalities at the state of ``data``."""
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        return data.efc_J.reshape(-1, self.model.nv)[rows]


def build_model(
    design: Design,
    massprops: MassProperties,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    max_torque=math.inf,
    max_force=math.inf,
    timestep: float = DEFAULT_TIMESTEP,
    gains: tuple | None = None,
) -> MjcfModel:
    """The MuJoCo model of ``design`` with ``massprops``.

    Parameters
    ----------
    design : Design
        Lengths in ``length_unit`` (metres per unit or a unit name; default mm).
    massprops : MassProperties
        SI mass properties; ``rod_mass`` must be zero (see the module docstring).
    max_torque, max_force : float or array (3,)
        |effort| limits of the motors (N m) and pistons (N), the actuators' ``forcerange``
        (and ``ctrlrange`` for plain motors); inf for none.
    timestep : float
        Physics time step (s).
    gains : (kp, kd), arrays (6,), optional
        Joint feedback built into the actuators, effort = ctrl - kp q - kd qdot (SI), as
        :mod:`.simulate` uses it; without it the actuators are plain motors.

    Raises
    ------
    ValueError
        On bad arguments, naming the field, or when MuJoCo cannot compile the model.
    """
    if isinstance(timestep, bool) or not isinstance(timestep, (int, float, np.number)):
        raise ValueError(f"timestep must be a number, got {timestep!r}")
    if not (math.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep must be positive and finite, got {timestep!r}")
    scale = length_scale(length_unit)
    limits = np.concatenate([_limits("max_torque", max_torque), _limits("max_force", max_force)])
    carried = model_massprops(design, massprops, scale)
    xml = mjcf_text(design, carried, scale, limits, float(timestep), gains)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise ValueError(f"MuJoCo cannot compile the model: {_one_line(exc)}") from None
    stand_in = carried is not massprops
    return MjcfModel(xml, model, design, scale, carried, stand_in, limits, _indices(model))


def load_model(path) -> mujoco.MjModel:
    """Load a model file (ValueError with MuJoCo's reason in one line if it cannot)."""
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ValueError(f"MuJoCo cannot load {path}: {_one_line(exc)}") from None


def _one_line(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return text.removeprefix("Error: ") or type(exc).__name__


def _limits(name: str, value) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be one number or three, got {value!r}") from None
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be positive (inf for none), got {value!r}")
    return arr


def model_massprops(
    design: Design, massprops: MassProperties, length_unit=DEFAULT_LENGTH_UNIT
) -> MassProperties:
    """The mass properties a model of ``design`` carries: ``massprops`` with stand-ins for
    massless leg bodies (thin tubes along the legs, each ``STAND_IN_FRACTION`` of the
    moving mass); ``massprops`` itself when it has none.

    Raises ValueError for mass properties MuJoCo cannot take (see the module docstring).
    """
    if not isinstance(design, Design):
        raise ValueError(f"design must be a Design, got {type(design).__name__}")
    if not isinstance(massprops, MassProperties):
        raise ValueError(f"massprops must be MassProperties, got {type(massprops).__name__}")
    if np.any(massprops.rod_mass != 0):
        raise ValueError(
            "massprops.rod_mass must be zero in a MuJoCo model: the thesis's point rod masses "
            "have no rigid-body equivalent; give the rods as massprops.rod"
        )
    if massprops.moving.mass <= 0:
        raise ValueError("massprops: the platform and payload need a positive mass")
    scale = length_scale(length_unit)
    closed = design.piston_range[0] * scale
    mass = STAND_IN_FRACTION * massprops.moving.mass
    radius = meshes.sizes(design)["housing"] * scale
    stand_in = LegBody.tube(mass, 0.9 * closed, radius, 0.45 * closed)
    changes = {
        name: stand_in for name in ("cylinder", "rod") if getattr(massprops, name).is_massless
    }
    return replace(massprops, **changes) if changes else massprops


def _indices(model: mujoco.MjModel) -> dict:
    def joint(name: str) -> tuple[int, int]:
        j = model.joint(name)
        return int(j.qposadr[0]), int(j.dofadr[0])

    leg_qpos = np.zeros((6, 3), dtype=int)
    leg_dof = np.zeros((6, 3), dtype=int)
    for v in range(6):
        for i, kind in enumerate(("u1", "u2", "slide")):
            leg_qpos[v, i], leg_dof[v, i] = joint(f"leg{v + 1}_{kind}")
    which = [0] * 3 + [2] * 3  # the motor's hinge, the piston's slide
    qadr, dadr = joint("platform")
    return {
        "platform_body": int(model.body("platform").id),
        "platform_qpos": np.arange(qadr, qadr + 7),
        "platform_dof": np.arange(dadr, dadr + 6),
        "leg_qpos": leg_qpos,
        "leg_dof": leg_dof,
        "act_qpos": leg_qpos[ACTUATOR_LEGS, which],
        "act_dof": leg_dof[ACTUATOR_LEGS, which],
    }
