"""Deflection of the elastic platform under a static load: linear and exact.

The actuators are commanded to the inverse kinematics of a pose (their springs relax
there); a load then moves the platform to the pose where the spring tensions balance it.
The exact equilibrium is found by a batched Newton iteration on the wrench balance
A(x)^T s(x) = w(x) with its exact tangent (:func:`hybridpm.analysis.stiffness.tangent_stiffness`)
and steps x = (dp, dphi) applied as t += dp, R = exp([dphi]x) R.  The linear estimate is
the first-order term of the deflection in the load, K_0^-1 w, with K_0 = A^T diag(k) A the
unloaded stiffness at the commanded pose; the two differ by O(|w|^2).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..kinematics.inverse import inverse_kinematics
from ..kinematics.jacobian import SINGULARITY_TOL, scaled_jacobians, singularity_codes
from ..model.design import Design
from ..model.pose import as_batch, euler_from_matrix, rotation_matrix, wrap_angle
from ..model.units import DEFAULT_LENGTH_UNIT, length_scale, si_design, si_linear
from .elastic import ActuatorStiffness, PlatformLoad
from .stiffness_kernel import (
    LEVI_CIVITA,
    ElasticLegs,
    gram,
    solve_batch,
    spd_solve,
    tangent_stiffness,
)

_EYE3 = np.eye(3)
# (phi @ _SKEW_OF).reshape(N, 3, 3) is [phi]x: one product (tensordot's overhead is most of
# a single pose's cost).
_SKEW_OF = np.ascontiguousarray(LEVI_CIVITA.transpose(2, 0, 1)).reshape(3, 9)

#: Newton steps at most before a pose counts as not converged.
MAX_ITERATIONS = 30


def rotation_from_vector(phi: np.ndarray) -> np.ndarray:
    """exp([phi]x): rotation matrices (N, 3, 3) of rotation vectors (N, 3) (Rodrigues)."""
    angle2 = (phi * phi).sum(axis=1)
    angle = np.sqrt(angle2)
    small = angle < 1e-4
    safe = np.where(small, 1.0, angle)
    # Series below 1e-4 rad, where the closed forms lose digits.
    a = np.where(small, 1.0 - angle2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    S = (phi @ _SKEW_OF).reshape(-1, 3, 3)
    return _EYE3 + a[:, None, None] * S + b[:, None, None] * np.matmul(S, S)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vectors (N, 3) of rotation matrices (N, 3, 3) turning less than pi."""
    v = 0.5 * np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1
    )
    sine = np.sqrt((v * v).sum(axis=1))
    angle = np.arctan2(sine, 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0))
    ratio = np.where(sine < 1e-12, 1.0, angle / np.where(sine < 1e-12, 1.0, sine))
    return v * ratio[:, None]


@dataclass(frozen=True)
class Deflection:
    """The platform's give under a load (leading N dropped for one pose).

    Attributes
    ----------
    linear, exact, difference : arrays (N, 6)
        Deflections (dp in m, dphi in rad, base frame): the linear estimate K_0^-1 w, the
        exact equilibrium minus the commanded pose, and exact - linear.
    stiffness : array (N, 6, 6)
        The tangent stiffness at the loaded equilibrium (as :func:`stiffness_matrix`).
    converged : array (N,) of bool
        False at a singular pose (any class, as :func:`hybridpm.singularity` finds it:
        NaN in every field) and where Newton did not settle (NaN in ``exact``,
        ``equilibrium`` and ``stiffness``).
    iterations : int
        Newton steps taken by the slowest pose.
    """

    linear: np.ndarray
    exact: np.ndarray
    difference: np.ndarray
    stiffness: np.ndarray
    converged: np.ndarray
    iterations: int
    _position: np.ndarray  # (N, 3) loaded positions, design unit
    _rotation: np.ndarray  # (N, 3, 3)

    @property
    def equilibrium(self) -> np.ndarray:
        """The loaded poses (N, 6) or (6,) (design length unit, radians)."""
        pose = np.concatenate([self._position, euler_from_matrix(self._rotation)], axis=-1)
        return np.where(self.converged[..., None], pose, np.nan)


