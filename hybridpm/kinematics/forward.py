"""Numerical forward kinematics: Newton-Raphson on the six pose unknowns.

The leg constraints of :mod:`hybridpm.jacobian` are solved for the pose with the analytic
Jacobian J_x E, where E maps Euler-angle rates to the angular velocity, vectorised over a
batch.  A solution counts only if its residual is below tolerance, it is not near a
singularity, and its inverse kinematics gives back the inputs (the motor constraint alone
cannot tell a leg from its mirror image through the radial axis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv, dgetrf

from ..model.design import Design
from ..model.pose import _euler_rate, as_batch, pose_distance, wrap_angle
from ..parallel import for_chunks
from .jacobian import (
    SINGULARITY_TOL,
    LegState,
    _directions,
    _jx_rows,
    _motor_jq,
    constraint_residuals,
    motor_inplane,
    motor_normals,
    singularity_codes,
    surely_regular,
)

#: Residual tolerance of a converged solve, relative to the characteristic length.
RESIDUAL_TOL = 1e-12
MAX_ITERATIONS = 50
#: Largest Newton step, in characteristic lengths and in radians, to stay in the basin.
_MAX_STEP = 0.5


@dataclass(frozen=True)
class FKResult:
    """Forward kinematics solutions with convergence information.

    Attributes
    ----------
    pose : array (6,) or (N, 6)
        The poses (x, y, z, roll, pitch, yaw), NaN where ``converged`` is False.
    converged : bool or array (N,)
        True only for a solution that satisfies every constraint, reproduces the inputs
        and is not near a singularity.
    iterations : int or array (N,)
        Newton iterations used.
    residual : float or array (N,)
        Largest constraint residual (length units) at the last iterate.
    status : str or array (N,)
        "converged", "not converged", "singular" or "wrong branch".
    """

    pose: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    status: np.ndarray


def home_guess(design: Design, actuators: np.ndarray) -> np.ndarray:
    """A home-like start pose (0, 0, mean piston length, 0, 0, 0) for actuators (N, 6)."""
    guess = np.zeros((actuators.shape[0], 6))
    guess[:, 2] = np.mean(actuators[:, 3:], axis=1)
    return guess


def _validate_actuators(design: Design, actuators) -> tuple[np.ndarray, bool]:
    act, single = as_batch(actuators, 6, "actuators")
    # Array methods: np.all / np.any cost several microseconds more, on the live path.
    if not np.isfinite(act).all():
        raise ValueError("actuators must be finite")
    if (act[:, 3:] <= 0).any():
        raise ValueError("piston lengths must be positive")
    design.check_extent("piston lengths", act[:, 3:])
    return act, single


def forward_kinematics(
    design: Design,
    actuators,
    guess=None,
    *,
    all_modes: bool = False,
    max_iterations: int = MAX_ITERATIONS,
) -> FKResult:
    """Platform poses for actuator values by Newton-Raphson.

    Parameters
    ----------
    design : Design
    actuators : array (6,) or (N, 6)
        Motors 1..3 (radians) and pistons 1..3 (length, positive and at most
        :attr:`Design.max_extent`; ValueError otherwise).
    guess : array (6,) or (N, 6), optional
        Start poses; default :func:`home_guess`.
    all_modes : bool
        Return every distinct assembly mode found from many starts for one actuator
        vector, sorted by distance to ``guess`` (``pose`` is then (M, 6)).

    Returns
    -------
    FKResult
        A degenerate start (a piston leg of zero length, which has no direction) is
        "not converged".
    """
    act, single = _validate_actuators(design, actuators)
    if guess is None:
        start = home_guess(design, act)
    else:
        start, _ = as_batch(guess, 6, "guess")
        if not np.isfinite(start).all():
            raise ValueError("guess must be finite")
        if start.shape != act.shape:
            start = np.broadcast_to(start, act.shape)
    if all_modes:
        if act.shape[0] != 1:
            raise ValueError("all_modes takes one actuator vector")
        return assembly_modes(design, act[0], start[0])
    if single:
        return _newton_one(design, act[0], start[0], max_iterations)
    return _newton_parallel(design, act, start, max_iterations)


def _fields(r: FKResult):
    return r.pose, r.converged, r.iterations, r.residual, r.status


def _newton(design: Design, act: np.ndarray, start: np.ndarray, max_iterations: int) -> FKResult:
    n = act.shape[0]
    length = design.characteristic_length
    tol = RESIDUAL_TOL * length
    normals = motor_normals(design, act[:, :3])
    inplane = motor_inplane(design, act[:, :3])
    pistons = act[:, 3:]
    pose = start.copy()
    iterations = np.zeros(n, dtype=int)
    residual = np.full(n, np.inf)
    # Jacobians at the converged iterates, kept for the singularity test.
    jx_final = np.full((n, 6, 6), np.nan)
    jq_final = np.full((n, 3), np.nan)
    active = np.arange(n)
    p = pose
    for it in range(max_iterations + 1):
        state = LegState(design, p)
        f = constraint_residuals(design, state, normals[active], pistons[active])
        res = np.max(np.abs(f), axis=1)
        residual[active] = res
        jx = _jx_rows(state, _directions(state, normals[active]))
        # A piston leg of zero length (a degenerate start) gives no Newton step: given up.
        done = ~(res > tol) | ~np.isfinite(jx).all(axis=(1, 2))
        if done.any():
            idx = active[done]
            jx_final[idx] = jx[done]
            jq_final[idx] = _motor_jq(_take(state, done), inplane[idx])
            if done.all() or it == max_iterations:
                break
            keep = ~done
            active, p, f, jx = active[keep], p[keep], f[keep], jx[keep]
        elif it == max_iterations:
            break
        jx[:, :, 3:] = np.matmul(jx[:, :, 3:], _euler_rate(p[:, 4], p[:, 5]))
        step = _newton_step(jx, f)
        # Scale down steps that would leave the basin of the current estimate.
        size = np.maximum(
            np.max(np.abs(step[:, :3]), axis=1) / length, np.max(np.abs(step[:, 3:]), axis=1)
        )
        step *= np.minimum(1.0, _MAX_STEP / np.maximum(size, 1e-300))[:, None]
        p = p + step
        pose[active] = p
        iterations[active] += 1
    return _classify(design, act, pose, iterations, residual, tol, jx_final, jq_final)


#: Batch chunk of the parallel solver: small enough to keep its arrays in cache.
_CHUNK = 1 << 13


def _newton_parallel(
    design: Design, act: np.ndarray, start: np.ndarray, max_iterations: int
) -> FKResult:
    """:func:`_newton` over chunks of the batch on every core."""
    n = act.shape[0]
    if n <= _CHUNK:
        return _newton(design, act, start, max_iterations)
    pose, residual = np.empty((n, 6)), np.empty(n)
    converged, iterations = np.empty(n, dtype=bool), np.empty(n, dtype=int)
    status = np.empty(n, dtype="<U13")

    def work(s: slice) -> None:
        r = _newton(design, act[s], start[s], max_iterations)
        pose[s], converged[s], iterations[s], residual[s], status[s] = _fields(r)

    for_chunks(work, n, _CHUNK)
    return FKResult(pose, converged, iterations, residual, status)


def _newton_one(
    design: Design, act: np.ndarray, start: np.ndarray, max_iterations: int
) -> FKResult:
    """:func:`_newton` for one actuator vector, in plain Python floats.

    The same iteration as the batched solver, written for the latency of the live app:
    on batch-of-one arrays numpy's per-call overhead would cost several times more.
    """
    length = design.characteristic_length
    tol = RESIDUAL_TOL * length
    data = design.derived
    offsets = data.offsets.tolist()
    motors = [theta - o for theta, o in zip(act[:3].tolist(), offsets[:3], strict=True)]
    pistons = [L - o for L, o in zip(act[3:].tolist(), offsets[3:], strict=True)]
    # Plane normals n and in-plane directions w of the motor legs (see motor_normals).
    normals, inplane = [], []
    for theta, (a0, a1, a2), (b0, b1, b2) in zip(
        motors, data.act_tangents[:3].tolist(), data.act_normals[:3].tolist(), strict=True
    ):
        st, ct = math.sin(theta), math.cos(theta)
        normals.append((ct * b0 - st * a0, ct * b1 - st * a1, ct * b2 - st * a2))
        inplane.append((ct * a0 + st * b0, ct * a1 + st * b1, ct * a2 + st * b2))
    legs = list(zip(data.act_platform.tolist(), data.act_base.tolist(), strict=True))
    pose = start.tolist()
    iterations, residual = 0, math.inf
    for it in range(max_iterations + 1):
        x, y, z, roll, pitch, yaw = pose
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        r00, r01, r10, r11 = cy * cp, cy * sp * sr - sy * cr, sy * cp, sy * sp * sr + cy * cr
        r02, r12 = cy * sp * cr + sy * sr, sy * sp * cr - cy * sr
        r20, r21, r22 = -sp, cp * sr, cp * cr
        # Rows of J_x: the direction d and the moment arm x d of every leg.
        dirs, moments, f, lvec = [], [], [], []
        degenerate = False
        for k, ((px, py, pz), b) in enumerate(legs):
            ax = r00 * px + r01 * py + r02 * pz
            ay = r10 * px + r11 * py + r12 * pz
            az = r20 * px + r21 * py + r22 * pz
            lx, ly, lz = ax + x - b[0], ay + y - b[1], az + z - b[2]
            if k < 3:
                d = normals[k]
                f.append(lx * d[0] + ly * d[1] + lz * d[2])
            else:
                dist = math.sqrt(lx * lx + ly * ly + lz * lz)
                f.append(dist - pistons[k - 3])
                # A piston leg of zero length has no direction (a degenerate start).
                degenerate |= dist == 0.0
                d = (lx / dist, ly / dist, lz / dist) if dist > 0.0 else (0.0, 0.0, 0.0)
            lvec.append((lx, ly, lz))
            dirs.append(d)
            moments.append((ay * d[2] - az * d[1], az * d[0] - ax * d[2], ax * d[1] - ay * d[0]))
        residual = max(map(abs, f))
        if not residual > tol or it == max_iterations or degenerate:
            break
        # Columns of the Euler angles: omega = E rates with E = [Rz Ry x, Rz y, z].
        jac = np.array(
            [
                (*d, m[0] * cy * cp + m[1] * sy * cp - m[2] * sp, m[1] * cy - m[0] * sy, m[2])
                for d, m in zip(dirs, moments, strict=True)
            ]
        )
        # LAPACK directly: numpy.linalg.solve's wrapper costs five times the solve here.
        _, _, step, info = dgesv(jac, f)
        step = (step if info == 0 else _newton_step(jac[None], np.array(f)[None])[0]).tolist()
        size = max(max(map(abs, step[:3])) / length, max(map(abs, step[3:])))
        scale = -min(1.0, _MAX_STEP / size) if size > 0 else -1.0
        pose = [p + scale * s for p, s in zip(pose, step, strict=True)]
        iterations += 1
    status = "not converged"
    if residual <= tol and all(map(math.isfinite, pose)):
        jq = [
            leg[0] * w[0] + leg[1] * w[1] + leg[2] * w[2]
            for leg, w in zip(lvec[:3], inplane, strict=True)
        ]
        # The common case decided without the batch machinery, in plain floats where numpy's
        # per-call cost is most of the work; the rest as in the batch.
        jx_h = np.array(
            [
                (*d, m[0] / length, m[1] / length, m[2] / length)
                for d, m in zip(dirs, moments, strict=True)
            ]
        )
        lu, piv, _ = dgetrf(jx_h)
        swaps = sum(p != k for k, p in enumerate(piv.tolist()))
        det = math.prod(lu.diagonal().tolist()) * (-1.0) ** swaps
        frobenius_sq = float(np.vdot(jx_h, jx_h))
        if min(jq) >= SINGULARITY_TOL * length and surely_regular(
            det, frobenius_sq, SINGULARITY_TOL
        ):
            status = "converged"
        else:
            jx = np.concatenate([dirs, moments], axis=1)
            status = str(_outcomes(jx[None], np.array(jq)[None], length)[0])
    if status != "converged":
        return FKResult(np.full(6, np.nan), False, iterations, residual, status)
    # Angles wrapped into [-pi, pi) as by wrap_angle.
    angles = [(a + math.pi) % (2 * math.pi) - math.pi for a in pose[3:]]
    return FKResult(np.array(pose[:3] + angles), True, iterations, residual, status)


def _newton_step(jac: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Newton steps -J^-1 f; pseudo-inverse steps where some J are singular or not finite."""
    try:
        return -np.linalg.solve(jac, f[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        bad = ~np.all(np.isfinite(jac), axis=(1, 2))
        jac = np.where(bad[:, None, None], np.eye(6), jac)
        return -np.einsum("nij,nj->ni", np.linalg.pinv(jac), np.where(bad[:, None], 0.0, f))


def _take(state: LegState, mask: np.ndarray) -> LegState:
    out = LegState.__new__(LegState)
    for name in LegState.__slots__:
        setattr(out, name, getattr(state, name)[mask])
    return out


def _outcomes(jx: np.ndarray, jq: np.ndarray, length: float) -> np.ndarray:
    """Status of solved iterates from J_x (N, 6, 6) and the motor entries of J_q (N, 3).

    A motor anchor that satisfies A . n(theta) = 0 is A = (A . e2) e2 + (A . w) w; the
    closed-form IK reads theta back only when A . w > 0 (else theta + pi): a clearly
    negative J_q entry is the wrong branch, a vanishing one a singularity.
    """
    wrong = np.any(jq < -SINGULARITY_TOL * length, axis=1)
    singular = singularity_codes(jx, jq, length, SINGULARITY_TOL) > 0
    return np.where(wrong, "wrong branch", np.where(singular, "singular", "converged"))


def _classify(design, act, pose, iterations, residual, tol, jx, jq) -> FKResult:
    n = act.shape[0]
    status = np.full(n, "not converged", dtype="<U13")
    solved = (residual <= tol) & np.all(np.isfinite(pose), axis=1)
    if solved.any():
        idx = np.flatnonzero(solved)
        pose[idx, 3:] = wrap_angle(pose[idx, 3:])
        status[idx] = _outcomes(jx[idx], jq[idx], design.characteristic_length)
    converged = status == "converged"
    out_pose = np.where(converged[:, None], pose, np.nan)
    return FKResult(out_pose, converged, iterations, residual, status)


def assembly_modes(
    design: Design, actuators, guess=None, *, starts: int = 4000, seed: int = 0
) -> FKResult:
    """All distinct assembly modes found from many random starts for one actuator vector.

    Starts are drawn over positions within twice the longest piston and all orientations;
    solutions closer than 1e-6 characteristic lengths are merged.  The result is sorted by
    :func:`~hybridpm.pose.pose_distance` to ``guess`` (default the home-like guess).
    """
    act, _ = _validate_actuators(design, actuators)
    act = act[:1]
    if guess is None:
        guess = home_guess(design, act)[0]
    guess = np.asarray(guess, dtype=float)
    rng = np.random.default_rng(seed)
    reach = 2.0 * float(np.max(act[0, 3:]))
    starts_arr = np.empty((starts, 6))
    starts_arr[:, :2] = rng.uniform(-reach, reach, (starts, 2))
    starts_arr[:, 2] = rng.uniform(0.0, reach, starts)
    starts_arr[:, 3:] = rng.uniform(-np.pi, np.pi, (starts, 3))
    starts_arr[0] = guess
    result = _newton(design, np.repeat(act, starts, axis=0), starts_arr, MAX_ITERATIONS)
    length = design.characteristic_length
    # A solution is kept unless an earlier kept one lies within the merge distance: the
    # first of those left is kept and every one near it dropped, in one batch per mode.
    left = np.flatnonzero(result.converged)
    keep: list[int] = []
    while left.size:
        keep.append(left[0])
        near = pose_distance(result.pose[left], result.pose[left[0]], length) <= 1e-6 * length
        left = left[~near]
    idx = np.array(keep, dtype=int)
    if idx.size:
        dist = pose_distance(result.pose[idx], np.broadcast_to(guess, (idx.size, 6)), length)
        idx = idx[np.argsort(np.atleast_1d(dist), kind="stable")]
    return FKResult(*(np.asarray(f)[idx] for f in _fields(result)))
