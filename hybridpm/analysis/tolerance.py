"""Tolerance analysis: the pose error of machines built within manufacturing tolerances.

A built machine differs from the nominal one by deviations of its geometry parameters
(:mod:`.parameters`: base and platform points, actuator offsets, optionally the motor
axes), each within its tolerance.  Driven with the nominal inverse kinematics of a task
pose x, it reaches another pose; the pose error is e = (position difference, small rotation
vector in the base frame), of the platform origin or of a tool centre point.

Route: to first order e = S(x) delta with S = -J(x) G(x), J the forward Jacobian and G the
identification Jacobian d readings / d parameters (the built machine needs readings
IK(x) + G delta to reach x).  A study is then matrix products of S with the samples,
chunked over the poses; :func:`exact_pose_errors` solves the forward kinematics of every
sampled machine instead, for validation on a subset (its difference from the first-order
errors is of second order in the tolerances).  For actuator-offset tolerances alone the
covariance of e is J diag(sigma^2) J^T, the error ellipsoid of
:func:`hybridpm.analysis.accuracy.error_ellipsoid`.

Samples are quasi-random: scrambled Sobol points (:mod:`scipy.stats.qmc`) mapped to a normal
distribution (tolerance = standard deviation) or a uniform one (tolerance = half-width).

**Seam for the distributed engine.**  :func:`tolerance_batch` computes everything for one
chunk of task poses and the full sample set; :func:`combine` joins chunks (per-pose results
are concatenated, per-sample worst errors maximised, sensitivities summed).  A worker needs
only (design, pose chunk, tolerances, count, distribution, seed): :func:`tolerance_samples`
regenerates the same samples everywhere.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri
from scipy.stats import qmc

from ..kinematics.forward import forward_kinematics
from ..kinematics.inverse import inverse_kinematics
from ..kinematics.jacobian import forward_jacobian
from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.toolframe import ToolFrame
from ..parallel import for_chunks
from .parameters import GeometryParameters

DISTRIBUTIONS = ("normal", "uniform")
#: Largest sample count and task size of one study (clean errors instead of MemoryError).
MAX_SAMPLES = 1_000_000
MAX_POSES = 100_000
#: Largest angle tolerance (radians); length tolerances are at most the platform radius.
MAX_ANGLE_TOLERANCE = math.pi / 4
#: Percentile reported besides the worst case.
PERCENTILE = 95.0
# Poses per chunk: the chunk's errors (6 x poses x samples doubles) stay near 40 MB.
_CHUNK_VALUES = 5_000_000


def tolerance_vector(
    params: GeometryParameters,
    *,
    base: float = 0.0,
    platform: float = 0.0,
    motor_offset: float = 0.0,
    piston_offset: float = 0.0,
    axis: float = 0.0,
    overrides: dict | None = None,
) -> np.ndarray:
    """Tolerances (n,) of ``params`` by kind, then by name from ``overrides``.

    ``base``, ``platform`` (length, per coordinate), ``motor_offset``, ``axis`` (radians),
    ``piston_offset`` (length).  Motor legs' axial base coordinates get the base tolerance
    too (they change no reading, so they add no error).  Lengths are at most the outer
    platform radius, angles at most ``MAX_ANGLE_TOLERANCE`` (pi/4); ValueError otherwise.
    """
    kinds = {
        ".base.": base,
        ".platform.": platform,
        "motor": motor_offset,
        "piston": piston_offset,
        ".axis.": axis,
    }
    out = np.zeros(params.size)
    for j, name in enumerate(params.names):
        for key, value in kinds.items():
            if key in name or name.startswith(key):
                out[j] = value
    for name, value in (overrides or {}).items():
        if name not in params.names:
            raise ValueError(f"unknown parameter {name!r} in the tolerances")
        out[params.names.index(name)] = value
    if not np.all(np.isfinite(out) & (out >= 0)):
        raise ValueError("tolerances must be finite numbers >= 0")
    # A machine built within tolerances as large as itself is no longer the design.
    length = params.reference.characteristic_length
    limit = np.where(params.is_angle, MAX_ANGLE_TOLERANCE, length)
    over = np.flatnonzero(out > limit)
    if over.size:
        j = over[0]
        what = (
            f"{MAX_ANGLE_TOLERANCE:g} rad"
            if params.is_angle[j]
            else f"{length:g}, the outer platform radius"
        )
        raise ValueError(
            f"the tolerance of {params.names[j]} must be at most {what}, got {out[j]:g}"
        )
    return out


def tolerance_samples(
    tolerances, count: int, distribution: str = "normal", seed: int = 0
) -> np.ndarray:
    """Parameter deviations (count, n): scrambled Sobol points scaled by the tolerances.

    The first ``count`` points of 2^m (the smallest power of two that holds them); a power
    of two keeps Sobol's balance.
    """
    tol = np.asarray(tolerances, dtype=float)
    if distribution not in DISTRIBUTIONS:
        raise ValueError(
            f"distribution must be one of {', '.join(DISTRIBUTIONS)}, got {distribution!r}"
        )
    if not (isinstance(count, int) and 1 <= count <= MAX_SAMPLES):
        raise ValueError(f"samples must be an integer in 1..{MAX_SAMPLES}, got {count!r}")
    u = qmc.Sobol(tol.size, scramble=True, seed=seed).random_base2(
        max(0, math.ceil(math.log2(count)))
    )
    u = u[:count]
    if distribution == "normal":
        unit = ndtri(np.clip(u, 1e-12, 1.0 - 1e-12))
    else:
        unit = 2.0 * u - 1.0
    return unit * tol


def sensitivity_matrix(
    params: GeometryParameters, poses, tool: ToolFrame | None = None
) -> np.ndarray:
    """S (N, 6, n): first-order pose error (position, rotation vector) per unit deviation
    of each parameter, at the platform origin or at the tool centre point."""
    arr, _ = as_batch(poses, 6)
    G = params.jacobian(params.values(params.reference), arr)
    S = -np.matmul(forward_jacobian(params.reference, arr), G)
    if tool is not None and not tool.is_identity:
        # The TCP moves by v + omega x r = v - r x omega, r = R tcp.
        r = rotation_matrix(arr) @ np.array(tool.tcp)
        S[:, :3] -= np.cross(r[:, :, None], S[:, 3:], axis=1)
    return S


@dataclass(frozen=True)
class ToleranceBatch:
    """Results of :func:`tolerance_batch` for one chunk of P poses and M samples.

    Per pose (P,): ``position_pct``, ``orientation_pct`` (the ``PERCENTILE`` over samples:
    the smallest sampled error with at least that share of the samples at or below it),
    ``position_max``, ``orientation_max``; ``mean`` (P, 6), ``covariance`` (P, 6, 6) of the
    error.  Per sample (M,): ``worst_position``, ``worst_orientation`` over these poses.
    ``position_variance``, ``orientation_variance`` (n,): each parameter's first-order
    contribution to the squared error, summed over these poses.  Lengths, radians.
    """

    position_pct: np.ndarray
    orientation_pct: np.ndarray
    position_max: np.ndarray
    orientation_max: np.ndarray
    mean: np.ndarray
    covariance: np.ndarray
    worst_position: np.ndarray
    worst_orientation: np.ndarray
    position_variance: np.ndarray
    orientation_variance: np.ndarray


def tolerance_batch(
    design: Design,
    poses,
    samples,
    *,
    axes: bool = False,
    tool: ToolFrame | None = None,
) -> ToleranceBatch:
    """First-order pose errors of sampled machines at task poses, summarised.

    Parameters
    ----------
    design : Design
        The nominal machine (the one the controller's inverse kinematics knows).
    poses : array (P, 6)
        Task poses (platform poses; with ``tool`` the errors are those of its TCP).
    samples : array (M, n)
        Parameter deviations (:func:`tolerance_samples`), n = 42 or 48 with ``axes``.
    """
    params = GeometryParameters(design, axes)
    arr, _ = as_batch(poses, 6)
    dev = np.asarray(samples, dtype=float)
    if dev.ndim != 2 or dev.shape[1] != params.size:
        raise ValueError(f"samples must have shape (M, {params.size}), got {dev.shape}")
    if len(arr) > MAX_POSES or dev.shape[0] > MAX_SAMPLES:
        raise ValueError(f"at most {MAX_POSES} poses and {MAX_SAMPLES} samples per batch")
    S = sensitivity_matrix(params, arr, tool)
    P, M = len(arr), dev.shape[0]
    out = {
        k: np.empty(P)
        for k in ("position_pct", "orientation_pct", "position_max", "orientation_max")
    }
    chunk = max(1, _CHUNK_VALUES // (6 * M))
    worst = np.zeros((2, M), dtype=np.float32)  # squared, over the poses done so far
    lock = threading.Lock()
    # Single precision for the error matrix (the study's bulk): errors of 1e-7 relative.
    dev_t = np.ascontiguousarray(dev.T, dtype=np.float32)
    S32 = S.astype(np.float32)
    rank = min(M - 1, math.ceil(PERCENTILE / 100.0 * M) - 1)

    def work(s: slice) -> None:
        errors = (S32[s].reshape(-1, params.size) @ dev_t).reshape(-1, 6, M)
        np.square(errors, out=errors)
        # Squared norms: order statistics and maxima are taken on them, roots at the end.
        for name, rows, k in (("position", slice(0, 3), 0), ("orientation", slice(3, 6), 1)):
            sq = errors[:, rows].sum(axis=1)
            local = sq.max(axis=0)
            with lock:
                np.maximum(worst[k], local, out=worst[k])
            out[f"{name}_max"][s] = np.sqrt(sq.max(axis=1))
            out[f"{name}_pct"][s] = np.sqrt(np.partition(sq, rank, axis=1)[:, rank])

    for_chunks(work, P, chunk)
    mean_dev = dev.mean(axis=0)
    second = dev.T @ dev / M
    mean = S @ mean_dev
    # The errors are linear in the samples: their moments follow from the samples' exactly.
    cov = S @ (second - np.outer(mean_dev, mean_dev)) @ np.swapaxes(S, 1, 2)
    diag = np.diag(second)
    return ToleranceBatch(
        **out,
        mean=mean,
        covariance=cov,
        worst_position=np.sqrt(worst[0].astype(float)),
        worst_orientation=np.sqrt(worst[1].astype(float)),
        position_variance=np.einsum("pij,pij->j", S[:, :3], S[:, :3]) * diag,
        orientation_variance=np.einsum("pij,pij->j", S[:, 3:], S[:, 3:]) * diag,
    )


@dataclass(frozen=True)
class ToleranceResult:
    """A tolerance study over a task (:func:`tolerance_study`, :func:`combine`).

    Attributes
    ----------
    batch : ToleranceBatch
        The per-pose and per-sample results over the whole task.
    names : tuple of str
        Parameter names.
    position_pct, orientation_pct : float
        ``PERCENTILE`` over the samples of each machine's worst error over the task.
    position_worst, orientation_worst : float
        Worst error of any sampled machine anywhere on the task.
    sensitivities : list of dict
        Per parameter: ``name``, ``position_share`` and ``orientation_share`` of the
        first-order squared error over the task (each sums to 1), largest position share
        first.
    validation : dict or None
        From :func:`tolerance_study` with ``validate``: ``samples``, ``poses`` and
        ``max_difference`` (largest |first-order - exact| error, length or radians
        combined by the characteristic length) relative to the largest exact error.
    """

    batch: ToleranceBatch
    names: tuple[str, ...]
    position_pct: float
    orientation_pct: float
    position_worst: float
    orientation_worst: float
    sensitivities: list
    validation: dict | None = None


def combine(
    names, batches: list[ToleranceBatch], validation: dict | None = None
) -> ToleranceResult:
    """Join the batches of consecutive pose chunks (same samples) into one result."""
    if not batches:
        raise ValueError("no batches to combine")
    per_pose = (
        "position_pct",
        "orientation_pct",
        "position_max",
        "orientation_max",
        "mean",
        "covariance",
    )
    joined = {k: np.concatenate([getattr(b, k) for b in batches]) for k in per_pose}
    for k in ("worst_position", "worst_orientation"):
        joined[k] = np.max([getattr(b, k) for b in batches], axis=0)
    for k in ("position_variance", "orientation_variance"):
        joined[k] = np.sum([getattr(b, k) for b in batches], axis=0)
    batch = ToleranceBatch(**joined)
    shares = []
    pos, rot = batch.position_variance, batch.orientation_variance
    with np.errstate(invalid="ignore", divide="ignore"):
        pos_share, rot_share = pos / pos.sum(), rot / rot.sum()
    for j in np.argsort(-pos, kind="stable"):
        shares.append(
            {
                "name": names[j],
                "position_share": float(pos_share[j]),
                "orientation_share": float(rot_share[j]),
            }
        )
    return ToleranceResult(
        batch=batch,
        names=tuple(names),
        position_pct=float(np.percentile(batch.worst_position, PERCENTILE)),
        orientation_pct=float(np.percentile(batch.worst_orientation, PERCENTILE)),
        position_worst=float(batch.worst_position.max()),
        orientation_worst=float(batch.worst_orientation.max()),
        sensitivities=shares,
        validation=validation,
    )


def exact_pose_errors(
    design: Design, poses, samples, *, axes: bool = False, tool: ToolFrame | None = None
) -> np.ndarray:
    """Exact pose errors (M, P, 6) of the sampled machines: batched FK of each machine
    driven with the nominal readings of the task poses (NaN where FK fails)."""
    params = GeometryParameters(design, axes)
    arr, _ = as_batch(poses, 6)
    dev = np.asarray(samples, dtype=float)
    nominal = params.values(design)
    readings = inverse_kinematics(design, arr)
    R = rotation_matrix(arr)
    tcp = np.array(tool.tcp) if tool is not None else np.zeros(3)
    out = np.empty((dev.shape[0], len(arr), 6))
    for m, delta in enumerate(dev):
        fk = forward_kinematics(params.design(nominal + delta), readings, guess=arr)
        reached = rotation_matrix(np.where(np.isnan(fk.pose), 0.0, fk.pose))
        out[m, :, :3] = fk.pose[:, :3] + reached @ tcp - arr[:, :3] - R @ tcp
        turn = np.matmul(reached, np.swapaxes(R, 1, 2))
        out[m, :, 3:] = _rotation_vectors(turn)
        out[m, ~fk.converged] = np.nan
    return out


def _rotation_vectors(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (N, 3) of rotation matrices (N, 3, 3) of small to moderate angles."""
    axis = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1)
    sin = 0.5 * np.linalg.norm(axis, axis=1)
    cos = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(sin, cos)
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(sin > 1e-12, angle / (2.0 * sin), 0.5)
    return axis * factor[:, None]


