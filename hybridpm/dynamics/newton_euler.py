"""Inverse dynamics by Newton-Euler.

m a_c and I alpha + omega x I omega of the platform at its centre of mass, mapped to the
actuators through J^T, plus I_k thetaddot_k and m_k Lddot_k of the input links and the
Newton-Euler wrenches of the leg bodies, mapped by virtual power.
"""

from __future__ import annotations

import numpy as np

from ..model.design import Design
from ..model.units import DEFAULT_LENGTH_UNIT
from ..model.vec3 import cross, dot
from .legbodies import LegFrames
from .massprops import MassProperties
from .motion import (
    MotionState,
    actuator_rates,
    has_legs,
    leg_inertia,
    leg_velocities,
    moving_body,
    require_massprops,
)
from .statics import transpose_map


def newton_euler_terms(
    motion: MotionState, massprops: MassProperties
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = massprops.gravity
    mass, c, inertia = moving_body(motion, massprops)
    w, alpha = motion.twists[:, 3:], motion.twist_rates[:, 3:]
    a_com = motion.twist_rates[:, :3] + cross(alpha, c) + cross(w, cross(w, c))
    force = mass * (a_com - g)
    moment = np.einsum("nij,nj->ni", inertia, alpha)
    moment += cross(w, np.einsum("nij,nj->ni", inertia, w))
    wrench = np.concatenate([force, moment + cross(c, force)], axis=1)
    rates, accels = actuator_rates(motion)
    if has_legs(massprops):
        wrench += _leg_wrench(motion, massprops)
    tau = transpose_map(motion.jx, motion.jq, wrench)
    tau += massprops.input_inertia * accels
    # The thesis rods move along their legs: only the weight component along the leg acts.
    unit = motion.state.leg[:, 3:] / motion.state.length[:, 3:, None]
    tau[:, 3:] -= massprops.rod_mass * dot(unit, g)
    return tau, rates, accels


def _leg_wrench(motion: MotionState, massprops: MassProperties) -> np.ndarray:
    """Newton-Euler wrenches of the leg bodies (weight included), reduced to the platform."""
    state = motion.state
    frames = LegFrames(state.leg, motion.design.derived.act_axes)
    z = motion.adot[:, :, None, :]
    zz = motion.addot[:, :, None, :]
    _, omega = frames.rates(z)
    dpz, domega = frames.rate_derivatives(z, z)
    pz2, omega2 = frames.rates(zz)
    udd, leg_alpha = dpz + pz2, domega + omega2
    a_cyl, a_rod = leg_velocities(massprops, zz, udd)
    moment = leg_inertia(frames, massprops, leg_alpha)
    moment += cross(omega, leg_inertia(frames, massprops, omega))
    cyl, rod, g = massprops.cylinder, massprops.rod, massprops.gravity
    f = frames.anchor_forces(
        cyl.mass * (a_cyl - g), rod.mass * (a_rod - g), moment, cyl.offset, rod.offset
    )[:, :, 0]
    return np.concatenate([f.sum(axis=1), cross(state.arm, f).sum(axis=1)], axis=1)


def newton_euler(
    design: Design,
    massprops: MassProperties,
    poses,
    twists,
    twist_rates,
    length_unit=DEFAULT_LENGTH_UNIT,
) -> np.ndarray:
    """Efforts (N, 6) by Newton-Euler of the platform and the leg bodies, mapped by J^T."""
    require_massprops(massprops)
    return newton_euler_terms(
        MotionState(design, poses, twists, twist_rates, length_unit), massprops
    )[0]
