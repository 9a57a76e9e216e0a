"""Reduced actuator efforts of platform loads by virtual work (thesis eq. 5.1 to 5.3).

A wrench w = (f, m) acts on the platform: the force f (N) and the moment m (N m) about the
platform-frame origin, both in the base frame.  With the forward Jacobian, twist = J qdot,
its virtual power is w . (J qdot), so its reduced efforts are tau = J^T w: motor torques
(N m, positive about increasing motor angle) and piston forces (N, positive extending).  The
actuators hold a load with the opposite efforts -J^T w.  Computation is in SI: the design
and poses are converted from ``length_unit`` (metres per design unit, default mm).
"""

from __future__ import annotations

import numpy as np

from ..kinematics.jacobian import LegState, constraint_jacobians, scaled_jacobians, solve_regular
from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.units import DEFAULT_LENGTH_UNIT, length_scale, si_design, si_linear
from ..model.vec3 import cross
from .legbodies import LegFrames
from .massprops import MassProperties


def load_wrench(
    poses, force, point=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), length_unit=DEFAULT_LENGTH_UNIT
) -> np.ndarray:
    """Wrench about the platform origin of a force at a platform point plus a moment.

    Parameters
    ----------
    poses : array (6,) or (N, 6)
        Platform poses (lengths in the design unit, radians).
    force : array (3,) or (N, 3)
        Force in the base frame (N).
    point : array (3,)
        Point of application in the platform frame (design unit).
    moment : array (3,) or (N, 3)
        Pure moment in the base frame (N m).

    Returns
    -------
    array (6,) or (N, 6)
        (force, moment about the platform origin), base frame, N and N m.
    """
    arr, single = as_batch(poses, 6)
    f = _rows("force", force, arr.shape[0])
    m = _rows("moment", moment, arr.shape[0])
    p = np.asarray(point, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"point must be 3 finite numbers, got {point!r}")
    arm = rotation_matrix(arr) @ (p * length_scale(length_unit))
    w = np.concatenate([f, m + np.cross(arm, f)], axis=1)
    return w[0] if single else w


def gravity_wrench(massprops: MassProperties, poses) -> np.ndarray:
    """Weight of the platform and payload as a wrench about the platform origin, (6,) or (N, 6)."""
    arr, single = as_batch(poses, 6)
    body = massprops.moving
    weight = body.mass * massprops.gravity
    arm = rotation_matrix(arr) @ body.com
    w = np.concatenate([np.broadcast_to(weight, arm.shape), np.cross(arm, weight)], axis=1)
    return w[0] if single else w


def reduced_efforts(design: Design, poses, wrench, length_unit=DEFAULT_LENGTH_UNIT) -> np.ndarray:
    """tau = J^T w for wrenches on the platform (thesis eq. 5.3), (6,) or (N, 6).

    ``wrench`` (6,) or (N, 6) as from :func:`load_wrench`; ``poses`` in the design unit.
    Returns 3 motor torques (N m) and 3 piston forces (N).
    """
    arr, single = as_batch(poses, 6)
    w = _rows("wrench", wrench, arr.shape[0], 6)
    jx, jq = constraint_jacobians(si_design(design, length_unit), si_linear(arr, length_unit))
    tau = transpose_map(jx, jq, w)
    return tau[0] if single else tau


def transpose_map(jx: np.ndarray, jq: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """J^T w for J = J_x^-1 diag(J_q): J_q J_x^-T w, one solve per sample; (N, 6).
    ``numpy.linalg.LinAlgError`` at a singular pose (see
    :func:`~hybridpm.kinematics.jacobian.solve_regular`)."""
    return jq * solve_regular(np.swapaxes(jx, 1, 2), wrench[..., None])[..., 0]


def holding_efforts(
    design: Design,
    massprops: MassProperties,
    poses,
    wrench=None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    jacobians: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Efforts that hold the platform still under gravity and an external wrench.

    Gravity acts on the platform and payload, on the thesis's piston rods (point masses
    moving along the legs: the component of their weight along the leg) and on the optional
    leg bodies.  ``wrench`` (6,) or (N, 6) is the external load from :func:`load_wrench`.
    ``jacobians`` are J_x and J_q of the poses in the design unit when already computed
    (:func:`~hybridpm.kinematics.jacobian.constraint_jacobians`).
    Returns (6,) or (N, 6): 3 motor torques (N m), 3 piston forces (N); this is also the
    gravity term dV/dq of the equations of motion.
    """
    arr, single = as_batch(poses, 6)
    ds, ps = si_design(design, length_unit), si_linear(arr, length_unit)
    if jacobians is None:
        jx, jq = constraint_jacobians(ds, ps)
    else:
        jx, jq = scaled_jacobians(
            np.reshape(jacobians[0], (-1, 6, 6)),
            np.reshape(jacobians[1], (-1, 6)),
            length_scale(length_unit),
        )
    state = LegState(ds, ps)
    tau = holding_from_state(ds, massprops, arr, state, jx, jq)
    if wrench is not None:
        tau -= transpose_map(jx, jq, _rows("wrench", wrench, arr.shape[0], 6))
    return tau[0] if single else tau


def holding_from_state(
    design: Design, massprops: MassProperties, poses, state: LegState, jx, jq
) -> np.ndarray:
    """:func:`holding_efforts` under gravity alone, from SI leg geometry already computed
    (``design`` is the SI design of ``state``)."""
    g = massprops.gravity
    load = gravity_wrench(massprops, poses)
    cyl, rod = massprops.cylinder, massprops.rod
    if not (cyl.is_massless and rod.is_massless):
        frames = LegFrames(state.leg, design.derived.act_axes)
        zero = np.zeros((1, 1, 1, 3))
        f = frames.anchor_forces(cyl.mass * g, rod.mass * g, zero, cyl.offset, rod.offset)[:, :, 0]
        load[:, :3] += f.sum(axis=1)
        load[:, 3:] += cross(state.arm, f).sum(axis=1)
    tau = -transpose_map(jx, jq, load)
    unit = state.leg[:, 3:] / state.length[:, 3:, None]
    tau[:, 3:] -= massprops.rod_mass * (unit @ g)
    return tau


def _rows(name: str, value, n: int, width: int = 3) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape not in ((width,), (n, width)) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{name} must be finite with shape ({width},) or ({n}, {width}), got {np.shape(value)}"
        )
    return np.broadcast_to(arr, (n, width)).copy()
