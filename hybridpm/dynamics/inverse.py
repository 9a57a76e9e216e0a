"""Inverse dynamics of the hybrid manipulator: actuator efforts for a platform motion.

Two independent formulations, in SI units (the design, poses and twists are converted from
``length_unit``, metres per design unit, default mm):

- **Lagrange-Euler** (thesis eq. 5.4 to 5.11), in the actuator coordinates q (motor angles,
  piston lengths): T = qdot^T M(q) qdot / 2 with the configuration-dependent inertia
  factors M(q) = J^T M_p J + diag(I_1, I_2, I_3, m_4, m_5, m_6) (+ the leg bodies), and
  tau = M qddot + Mdot qdot - d/dq (qdot^T M qdot) / 2 + dV/dq.  The derivatives of M come
  from analytic derivatives of the forward Jacobian J along the configuration.
- **Newton-Euler**: m a_c and I alpha + omega x I omega of the platform at its centre of
  mass, mapped to the actuators through J^T, plus I_k thetaddot_k and m_k Lddot_k of the
  input links and the Newton-Euler wrenches of the leg bodies, mapped by virtual power.
  The actuator accelerations come from differentiating the closed-form inverse kinematics.

Input links follow the thesis's simplification: motor link k turns about its radial U-joint
axis with the motor speed; piston rod k is a point mass moving with the piston speed along
its leg (kinetic energy m_k Ldot^2 / 2, weight component along the leg).  The optional leg
bodies (``MassProperties.cylinder``, ``.rod``) are full rigid bodies turning with the legs.
Efforts are motor torques (N m, about increasing angle) and piston forces (N, extending).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.jacobian import constraint_jacobians
from ..kinematics.trajectory import Trajectory
from ..model.design import Design
from ..model.units import DEFAULT_LENGTH_UNIT
from ..model.vec3 import cross
from .lagrange import Lagrangian
from .legbodies import LegFrames
from .massprops import MassProperties
from .motion import (
    MotionState,
    has_legs,
    leg_inertia,
    leg_velocities,
    moving_body,
    require_massprops,
)
from .newton_euler import newton_euler_terms

#: Names of the inverse-dynamics formulations.
METHODS = ("newton-euler", "lagrange")


@dataclass(frozen=True)
class DynamicsResult:
    """Actuator efforts and motion along a trajectory, SI units.

    Attributes
    ----------
    times : array (N,)
        s.
    efforts : array (N, 6)
        Motor torques 1..3 (N m) then piston forces 1..3 (N).
    positions, rates, accelerations : array (N, 6)
        Motor angles (rad), rates (rad/s), accelerations (rad/s^2), then piston lengths (m),
        speeds (m/s), accelerations (m/s^2).
    """

    times: np.ndarray
    efforts: np.ndarray
    positions: np.ndarray
    rates: np.ndarray
    accelerations: np.ndarray

    @property
    def torques(self) -> np.ndarray:
        """Motor torques (N, 3), N m."""
        return self.efforts[:, :3]

    @property
    def forces(self) -> np.ndarray:
        """Piston forces (N, 3), N."""
        return self.efforts[:, 3:]

    @property
    def peak_efforts(self) -> np.ndarray:
        """Largest |effort| of each actuator over the trajectory, (6,)."""
        return np.max(np.abs(self.efforts), axis=0)

    @property
    def peak_rates(self) -> np.ndarray:
        """Largest |speed| of each actuator (rad/s, m/s), (6,)."""
        return np.max(np.abs(self.rates), axis=0)


def kinetic_energy(
    design: Design, massprops: MassProperties, poses, twists, length_unit=DEFAULT_LENGTH_UNIT
) -> np.ndarray:
    """Kinetic energy (J) of every moving part, (N,), from the body velocities directly."""
    require_massprops(massprops)
    motion = MotionState(design, poses, twists, length_unit=length_unit)
    mass, c, inertia = moving_body(motion, massprops)
    v, w = motion.twists[:, :3], motion.twists[:, 3:]
    v_com = v + cross(w, c)
    energy = 0.5 * mass * np.sum(v_com**2, axis=1) + 0.5 * np.einsum("ni,nij,nj->n", w, inertia, w)
    rates = np.einsum("nij,nj->ni", motion.jx, motion.twists) / motion.jq
    energy += 0.5 * (massprops.input_inertia * rates**2).sum(axis=1)
    if has_legs(massprops):
        frames = LegFrames(motion.state.leg, motion.design.derived.act_axes)
        z = motion.adot[:, :, None]
        pz, omega = frames.rates(z)
        v_cyl, v_rod = leg_velocities(massprops, z, pz)
        legs = massprops.cylinder.mass * np.sum(v_cyl**2, axis=-1) + massprops.rod.mass * np.sum(
            v_rod**2, axis=-1
        )
        legs += np.sum(omega * leg_inertia(frames, massprops, omega), axis=-1)
        energy += 0.5 * legs.sum(axis=(1, 2))
    return energy


def inverse_dynamics(
    design: Design,
    massprops: MassProperties,
    trajectory: Trajectory,
    length_unit=DEFAULT_LENGTH_UNIT,
    method: str = "newton-euler",
) -> DynamicsResult:
    """Actuator efforts and motion along a trajectory.

    Parameters
    ----------
    design : Design
        Lengths in the unit ``length_unit`` (metres per unit or a name, default mm).
    massprops : MassProperties
        SI mass properties.
    trajectory : Trajectory
        Times and poses in the design unit.
    method : str
        ``"newton-euler"`` (default, faster) or ``"lagrange"``; both agree to rounding.
    """
    require_massprops(massprops)
    if not isinstance(trajectory, Trajectory):
        raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    motion = MotionState(
        design, trajectory.poses, trajectory.twists, trajectory.twist_rates, length_unit
    )
    try:
        if method == "lagrange":
            tau, rates, accels = Lagrangian(motion, massprops).efforts()
        else:
            tau, rates, accels = newton_euler_terms(motion, massprops)
    except np.linalg.LinAlgError:
        t = trajectory.times[_first_singular(design, trajectory.poses)]
        raise ValueError(
            f"the trajectory passes a singular pose at t = {t:.4g} s: J_x is not invertible"
        ) from None
    return DynamicsResult(trajectory.times, tau, motion.q, rates, accels)


def _first_singular(design: Design, poses: np.ndarray) -> int:
    """Index of the first pose (N, 6) whose J_x is not finite or not of full rank."""
    jx, _ = constraint_jacobians(design, poses)
    finite = np.all(np.isfinite(jx), axis=(1, 2))
    regular = finite.copy()
    regular[finite] = np.linalg.matrix_rank(jx[finite]) == 6
    return int(np.argmin(regular))
