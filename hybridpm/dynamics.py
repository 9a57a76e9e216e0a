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

from .design import MOTOR_LEGS, TANGENT_AXES, Design
from .jacobian import LegState, constraint_jacobians, motor_inplane, motor_normals
from .kinematics import inverse_kinematics
from .legbodies import LegFrames
from .massprops import MassProperties
from .pose import as_batch, rotation_matrix
from .statics import holding_from_state, transpose_map
from .trajectory import Trajectory
from .units import DEFAULT_LENGTH_UNIT, si_design, si_linear
from .vec3 import cross, dot

#: Names of the inverse-dynamics formulations.
METHODS = ("newton-euler", "lagrange")

_TANGENT_M = TANGENT_AXES[MOTOR_LEGS]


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


class _Motion:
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
        self.twists = si_linear(_rows("twists", twists, n), length_unit)
        self.twist_rates = si_linear(_rows("twist_rates", twist_rates, n), length_unit)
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


def _require(massprops) -> None:
    if not isinstance(massprops, MassProperties):
        raise ValueError(f"massprops must be MassProperties, got {type(massprops).__name__}")


def _rows(name: str, value, n: int) -> np.ndarray:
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


def _moving_body(motion: _Motion, massprops: MassProperties):
    """Mass, centre of mass (N, 3) and inertia about it (N, 3, 3) of platform and payload."""
    body = massprops.moving
    R = motion.rotation
    return body.mass, R @ body.com, R @ body.inertia @ np.swapaxes(R, 1, 2)


def _leg_inertia(frames: LegFrames, massprops: MassProperties, x: np.ndarray) -> np.ndarray:
    """Inertia of both leg bodies (about their centres of mass) applied to vectors x (N, 6, K, 3)."""
    axial = massprops.cylinder.axial_inertia + massprops.rod.axial_inertia
    transverse = massprops.cylinder.transverse_inertia + massprops.rod.transverse_inertia
    u = frames.u
    return transverse * x + (axial - transverse) * u * dot(u, x, keepdims=True)


def _has_legs(massprops: MassProperties) -> bool:
    return not (massprops.cylinder.is_massless and massprops.rod.is_massless)


def _leg_velocities(massprops: MassProperties, z: np.ndarray, pz: np.ndarray):
    """Centre-of-mass velocities of cylinder and rod from anchor velocities z and pz = udot."""
    return massprops.cylinder.offset * pz, z - massprops.rod.offset * pz


# ---------------------------------------------------------------- actuator kinematics


def _actuator_motion(motion: _Motion) -> tuple[np.ndarray, np.ndarray]:
    """Actuator rates and accelerations by differentiating the closed-form IK twice."""
    state, ad, add = motion.state, motion.adot, motion.addot
    # Motors: theta = atan2(a, b) with a = A_z, b = A . tangent.
    A, Ad, Add = state.anchor[:, :3], ad[:, :3], add[:, :3]
    a, da, dda = A[..., 2], Ad[..., 2], Add[..., 2]
    b, db, ddb = (dot(X, _TANGENT_M) for X in (A, Ad, Add))
    rho2 = a * a + b * b
    theta_d = (b * da - a * db) / rho2
    theta_dd = (b * dda - a * ddb) / rho2 - 2 * theta_d * (a * da + b * db) / rho2
    # Pistons: L = |d|.
    d, dd, ddd = state.leg[:, 3:], ad[:, 3:], add[:, 3:]
    length = state.length[:, 3:]
    length_d = dot(d, dd) / length
    length_dd = (dot(dd, dd) + dot(d, ddd) - length_d**2) / length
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
    motion = _Motion(design, poses, twists, twist_rates, length_unit)
    return (motion.q, *_actuator_motion(motion))


# ---------------------------------------------------------------- Newton-Euler


