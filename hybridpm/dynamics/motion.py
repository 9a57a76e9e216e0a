"""The SI kinematics of a batch of platform states, shared by the dynamics formulations.

:class:`MotionState` converts poses, twists and their rates to SI (see
:mod:`hybridpm.model.units`) and holds what every formulation reads: the actuator values,
the leg geometry, J_x and J_q, the rotation and the anchor velocities and accelerations.
The actuator rates and accelerations come from differentiating the closed-form inverse
kinematics twice.
"""

from __future__ import annotations

import numpy as np

from ..kinematics.inverse import inverse_kinematics
from ..kinematics.jacobian import LegState, constraint_jacobians
from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.units import DEFAULT_LENGTH_UNIT, si_design, si_linear
from ..model.vec3 import cross, dot, over_length
from .legbodies import LegFrames
from .massprops import MassProperties


class MotionState:
    """SI kinematics of a batch of platform states, shared by the formulations."""

    def __init__(
        self, design: Design, poses, twists=None, twist_rates=None, length_unit=DEFAULT_LENGTH_UNIT
    ):
        arr, _ = as_batch(poses, 6)
        n = arr.shape[0]
        if not np.all(np.isfinite(arr)):
            raise ValueError("poses must be finite")
        self.design = si_design(design, length_unit)
        self.poses = si_linear(arr, length_unit)
        self.twists = si_linear(rate_rows("twists", twists, n), length_unit)
        self.twist_rates = si_linear(rate_rows("twist_rates", twist_rates, n), length_unit)
        self.q = inverse_kinematics(self.design, self.poses)
        self.state = LegState(self.design, self.poses)
        self.jx, self.jq = constraint_jacobians(self.design, self.poses, self.q)
        self.rotation = rotation_matrix(self.poses)
        v, w = self.twists[:, None, :3], self.twists[:, None, 3:]
        arm = self.state.arm
        #: Anchor velocities and accelerations (N, 6, 3).
        self.adot = v + cross(w, arm)
        acc, alpha = self.twist_rates[:, None, :3], self.twist_rates[:, None, 3:]
        self.addot = acc + cross(alpha, arm) + cross(w, cross(w, arm))


def require_massprops(massprops) -> None:
    if not isinstance(massprops, MassProperties):
        raise ValueError(f"massprops must be MassProperties, got {type(massprops).__name__}")


def rate_rows(name: str, value, n: int) -> np.ndarray:
    if value is None:
        return np.zeros((n, 6))
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.shape != (n, 6) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{name} must be finite with shape ({n}, 6) like the poses, got {np.shape(value)}"
        )
    return arr


def moving_body(motion: MotionState, massprops: MassProperties):
    """Mass, centre of mass (N, 3) and inertia about it (N, 3, 3) of platform and payload."""
    body = massprops.moving
    R = motion.rotation
    return body.mass, R @ body.com, R @ body.inertia @ np.swapaxes(R, 1, 2)


def leg_inertia(frames: LegFrames, massprops: MassProperties, x: np.ndarray) -> np.ndarray:
    """Inertia of both leg bodies (about their centres of mass) applied to vectors x (N, 6, K, 3)."""
    axial = massprops.cylinder.axial_inertia + massprops.rod.axial_inertia
    transverse = massprops.cylinder.transverse_inertia + massprops.rod.transverse_inertia
    u = frames.u
    return transverse * x + (axial - transverse) * u * dot(u, x, keepdims=True)


def has_legs(massprops: MassProperties) -> bool:
    return not (massprops.cylinder.is_massless and massprops.rod.is_massless)


def leg_velocities(massprops: MassProperties, z: np.ndarray, pz: np.ndarray):
    """Centre-of-mass velocities of cylinder and rod from anchor velocities z and pz = udot."""
    return massprops.cylinder.offset * pz, z - massprops.rod.offset * pz


def actuator_rates(motion: MotionState) -> tuple[np.ndarray, np.ndarray]:
    """Actuator rates and accelerations by differentiating the closed-form IK twice."""
    state, ad, add = motion.state, motion.adot, motion.addot
    data = motion.design.derived
    # Motors: theta = atan2(a, b) + offset with a = d . e2, b = d . e1 for the leg vector d
    # (whose rates are the anchor's: the U-joint centre is fixed).
    d, Ad, Add = state.leg[:, :3], ad[:, :3], add[:, :3]
    a, da, dda = (dot(X, data.act_normals[:3]) for X in (d, Ad, Add))
    b, db, ddb = (dot(X, data.act_tangents[:3]) for X in (d, Ad, Add))
    # Undefined (NaN) for a motor leg on its axis (rho = 0) and a piston leg of zero length.
    rho2 = a * a + b * b
    theta_d = over_length(b * da - a * db, rho2)
    theta_dd = over_length(b * dda - a * ddb - 2 * theta_d * (a * da + b * db), rho2)
    # Pistons: L = |d|.
    d, dd, ddd = state.leg[:, 3:], ad[:, 3:], add[:, 3:]
    length = state.length[:, 3:]
    length_d = over_length(dot(d, dd), length)
    length_dd = over_length(dot(dd, dd) + dot(d, ddd) - length_d**2, length)
    rates = np.concatenate([theta_d, length_d], axis=1)
    accels = np.concatenate([theta_dd, length_dd], axis=1)
    return rates, accels


def actuator_motion(design: Design, poses, twists, twist_rates, length_unit=DEFAULT_LENGTH_UNIT):
    """Actuator positions, rates and accelerations for platform states, SI units.

    Parameters
    ----------
    poses, twists, twist_rates : array (N, 6)
        Poses (design unit, rad), twists (v, omega) and their rates (a, alpha) in the base
        frame (design unit per s and s^2, rad/s, rad/s^2), e.g. from a :class:`Trajectory`.

    Returns
    -------
    positions, rates, accelerations : arrays (N, 6)
        Motors in rad, rad/s, rad/s^2; pistons in m, m/s, m/s^2.
    """
    motion = MotionState(design, poses, twists, twist_rates, length_unit)
    return (motion.q, *actuator_rates(motion))
