"""Mass properties of the moving parts, in SI units (kg, m, kg m^2, m/s^2).

The thesis model (chapter 5) has the moving platform (mass, centre of mass, inertia), the
three rotating input links of the motors (inertia I_1..3 about their axes of rotation, the
radial U-joint axes) and the three translating input links of the pistons (masses m_4..6
with kinetic energy m V^2 / 2, V the piston speed).  The legs are taken as counterbalanced
and their inertia neglected.  Beyond the thesis, every leg may carry two axisymmetric bodies:
a cylinder fixed to its U-joint and a rod fixed to its spherical joint (they rotate with the
leg; the rod also slides along it).  Both are massless by default.

Every number given (masses, distances, motor inertias, gravity components) is at most
``MAX_MAGNITUDE`` (1e12 in SI units) in size, so that efforts stay finite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.units import DEFAULT_LENGTH_UNIT, length_scale

#: Largest size of a mass, distance, motor inertia or gravity component given (SI).
MAX_MAGNITUDE = 1e12
#: Standard gravity pointing down the base z axis (m/s^2).
STANDARD_GRAVITY = (0.0, 0.0, -9.81)


@dataclass(frozen=True)
class RigidBody:
    """A rigid body fixed to the platform.

    Parameters
    ----------
    mass : float
        kg, >= 0.
    com : array (3,)
        Centre of mass in the platform frame (m).
    inertia : array (3,) or (3, 3)
        Inertia tensor about the centre of mass in the platform frame (kg m^2), or its three
        principal moments along the platform axes.  Symmetric, positive semi-definite, obeying
        the triangle inequality; zero for a massless body.
    """

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self) -> None:
        mass = _nonnegative("mass", self.mass)
        com = _vector("com", self.com)
        inertia = np.array(self.inertia, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError(
                "inertia must be 3 finite moments or a finite 3x3 tensor, got "
                + repr(np.asarray(self.inertia).tolist())
            )
        scale = max(float(np.max(np.abs(inertia))), 1e-300)
        if np.max(np.abs(inertia - inertia.T)) > 1e-9 * scale:
            raise ValueError("inertia tensor must be symmetric")
        inertia = (inertia + inertia.T) / 2
        moments = np.linalg.eigvalsh(inertia)
        if moments[0] < -1e-9 * scale:
            raise ValueError(
                f"inertia tensor must be positive semi-definite, principal moments {moments}"
            )
        if moments[0] + moments[1] < moments[2] - 1e-9 * scale:
            raise ValueError(
                f"principal moments {moments} break the triangle inequality I1 + I2 >= I3"
            )
        if mass == 0 and np.any(inertia != 0):
            raise ValueError("a massless body cannot have inertia")
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "inertia", inertia)

    @classmethod
    def point(cls, mass: float, com=(0.0, 0.0, 0.0)) -> RigidBody:
        """A point mass (kg) at ``com`` (m, platform frame)."""
        return cls(mass, np.asarray(com, dtype=float), np.zeros((3, 3)))

    @classmethod
    def triangular_plate(cls, mass: float, circumradius: float) -> RigidBody:
        """A thin uniform equilateral plate in the platform plane, centred on the origin.

        The default platform: the triangle through the outer anchors, as iMIDAS drew it.  With
        R the circumradius (m), the moments are m R^2 / 8 about x and y and m R^2 / 4 about z.
        """
        r = _positive("circumradius", circumradius)
        m = _nonnegative("mass", mass)
        return cls(m, np.zeros(3), np.diag([m * r * r / 8, m * r * r / 8, m * r * r / 4]))

    def combined(self, other: RigidBody) -> RigidBody:
        """The two bodies as one: total mass, common centre of mass, parallel-axis inertia."""
        mass = self.mass + other.mass
        if mass == 0:
            return RigidBody()
        com = (self.mass * self.com + other.mass * other.com) / mass
        inertia = np.zeros((3, 3))
        for body in (self, other):
            d = body.com - com
            inertia += body.inertia + body.mass * (d @ d * np.eye(3) - np.outer(d, d))
        return RigidBody(mass, com, inertia)


@dataclass(frozen=True)
class LegBody:
    """An axisymmetric body on every leg (cylinder or rod), symmetric about the leg axis.

    Parameters
    ----------
    mass : float
        kg, >= 0.
    offset : float
        Distance of its centre of mass along the leg (m): for the cylinder from the U-joint
        centre towards the platform, for the rod from the spherical-joint centre towards the
        base.
    axial_inertia, transverse_inertia : float
        Moments of inertia about the leg axis and about a perpendicular axis through the
        centre of mass (kg m^2); axial <= 2 transverse (triangle inequality).
    """

    mass: float = 0.0
    offset: float = 0.0
    axial_inertia: float = 0.0
    transverse_inertia: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass", "offset", "axial_inertia", "transverse_inertia"):
            object.__setattr__(self, name, _nonnegative(name, getattr(self, name)))
        if self.axial_inertia > 2 * self.transverse_inertia * (1 + 1e-12):
            raise ValueError(
                "axial_inertia must not exceed twice transverse_inertia (triangle inequality)"
            )
        if self.mass == 0 and (self.axial_inertia or self.transverse_inertia):
            raise ValueError("a massless leg body cannot have inertia")

    @classmethod
    def tube(cls, mass: float, length: float, radius: float, offset: float) -> LegBody:
        """A thin-walled tube of ``length`` and ``radius`` (m) centred at ``offset`` (m)."""
        m, h, r = (
            _nonnegative("mass", mass),
            _positive("length", length),
            _positive("radius", radius),
        )
        return cls(m, offset, m * r * r, m * (r * r / 2 + h * h / 12))

    @property
    def is_massless(self) -> bool:
        """True when the body adds nothing to the dynamics."""
        return self.mass == 0


@dataclass(frozen=True)
class MassProperties:
    """Everything that moves, in SI units.

    Parameters
    ----------
    platform : RigidBody
        The moving platform.
    payload : RigidBody
        A load fixed to the platform (default none).
    motor_inertia : array (3,)
        I_1..3, inertias of the rotating input links about the motor axes (kg m^2).
    rod_mass : array (3,)
        m_4..6, masses of the translating input links of the pistons (kg): the thesis's
        point masses that move with the piston speed along the leg.
    gravity : array (3,)
        Gravitational acceleration in the base frame (m/s^2), default (0, 0, -9.81).
    cylinder, rod : LegBody
        Optional leg bodies on all six legs, beyond the thesis model (massless by default).
        A piston rod modelled here should not also be counted in ``rod_mass``.
    """

    platform: RigidBody = field(default_factory=RigidBody)
    payload: RigidBody = field(default_factory=RigidBody)
    motor_inertia: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rod_mass: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.array(STANDARD_GRAVITY))
    cylinder: LegBody = field(default_factory=LegBody)
    rod: LegBody = field(default_factory=LegBody)

    def __post_init__(self) -> None:
        for name, kind in (("platform", RigidBody), ("payload", RigidBody)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name} must be a RigidBody, got {getattr(self, name)!r}")
        for name in ("cylinder", "rod"):
            if not isinstance(getattr(self, name), LegBody):
                raise ValueError(f"{name} must be a LegBody, got {getattr(self, name)!r}")
        for name in ("motor_inertia", "rod_mass"):
            values = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (3,)).copy()
            if not np.all(np.isfinite(values)) or np.any(values < 0):
                raise ValueError(
                    f"{name} must be three finite numbers >= 0, got {getattr(self, name)!r}"
                )
            _bounded(name, values)
            object.__setattr__(self, name, values)
        object.__setattr__(self, "gravity", _vector("gravity", self.gravity))

    @classmethod
    def uniform(
        cls,
        mass: float,
        circumradius: float,
        payload: float = 0.0,
        payload_com=(0.0, 0.0, 0.0),
        **kwargs,
    ) -> MassProperties:
        """A uniform triangular platform (``RigidBody.triangular_plate``) with a point payload.

        ``mass`` and ``payload`` in kg, ``circumradius`` (the outer platform radius) and
        ``payload_com`` (platform frame) in m; other fields as keyword arguments.
        """
        return cls(
            platform=RigidBody.triangular_plate(mass, circumradius),
            payload=RigidBody.point(payload, payload_com),
            **kwargs,
        )

    @classmethod
    def of_design(
        cls,
        design,
        mass: float,
        payload: float = 0.0,
        payload_offset=(0.0, 0.0, 0.0),
        length_unit=DEFAULT_LENGTH_UNIT,
        **kwargs,
    ) -> MassProperties:
        """:meth:`uniform` for ``design``: the plate through its outer platform anchors, the
        payload at ``payload_offset`` (platform frame, design unit); other fields (kg,
        kg m^2, m/s^2) as keyword arguments.  What the ``dynamics`` command builds."""
        scale = length_scale(length_unit)
        return cls.uniform(
            mass,
            design.platform_outer * scale,
            payload=payload,
            payload_com=np.asarray(payload_offset, dtype=float) * scale,
            **kwargs,
        )

    @property
    def moving(self) -> RigidBody:
        """Platform and payload as one rigid body."""
        return self.platform.combined(self.payload)

    @property
    def input_inertia(self) -> np.ndarray:
        """diag(I_1, I_2, I_3, m_4, m_5, m_6) of the thesis's input links, shape (6,)."""
        return np.concatenate([self.motor_inertia, self.rod_mass])


def _bounded(name: str, values) -> None:
    size = float(np.max(np.abs(values), initial=0.0))
    if size > MAX_MAGNITUDE:
        raise ValueError(f"{name} must be at most {MAX_MAGNITUDE:g} (SI units), got {size:g}")


def _nonnegative(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    _bounded(name, value)
    return float(value)


def _positive(name: str, value) -> float:
    value = _nonnegative(name, value)
    if value == 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return value


def _vector(name: str, value) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    _bounded(name, arr)
    return arr