def _state(design_si, t, R, q0, k, stewart):
    """The legs at (t, R) and their spring tensions (6, n) for rest coordinates q0 (6, n)."""
    legs = ElasticLegs(design_si, t, R, stewart=stewart)
    dq = legs.coordinates - q0
    if not stewart:
        dq[:3] = wrap_angle(dq[:3])
    return legs, k * dq


def _newton(ds, t, R, q0, k, load, stewart, tol, scale):
    """Newton on the wrench balance from (t, R), updated in place; q0 and k are (6, n).

    A Newton step of size h leaves an error of about h^2 / scale, so a pose has converged
    after a step below tol * scale, or below sqrt(tol) * scale with a fresh tangent; the
    tangent is refreshed while some step exceeds sqrt(tol) * scale and reused for the
    small corrections after that.  Returns the last tangent (N, 6, 6), the converged flags
    (N,) and the number of steps.
    """
    n = len(t)
    stiffness = np.full((n, 6, 6), np.nan)
    converged = np.zeros(n, dtype=bool)
    active = np.arange(n)
    refresh, iterations = True, 0
    while iterations < MAX_ITERATIONS:
        iterations += 1
        # Plain slices while every pose is still active (the usual case): no copies.
        rows = slice(None) if len(active) == n else active
        legs, s = _state(ds, t[rows], R[rows], q0[:, rows], k[:, rows], stewart)
        residual = legs.wrench_of(s).T - load.wrench(R[rows])
        if refresh:
            K = tangent_stiffness(legs, k[:, rows], s, load, R[rows])
            stiffness[rows] = K.transpose(2, 0, 1)
        step = solve_batch(stiffness[rows], residual)
        t[rows] -= step[:, :3]
        R[rows] = rotation_from_vector(-step[:, 3:]) @ R[rows]
        size = np.sqrt((step[:, :3] ** 2).sum(axis=1)) + scale * np.sqrt(
            (step[:, 3:] ** 2).sum(axis=1)
        )
        done = size <= (np.sqrt(tol) if refresh else tol) * scale
        converged[active[done]] = True
        going = ~done & np.isfinite(size)
        active = active[going]
        if not len(active):
            break
        refresh = bool(np.any(size[going] > np.sqrt(tol) * scale))
    stiffness[~converged] = np.nan
    return stiffness, converged, iterations


class Springs(NamedTuple):
    """The actuator springs at commanded poses (batch last), SI.

    Attributes
    ----------
    k : array (6, n)
        Spring constants.
    rows : array (6, 6, n)
        Rows of A = dq/dx (:attr:`ElasticLegs.rows`).
    rest : array (6, n)
        Geometric actuator coordinates, where the springs relax.
    first_kind : callable
        det(A^T diag(k) A) (n,) -> True (n,) at a first-kind or combined singularity.
    second_kind : array (n,) of bool
        A motor leg on its axis.
    """

    k: np.ndarray
    rows: np.ndarray
    rest: np.ndarray
    first_kind: Callable[[np.ndarray], np.ndarray]
    second_kind: np.ndarray


def springs_of_legs(
    ds: Design,
    t0: np.ndarray,
    R0: np.ndarray,
    actuators: ActuatorStiffness,
    stewart: bool,
    scale: float,
) -> Springs:
    """The springs at poses (t0 (n, 3), R0 (n, 3, 3)) of the SI design ``ds``, whose
    characteristic length is ``scale`` (m), from their leg geometry."""
    legs = ElasticLegs(ds, t0, R0, stewart=stewart)
    k = actuators.values(legs.length.T, stewart=stewart).T
    return Springs(
        k,
        legs.rows,
        legs.coordinates,
        lambda det: legs.first_kind(k, det, scale),
        legs.second_kind(scale),
    )


