"""Inverse dynamics by Lagrange-Euler (thesis eq. 5.4 to 5.11), in the actuator coordinates.

T = qdot^T M(q) qdot / 2 with the configuration-dependent inertia factors
M(q) = J^T M_p J + diag(I_1, I_2, I_3, m_4, m_5, m_6) (+ the leg bodies), and
tau = M qddot + Mdot qdot - d/dq (qdot^T M qdot) / 2 + dV/dq.  The derivatives of M come
from analytic derivatives of the forward Jacobian J along the configuration.
"""

from __future__ import annotations

import numpy as np

from ..kinematics.jacobian import motor_inplane, motor_normals, solve_regular
from ..model.design import Design
from ..model.pose import as_batch
from ..model.units import DEFAULT_LENGTH_UNIT
from ..model.vec3 import cross, dot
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
from .statics import holding_from_state


def _jacobian_derivative(motion: MotionState, delta, dq, y, s) -> np.ndarray:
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
    normal = motor_normals(motion.design, theta)[:, :, None, :]
    inplane = motor_inplane(motion.design, theta)[:, :, None, :]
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
    return solve_regular(motion.jx, np.concatenate([motor, piston], axis=1))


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


class Lagrangian:
    """Inertia factors M(q) and their derivatives along a motion (thesis eq. 5.8 to 5.11).

    The leg bodies enter through their velocity triples (v_cyl, v_rod, omega), linear in the
    anchor velocities; :meth:`_leg_gram` is their kinetic-energy inner product.
    """

    def __init__(self, motion: MotionState, massprops: MassProperties):
        self.motion, self.massprops = motion, massprops
        jx, jq = motion.jx, motion.jq
        eye = np.broadcast_to(np.eye(6), jx.shape)
        #: Forward Jacobian (N, 6, 6): twist = J qdot.
        self.J = solve_regular(jx, eye) * jq[:, None, :]
        self.mass, self.c, inertia_c = moving_body(motion, massprops)
        cx = _skew(self.c)
        self.inertia_o = inertia_c - self.mass * cx @ cx
        self.arm = motion.state.arm[:, :, None]
        self.frames = (
            LegFrames(motion.state.leg, motion.design.derived.act_axes)
            if has_legs(massprops)
            else None
        )
        if self.frames is not None:
            #: Anchor velocities of unit actuator rates, the columns of K_A: (N, 6, 6, 3).
            self.anchor_cols = _anchor_velocities(self.arm, self.J)
            self.leg_cols = self._leg_velocity(self.anchor_cols)

    def _leg_velocity(self, z):
        """(v_cyl, v_rod, omega) of the leg bodies for anchor velocities z (N, 6, K, 3)."""
        pz, omega = self.frames.rates(z)
        return (*leg_velocities(self.massprops, z, pz), omega)

    def _leg_change(self, x, z, dz):
        """Change of the velocity triple of anchor velocities z when the anchors move by x
        and z itself changes by dz (all (N, 6, K, 3))."""
        dpz, domega = self.frames.rate_derivatives(x, z)
        pz, omega = self.frames.rates(dz)
        return (*leg_velocities(self.massprops, dz, dpz + pz), domega + omega)

    def _leg_gram(self, a, b) -> np.ndarray:
        """Kinetic-energy products of velocity triples a (K of them) and b (L), summed over
        the legs: (N, K, L)."""
        mp = self.massprops
        out = mp.cylinder.mass * np.einsum("nvki,nvli->nkl", a[0], b[0])
        out += mp.rod.mass * np.einsum("nvki,nvli->nkl", a[1], b[1])
        out += np.einsum("nvki,nvli->nkl", a[2], leg_inertia(self.frames, mp, b[2]))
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
        tau += holding_from_state(motion.design, self.massprops, motion.poses, motion.state, jx, jq)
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
    require_massprops(massprops)
    return Lagrangian(
        MotionState(design, poses, twists, twist_rates, length_unit), massprops
    ).efforts()[0]


def mass_matrix(
    design: Design, massprops: MassProperties, poses, length_unit=DEFAULT_LENGTH_UNIT
) -> np.ndarray:
    """Inertia factors M(q) (thesis eq. 5.8), (6, 6) or (N, 6, 6), SI units.

    Kinetic energy T = qdot^T M qdot / 2 for actuator rates qdot (rad/s, m/s).
    """
    require_massprops(massprops)
    arr, single = as_batch(poses, 6)
    M = Lagrangian(MotionState(design, arr, length_unit=length_unit), massprops).matrix()
    return M[0] if single else M


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out
