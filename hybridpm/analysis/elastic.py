"""The inputs of the stiffness analysis: actuator elasticity and static platform loads (SI).

- :class:`ActuatorStiffness`: every actuator is a linear spring on its own coordinate, a
  motor with a torsional stiffness k_theta (N m/rad: drive and gearbox), a piston with an
  axial stiffness k_p (N/m), given directly or as k_p = E A / L at the current leg length.
- :class:`PlatformLoad`: forces of constant direction at points of the platform (weight,
  a tool force), conservative, and optionally a *dead couple* (a moment constant in the
  base frame), which has no potential.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..dynamics.massprops import MassProperties

#: Default piston stiffness (N/m): a steel rod (E = 210 GPa) of 40 mm diameter, 2.6 m long.
DEFAULT_PISTON_STIFFNESS = 1.0e8
#: Default motor stiffness (N m/rad): a motor leg of the default design (stroke 2 m) at its
#: reset pose is then as stiff at its anchor as a default piston, k_p (2 m)^2
#: (:func:`hybridpm.analysis.stiffness.equal_motor_stiffness`).
DEFAULT_MOTOR_STIFFNESS = 4.0e8


def _positive_triple(name: str, value) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be one or three numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be one or three finite numbers > 0, got {value!r}")
    return arr


@dataclass(frozen=True)
class ActuatorStiffness:
    """Elasticity of the six actuators, SI.

    Parameters
    ----------
    motor : float or array (3,)
        Torsional stiffness k_theta of motors 1-3 (N m/rad).
    piston : float or array (3,), optional
        Axial stiffness k_p of pistons 1-3 (N/m).
    piston_rigidity : float or array (3,), optional
        Axial rigidity E A of the piston rods (N): k_p = E A / L with L the current length
        |A_v - B_v| of the leg (m).  Give exactly one of ``piston`` and ``piston_rigidity``.
    """

    motor: np.ndarray
    piston: np.ndarray | None = None
    piston_rigidity: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "motor", _positive_triple("motor stiffness", self.motor))
        if (self.piston is None) == (self.piston_rigidity is None):
            raise ValueError("give exactly one of piston stiffness and piston_rigidity (E A)")
        for name in ("piston", "piston_rigidity"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _positive_triple(name, getattr(self, name)))

    @classmethod
    def from_rod(cls, motor, young_modulus, area) -> ActuatorStiffness:
        """Motors of stiffness ``motor`` (N m/rad) and piston rods of Young's modulus
        ``young_modulus`` (Pa) and cross-section ``area`` (m^2): k_p = E A / L."""
        rigidity = _positive_triple("young_modulus", young_modulus) * _positive_triple("area", area)
        return cls(motor=motor, piston_rigidity=rigidity)

    def values(self, lengths: np.ndarray, *, stewart: bool = False) -> np.ndarray:
        """Spring constants (..., 6) in actuator order for leg lengths (..., 6) in m.

        For the Stewart counterpart all six legs are pistons; a motor leg takes the piston
        stiffness of its branch (legs 1 and 2 share branch 1, and so on).
        """
        piston = self.piston if self.piston is not None else self.piston_rigidity
        first = piston if stewart else self.motor
        k = np.empty(lengths.shape)
        k[..., :3], k[..., 3:] = first, piston
        if self.piston_rigidity is not None:
            legs = slice(0, 6) if stewart else slice(3, 6)
            k[..., legs] /= lengths[..., legs]
        return k


def _rows3(name: str, value) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float).reshape(-1, 3)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3-vectors, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


@dataclass(frozen=True)
class PlatformLoad:
    """A static load on the platform, SI.

    Parameters
    ----------
    forces : array (M, 3)
        Forces of constant direction and size in the base frame (N), acting at
    points : array (M, 3)
        these points of the platform, in the platform frame (m).
    couple : array (3,)
        A dead couple (N m): a moment constant in the base frame.  Forces at points are
        conservative; such a couple is not, and makes the stiffness matrix non-symmetric.
    """

    forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    couple: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        forces, points = _rows3("forces", self.forces), _rows3("points", self.points)
        if forces.shape != points.shape:
            raise ValueError(
                f"forces and points must pair up, got {len(forces)} forces and {len(points)} points"
            )
        couple = np.array(self.couple, dtype=float)
        if couple.shape != (3,) or not np.all(np.isfinite(couple)):
            raise ValueError(f"couple must be 3 finite numbers, got {self.couple!r}")
        object.__setattr__(self, "forces", forces)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "couple", couple)

    @classmethod
    def force(cls, force, point=(0.0, 0.0, 0.0)) -> PlatformLoad:
        """One force (N, base frame) at a platform point (m, platform frame)."""
        return cls(_rows3("force", force)[:1], _rows3("point", point)[:1])

    @classmethod
    def weight(cls, massprops: MassProperties) -> PlatformLoad:
        """The weight of the platform and payload, at their common centre of mass.

        The input links and leg bodies are not part of it: their weight acts on the legs.
        """
        body = massprops.moving
        if body.mass == 0.0:
            return cls()
        return cls.force(body.mass * massprops.gravity, body.com)

    def __add__(self, other: PlatformLoad) -> PlatformLoad:
        return PlatformLoad(
            np.concatenate([self.forces, other.forces]),
            np.concatenate([self.points, other.points]),
            self.couple + other.couple,
        )

    def scaled(self, factor: float) -> PlatformLoad:
        """The load with every force and the couple multiplied by ``factor``."""
        return PlatformLoad(self.forces * factor, self.points, self.couple * factor)

    @property
    def is_zero(self) -> bool:
        """True when the load exerts nothing."""
        return not (np.any(self.forces) or np.any(self.couple))

    @property
    def conservative(self) -> bool:
        """True without a dead couple: the load then has a potential."""
        return not np.any(self.couple)

    @property
    def total_force(self) -> np.ndarray:
        """Sum of the forces (3,), N."""
        return self.forces.sum(axis=0)

    @property
    def first_moment(self) -> np.ndarray:
        """P = sum p_j f_j^T (3, 3), N m: with it sum (R p_j) x f_j is the axial vector of
        R P and sum (R p_j) f_j^T = R P."""
        return self.points.T @ self.forces

    def wrench(self, R: np.ndarray) -> np.ndarray:
        """(force, moment about the platform origin) (N, 6) in the base frame, N and N m,
        for rotations R (N, 3, 3)."""
        B = R @ self.first_moment
        out = np.empty((len(R), 6))
        out[:, :3] = self.total_force
        out[:, 3] = B[:, 1, 2] - B[:, 2, 1]
        out[:, 4] = B[:, 2, 0] - B[:, 0, 2]
        out[:, 5] = B[:, 0, 1] - B[:, 1, 0]
        out[:, 3:] += self.couple
        return out