def springs_at_hand(
    design: Design,
    poses: np.ndarray,
    actuators: ActuatorStiffness,
    jacobians: tuple[np.ndarray, np.ndarray],
    readings=None,
    length_unit=DEFAULT_LENGTH_UNIT,
) -> Springs:
    """The springs at poses (N, 6) (design unit) from their J_x (N, 6, 6) and J_q (N, 6)
    (design unit) and readings (N, 6; None: the inverse kinematics): A = diag(J_q)^-1 J_x
    in SI and the rest coordinates the readings without their offsets.  The singular
    flags are :func:`hybridpm.singularity`'s on these Jacobians."""
    n = len(poses)
    s = length_scale(length_unit)
    jx, jq = scaled_jacobians(
        np.reshape(jacobians[0], (n, 6, 6)), np.reshape(jacobians[1], (n, 6)), s
    )
    q = inverse_kinematics(design, poses) if readings is None else np.reshape(readings, (n, 6))
    rest = (q - design.derived.offsets).T
    rest[3:] *= s
    # The motor legs' lengths only matter for the Stewart counterpart (not at hand here).
    k = actuators.values(np.concatenate([np.full((3, n), np.nan), rest[3:]]).T).T
    with np.errstate(invalid="ignore", over="ignore"):
        codes = singularity_codes(jx, jq[:, :3], design.characteristic_length * s, SINGULARITY_TOL)
        rows = (jx / jq[:, :, None]).transpose(2, 1, 0)
    first = codes % 2 == 1
    return Springs(k, rows, rest, lambda det: first, codes >= 2)


def deflection(
    design: Design,
    poses,
    actuators: ActuatorStiffness,
    load: PlatformLoad,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
    tol: float = 1e-12,
    jacobians: tuple[np.ndarray, np.ndarray] | None = None,
    readings=None,
) -> Deflection:
    """Deflection of the platform from commanded poses (6,) or (N, 6) under ``load``.

    Parameters
    ----------
    poses : array (6,) or (N, 6)
        The commanded poses (design unit, radians): the actuators' springs relax there.
    actuators : ActuatorStiffness
        A piston stiffness E A / L takes L at the commanded pose.
    load : PlatformLoad
    tol : float
        Relative accuracy: Newton stops when the remaining error is below about ``tol``
        times the characteristic length (position plus that length times the angle); the
        reported stiffness is the tangent at the last iterate, within about sqrt(tol) of
        the equilibrium.
    jacobians : (J_x (6, 6) or (N, 6, 6), J_q (6,) or (N, 6)), optional
        The constraint Jacobians of the poses in the design unit when already at hand
        (:func:`~hybridpm.kinematics.jacobian.constraint_jacobians`, not for the Stewart
        counterpart); they replace the leg geometry at the commanded poses.
    readings : array (6,) or (N, 6), optional
        With ``jacobians``: the actuator readings of the poses (their inverse kinematics
        by default).
    """
    arr, single = as_batch(poses, 6)
    if jacobians is not None and stewart:
        raise ValueError("jacobians at hand are the hybrid's: not for the Stewart counterpart")
    ds = si_design(design, length_unit)
    ps = si_linear(arr, length_unit)
    scale = ds.characteristic_length
    t0, R0 = ps[:, :3], rotation_matrix(ps)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if jacobians is None:
            springs = springs_of_legs(ds, t0, R0, actuators, stewart, scale)
        else:
            springs = springs_at_hand(design, arr, actuators, jacobians, readings, length_unit)
        k = springs.k
        linear, det = spd_solve(gram(springs.rows, k), load.wrench(R0).T)
        linear = linear.T
        # No deflection at a singular pose: infinite along a locked motion (first kind),
        # an infinite stiffness the tangent cannot hold (second kind).
        linear[springs.first_kind(det) | springs.second_kind] = np.nan
        # Newton starts from the linear estimate, whose error is already O(|w|^2).
        t = t0 + linear[:, :3]
        R = rotation_from_vector(linear[:, 3:]) @ R0
        stiffness, converged, iterations = _newton(
            ds, t, R, springs.rest, k, load, stewart, tol, scale
        )
        exact = np.concatenate([t - t0, rotation_vector(R @ np.swapaxes(R0, 1, 2))], axis=1)
    exact[~converged] = np.nan
    out = [linear, exact, exact - linear, stiffness, converged]
    position = t / length_scale(length_unit)
    if single:
        out, position, R = [f[0] for f in out], position[0], R[0]
    return Deflection(*out, iterations=iterations, _position=position, _rotation=R)