def _newton_euler(
    motion: _Motion, massprops: MassProperties
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = massprops.gravity
    mass, c, inertia = _moving_body(motion, massprops)
    w, alpha = motion.twists[:, 3:], motion.twist_rates[:, 3:]
    a_com = motion.twist_rates[:, :3] + cross(alpha, c) + cross(w, cross(w, c))
    force = mass * (a_com - g)
    moment = np.einsum("nij,nj->ni", inertia, alpha)
    moment += cross(w, np.einsum("nij,nj->ni", inertia, w))
    wrench = np.concatenate([force, moment + cross(c, force)], axis=1)
    rates, accels = _actuator_motion(motion)
    if _has_legs(massprops):
        wrench += _leg_wrench(motion, massprops)
    tau = transpose_map(motion.jx, motion.jq, wrench)
    tau += massprops.input_inertia * accels
    # The thesis rods move along their legs: only the weight component along the leg acts.
    unit = motion.state.leg[:, 3:] / motion.state.length[:, 3:, None]
    tau[:, 3:] -= massprops.rod_mass * dot(unit, g)
    return tau, rates, accels


def _leg_wrench(motion: _Motion, massprops: MassProperties) -> np.ndarray:
    """Newton-Euler wrenches of the leg bodies (weight included), reduced to the platform."""
    state = motion.state
    frames = LegFrames(state.leg)
    z = motion.adot[:, :, None, :]
    zz = motion.addot[:, :, None, :]
    _, omega = frames.rates(z)
    dpz, domega = frames.rate_derivatives(z, z)
    pz2, omega2 = frames.rates(zz)
    udd, leg_alpha = dpz + pz2, domega + omega2
    a_cyl, a_rod = _leg_velocities(massprops, zz, udd)
    moment = _leg_inertia(frames, massprops, leg_alpha)
    moment += cross(omega, _leg_inertia(frames, massprops, omega))
    cyl, rod, g = massprops.cylinder, massprops.rod, massprops.gravity
    f = frames.anchor_forces(
        cyl.mass * (a_cyl - g), rod.mass * (a_rod - g), moment, cyl.offset, rod.offset
    )[:, :, 0]
    return np.concatenate([f.sum(axis=1), cross(state.arm, f).sum(axis=1)], axis=1)


# ---------------------------------------------------------------- Lagrange-Euler


def _jacobian_derivative(motion: _Motion, delta, dq, y, s) -> np.ndarray:
    """(D_delta J) y: change of the forward Jacobian along configuration changes, times y.

    Each of K pairs (last axis) holds a configuration change (platform twist ``delta``
    (N, 6, K) with actuator change ``dq`` (N, 6, K)), an actuator-rate vector ``y`` (N, 6, K)
    and its twist ``s`` = J y.  From J = J_x^-1 diag(J_q):
    (D J) y = J_x^-1 ((D J_q) y - (D J_x) s).
    """
    state = motion.state
    arm = state.arm[:, :, None, :]
    dv, dw = _split(delta)
    sv, sw = _split(s)
    darm = cross(dw, arm)
    d_anchor = dv + darm
    s_anchor = sv + cross(sw, arm)
    turn = cross(sw, darm)
    theta = motion.q[:, :3]
    normal = motor_normals(theta)[:, :, None, :]
    inplane = motor_inplane(theta)[:, :, None, :]
    m_anchor, m_turn = d_anchor[:, :3], turn[:, :3]
    motor = (
        dot(m_anchor, inplane) * y[:, :3]
        + dq[:, :3] * dot(inplane, s_anchor[:, :3])
        - dot(normal, m_turn)
    )
    length = state.length[:, 3:, None, None]
    u = state.leg[:, 3:, None, :] / length
    p_anchor = d_anchor[:, 3:]
    du = (p_anchor - u * dot(u, p_anchor, keepdims=True)) / length
    piston = -dot(du, s_anchor[:, 3:]) - dot(u, turn[:, 3:])
    return np.linalg.solve(motion.jx, np.concatenate([motor, piston], axis=1))


def _split(twists: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Linear and angular parts of twists (N, 6, K) as (N, 1, K, 3) each, for the legs axis."""
    t = np.swapaxes(twists, 1, 2)[:, None]
    return t[..., :3], t[..., 3:]


def _platform_momentum(mass, c, inertia_o, t) -> np.ndarray:
    """M_p t for twists t (N, 6, K) about the platform origin: (m v_c, m c x v + I_o omega)."""
    v, w = t[:, :3], t[:, 3:]
    cc = c[:, :, None]
    lin = mass * (v + np.cross(w, cc, axis=1))
    ang = mass * np.cross(cc, v, axis=1) + inertia_o @ w
    return np.concatenate([lin, ang], axis=1)


def _platform_momentum_derivative(mass, c, inertia_o, t, dw) -> np.ndarray:
    """Change of M_p t (t (N, 6) fixed) when the platform turns by dw (N, 3, K)."""
    v, w = t[:, :3, None], t[:, 3:, None]
    dc = np.cross(dw, c[:, :, None], axis=1)
    lin = mass * np.cross(w, dc, axis=1)
    ang = mass * np.cross(dc, v, axis=1)
    ang += np.cross(dw, inertia_o @ w, axis=1) - inertia_o @ np.cross(dw, w, axis=1)
    return np.concatenate([lin, ang], axis=1)


def _anchor_velocities(arm, s) -> np.ndarray:
    """Anchor velocities K_A y = s_v + s_omega x arm (N, 6, K, 3) for twists s = J y (N, 6, K)."""
    sv, sw = _split(s)
    return sv + cross(sw, arm)


def _anchor_rate_change(arm, r, s, dw) -> np.ndarray:
    """Change of the anchor velocities K_A y when the configuration changes.

    ``r`` (N, 6, K) is the change (D J) y of the twist s = J y (N, 6, K); ``dw`` (N, 3, K)
    the platform rotation of the change, which turns the anchor arms.
    """
    sw = _split(s)[1]
    turn = np.swapaxes(dw, 1, 2)[:, None]
    return _anchor_velocities(arm, r) + cross(sw, cross(turn, arm))


class _Lagrangian:
    """Inertia factors M(q) and their derivatives along a motion (thesis eq. 5.8 to 5.11).

    The leg bodies enter through their velocity triples (v_cyl, v_rod, omega), linear in the
    anchor velocities; :meth:`_leg_gram` is their kinetic-energy inner product.
    """

    def __init__(self, motion: _Motion, massprops: MassProperties):
        self.motion, self.massprops = motion, massprops
        jx, jq = motion.jx, motion.jq
        eye = np.broadcast_to(np.eye(6), jx.shape)
        #: Forward Jacobian (N, 6, 6): twist = J qdot.
        self.J = np.linalg.solve(jx, eye) * jq[:, None, :]
        self.mass, self.c, inertia_c = _moving_body(motion, massprops)
        cx = _skew(self.c)
        self.inertia_o = inertia_c - self.mass * cx @ cx
        self.arm = motion.state.arm[:, :, None]
        self.frames = LegFrames(motion.state.leg) if _has_legs(massprops) else None
        if self.frames is not None:
            #: Anchor velocities of unit actuator rates, the columns of K_A: (N, 6, 6, 3).
            self.anchor_cols = _anchor_velocities(self.arm, self.J)
            self.leg_cols = self._leg_velocity(self.anchor_cols)

    def _leg_velocity(self, z):
        """(v_cyl, v_rod, omega) of the leg bodies for anchor velocities z (N, 6, K, 3)."""
        pz, omega = self.frames.rates(z)
        return (*_leg_velocities(self.massprops, z, pz), omega)

    def _leg_change(self, x, z, dz):
        """Change of the velocity triple of anchor velocities z when the anchors move by x
        and z itself changes by dz (all (N, 6, K, 3))."""
        dpz, domega = self.frames.rate_derivatives(x, z)
        pz, omega = self.frames.rates(dz)
        return (*_leg_velocities(self.massprops, dz, dpz + pz), domega + omega)

    def _leg_gram(self, a, b) -> np.ndarray:
        """Kinetic-energy products of velocity triples a (K of them) and b (L), summed over
        the legs: (N, K, L)."""
        mp = self.massprops
        out = mp.cylinder.mass * np.einsum("nvki,nvli->nkl", a[0], b[0])
        out += mp.rod.mass * np.einsum("nvki,nvli->nkl", a[1], b[1])
        out += np.einsum("nvki,nvli->nkl", a[2], _leg_inertia(self.frames, mp, b[2]))
        return out

    def matrix(self) -> np.ndarray:
        """M(q) = J^T M_p J + diag(I_1..3, m_4..6) + the leg bodies, (N, 6, 6)."""
        J = self.J
        M = np.swapaxes(J, 1, 2) @ _platform_momentum(self.mass, self.c, self.inertia_o, J)
        M += np.diag(self.massprops.input_inertia)
        if self.frames is not None:
            M += self._leg_gram(self.leg_cols, self.leg_cols)
        return M

    def efforts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """tau = M qddot + Mdot qdot - d/dq (qdot^T M qdot) / 2 + dV/dq, with qdot, qddot."""
        motion, J = self.motion, self.J
        t, tdot = motion.twists, motion.twist_rates
        jx, jq = motion.jx, motion.jq
        qdot = np.einsum("nij,nj->ni", jx, t) / jq
        eye = np.broadcast_to(np.eye(6), J.shape)
        rep_t = np.repeat(t[:, :, None], 6, axis=2)
        rep_qdot = np.repeat(qdot[:, :, None], 6, axis=2)
        # Pairs 0..5: (dJ/dq_k) qdot, the configuration moved by actuator k alone;
        # pairs 6..11: (dJ/dt) e_i, the configuration moved along the motion.
        r = _jacobian_derivative(
            motion,
            np.concatenate([J, rep_t], axis=2),
            np.concatenate([eye, rep_qdot], axis=2),
            np.concatenate([rep_qdot, eye], axis=2),
            np.concatenate([rep_t, J], axis=2),
        )
        dj_dq, jdot = r[..., :6], r[..., 6:]
        jdot_qdot = np.einsum("nij,nj->ni", jdot, qdot)
        # t = J qdot, so tdot = J qddot + Jdot qdot.
        qddot = np.einsum("nij,nj->ni", jx, tdot - jdot_qdot) / jq
        m, c, io = self.mass, self.c, self.inertia_o
        jt = np.swapaxes(J, 1, 2)
        momentum = _platform_momentum(m, c, io, t[:, :, None])[..., 0]
        # Mdot qdot = Jdot^T M_p t + J^T Mdot_p t + J^T M_p Jdot qdot.
        mdot_qdot = np.einsum("nri,nr->ni", jdot, momentum)
        mdot_p_t = _platform_momentum_derivative(m, c, io, t, t[:, 3:, None])[..., 0]
        mdot_qdot += np.einsum("nir,nr->ni", jt, mdot_p_t)
        mp_jdot = _platform_momentum(m, c, io, jdot_qdot[:, :, None])[..., 0]
        mdot_qdot += np.einsum("nir,nr->ni", jt, mp_jdot)
        # d/dq_k (qdot^T M qdot) / 2 = ((dJ/dq_k) qdot) . M_p t + t . (dM_p/dq_k) t / 2.
        half_grad = np.einsum("nrk,nr->nk", dj_dq, momentum)
        dmp_t = _platform_momentum_derivative(m, c, io, t, J[:, 3:])
        half_grad += 0.5 * np.einsum("nr,nrk->nk", t, dmp_t)
        if self.frames is not None:
            legs_mdot, legs_grad = self._leg_terms(t, qdot, dj_dq, jdot)
            mdot_qdot += legs_mdot
            half_grad += legs_grad
        tau = np.einsum("nij,nj->ni", self.matrix(), qddot) + mdot_qdot - half_grad
        tau += holding_from_state(self.massprops, motion.poses, motion.state, jx, jq)
        return tau, qdot, qddot

    def _leg_terms(self, t, qdot, dj_dq, jdot):
        """Leg-body parts of Mdot qdot and of d/dq (qdot^T M qdot) / 2, (N, 6) each."""
        mp, frames, arm = self.massprops, self.frames, self.arm
        cols, cols_vel = self.anchor_cols, self.leg_cols
        z = np.broadcast_to(self.motion.adot[:, :, None], cols.shape)
        vel = self._leg_velocity(self.motion.adot[:, :, None])
        omega = vel[2]
        u = frames.u
        udot = frames.rates(self.motion.adot[:, :, None])[0]
        spin = mp.cylinder.axial_inertia + mp.rod.axial_inertia
        spin -= mp.cylinder.transverse_inertia + mp.rod.transverse_inertia
        # d/dt of K_b e_i: the anchors move with z and K_A e_i changes along the motion.
        dcols = _anchor_rate_change(arm, jdot, self.J, np.repeat(t[:, 3:, None], 6, axis=2))
        kdot = self._leg_change(z, cols, dcols)
        kdot_qdot = tuple(np.einsum("nvki,nk->nvi", part, qdot)[:, :, None] for part in kdot)
        mdot_qdot = self._leg_gram(kdot, vel)[..., 0] + self._leg_gram(cols_vel, kdot_qdot)[:, :, 0]
        # Mdot_b omega: the leg inertia turns with the leg, d(I) = spin (du u^T + u du^T).
        u_w = dot(u, omega, keepdims=True)
        turned = spin * (udot * u_w + u * dot(udot, omega, keepdims=True))
        mdot_qdot += np.einsum("nvki,nvi->nk", cols_vel[2], turned[:, :, 0])
        # d/dq_k: the anchors move by K_A e_k, and K_A qdot changes by dz.
        dz = _anchor_rate_change(arm, dj_dq, np.repeat(t[:, :, None], 6, axis=2), self.J[:, 3:])
        dk = self._leg_change(cols, z, dz)
        half_grad = self._leg_gram(dk, vel)[..., 0]
        du = frames.rates(cols)[0]
        half_grad += spin * np.einsum("nvki,nvi->nk", du, (omega * u_w)[:, :, 0])
        return mdot_qdot, half_grad


def lagrange_euler(
    design: Design,
    massprops: MassProperties,
    poses,
    twists,
    twist_rates,
    length_unit=DEFAULT_LENGTH_UNIT,
) -> np.ndarray:
    """Efforts (N, 6) by the Lagrange-Euler equations in actuator coordinates.

    ``poses``, ``twists``, ``twist_rates`` (N, 6) as for :func:`actuator_motion`.
    """
    _require(massprops)
    return _Lagrangian(
        _Motion(design, poses, twists, twist_rates, length_unit), massprops
    ).efforts()[0]


def newton_euler(
    design: Design,
    massprops: MassProperties,
    poses,
    twists,
    twist_rates,
    length_unit=DEFAULT_LENGTH_UNIT,
) -> np.ndarray:
    """Efforts (N, 6) by Newton-Euler of the platform and the leg bodies, mapped by J^T."""
    _require(massprops)
    return _newton_euler(_Motion(design, poses, twists, twist_rates, length_unit), massprops)[0]


def mass_matrix(
    design: Design, massprops: MassProperties, poses, length_unit=DEFAULT_LENGTH_UNIT
) -> np.ndarray:
    """Inertia factors M(q) (thesis eq. 5.8), (6, 6) or (N, 6, 6), SI units.

    Kinetic energy T = qdot^T M qdot / 2 for actuator rates qdot (rad/s, m/s).
    """
    _require(massprops)
    arr, single = as_batch(poses, 6)
    M = _Lagrangian(_Motion(design, arr, length_unit=length_unit), massprops).matrix()
    return M[0] if single else M


def kinetic_energy(
    design: Design, massprops: MassProperties, poses, twists, length_unit=DEFAULT_LENGTH_UNIT
) -> np.ndarray:
    """Kinetic energy (J) of every moving part, (N,), from the body velocities directly."""
    _require(massprops)
    motion = _Motion(design, poses, twists, length_unit=length_unit)
    mass, c, inertia = _moving_body(motion, massprops)
    v, w = motion.twists[:, :3], motion.twists[:, 3:]
    v_com = v + cross(w, c)
    energy = 0.5 * mass * np.sum(v_com**2, axis=1) + 0.5 * np.einsum("ni,nij,nj->n", w, inertia, w)
    rates = np.einsum("nij,nj->ni", motion.jx, motion.twists) / motion.jq
    energy += 0.5 * (massprops.input_inertia * rates**2).sum(axis=1)
    if _has_legs(massprops):
        frames = LegFrames(motion.state.leg)
        z = motion.adot[:, :, None]
        pz, omega = frames.rates(z)
        v_cyl, v_rod = _leg_velocities(massprops, z, pz)
        legs = massprops.cylinder.mass * np.sum(v_cyl**2, axis=-1) + massprops.rod.mass * np.sum(
            v_rod**2, axis=-1
        )
        legs += np.sum(omega * _leg_inertia(frames, massprops, omega), axis=-1)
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
    _require(massprops)
    if not isinstance(trajectory, Trajectory):
        raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    motion = _Motion(
        design, trajectory.poses, trajectory.twists, trajectory.twist_rates, length_unit
    )
    try:
        if method == "lagrange":
            tau, rates, accels = _Lagrangian(motion, massprops).efforts()
        else:
            tau, rates, accels = _newton_euler(motion, massprops)
    except np.linalg.LinAlgError:
        raise ValueError("the trajectory passes a singular pose: J_x is not invertible") from None
    return DynamicsResult(trajectory.times, tau, motion.q, rates, accels)


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out