def tolerance_study(
    design: Design,
    poses,
    tolerances,
    samples: int = 100_000,
    *,
    distribution: str = "normal",
    seed: int = 0,
    axes: bool = False,
    tool: ToolFrame | None = None,
    validate: int = 0,
) -> ToleranceResult:
    """Monte Carlo tolerance study of ``design`` over task poses (P, 6), on this machine.

    ``tolerances`` (n,) from :func:`tolerance_vector`; ``samples`` quasi-random machines;
    ``validate`` > 0 compares the first-order errors of that many samples (at up to 20
    task poses) with :func:`exact_pose_errors`.  Large studies: run :func:`tolerance_batch`
    on chunks of the poses elsewhere and :func:`combine` them.
    """
    params = GeometryParameters(design, axes)
    dev = tolerance_samples(tolerances, samples, distribution, seed)
    arr, _ = as_batch(poses, 6)
    batch = tolerance_batch(design, arr, dev, axes=axes, tool=tool)
    validation = None
    if validate:
        sub = arr[np.linspace(0, len(arr) - 1, min(20, len(arr))).astype(int)]
        exact = exact_pose_errors(design, sub, dev[:validate], axes=axes, tool=tool)
        linear = np.einsum("pin,mn->mpi", sensitivity_matrix(params, sub, tool), dev[:validate])
        weight = np.array([1.0] * 3 + [design.characteristic_length] * 3)
        scale = np.nanmax(np.abs(exact * weight))
        validation = {
            "samples": int(min(validate, samples)),
            "poses": len(sub),
            "max_difference": float(np.nanmax(np.abs((linear - exact) * weight)) / scale),
        }
    return combine(params.names, [batch], validation)
