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

**On the distributed engine.**  :func:`tolerance_batch` computes everything for one
chunk of task poses and the full sample set; :func:`combine` joins chunks (per-pose results
are concatenated, per-sample worst errors maximised, sensitivities summed), which is exact:
every pose sees every sample.  :func:`tolerance_study` maps :func:`study_batch` over fixed
chunks of the poses on an :class:`hybridpm.engine.Engine` (this process by default, a
local or an external dask cluster), with progress and cancellation; a worker receives only
the :class:`StudySpec` and regenerates the samples once (:func:`tolerance_samples` gives
the same ones everywhere), so every engine gives the same result.  The exact route is in
:mod:`.tolerance_exact`.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from scipy.special import ndtri

from ..engine import CancelToken, Engine, Progress
from ..kinematics.jacobian import forward_jacobian
from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.toolframe import ToolFrame
from ..parallel import for_chunks
from .parameters import GeometryParameters
from .tolerance_exact import exact_pose_errors
from .tolerance_results import PERCENTILE, ToleranceBatch, ToleranceResult, combine

DISTRIBUTIONS = ("normal", "uniform")
#: Largest sample count and task size of one study (clean errors instead of MemoryError).
MAX_SAMPLES = 1_000_000
MAX_POSES = 100_000
#: Largest angle tolerance (radians); length tolerances are at most the platform radius.
MAX_ANGLE_TOLERANCE = math.pi / 4
# Poses per chunk: the chunk's errors (6 x poses x samples doubles) stay near 40 MB.
_CHUNK_VALUES = 5_000_000
#: (pose, sample) pairs per batch of a study on the engine: enough work to outweigh a
#: round trip, few enough batches for a useful progress.  Fixed, so that the batches (and
#: the results) do not depend on the engine.
BATCH_PAIRS = 20_000_000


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
    # scipy.stats takes about 0.6 s to import, a third of the CLI's start-up and a quarter
    # of the app's; only this sampling needs it.
    from scipy.stats import qmc

    tol = np.asarray(tolerances, dtype=float)
    _check_sampling(count, distribution)
    u = qmc.Sobol(tol.size, scramble=True, seed=seed).random_base2(
        max(0, math.ceil(math.log2(count)))
    )
    u = u[:count]
    if distribution == "normal":
        unit = ndtri(np.clip(u, 1e-12, 1.0 - 1e-12))
    else:
        unit = 2.0 * u - 1.0
    return unit * tol


def _check_sampling(count, distribution: str) -> None:
    if distribution not in DISTRIBUTIONS:
        raise ValueError(
            f"distribution must be one of {', '.join(DISTRIBUTIONS)}, got {distribution!r}"
        )
    if isinstance(count, bool) or not (isinstance(count, int) and 1 <= count <= MAX_SAMPLES):
        raise ValueError(f"samples must be an integer in 1..{MAX_SAMPLES}, got {count!r}")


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


class SampleSet:
    """Parameter deviations (M, n) with what every batch needs of them, computed once:
    the single-precision transpose of the error products and the first two moments."""

    def __init__(self, samples):
        self.deviations = np.asarray(samples, dtype=float)
        if self.deviations.ndim != 2:
            raise ValueError(f"samples must have shape (M, n), got {self.deviations.shape}")

    @cached_property
    def transposed32(self) -> np.ndarray:
        """The deviations (n, M) in single precision, contiguous."""
        return np.ascontiguousarray(self.deviations.T, dtype=np.float32)

    @cached_property
    def mean(self) -> np.ndarray:
        return self.deviations.mean(axis=0)

    @cached_property
    def second(self) -> np.ndarray:
        """The second moment (n, n) E[delta delta^T]."""
        return self.deviations.T @ self.deviations / len(self.deviations)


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
    samples : array (M, n) or SampleSet
        Parameter deviations (:func:`tolerance_samples`), n = 42 or 48 with ``axes``; a
        :class:`SampleSet` of them when several batches share them.
    """
    params = GeometryParameters(design, axes)
    arr, _ = as_batch(poses, 6)
    sampled = samples if isinstance(samples, SampleSet) else SampleSet(samples)
    dev = sampled.deviations
    if dev.shape[1] != params.size:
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
    dev_t = sampled.transposed32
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
    mean_dev, second = sampled.mean, sampled.second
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
class StudySpec:
    """What a worker needs for its batches of a study: the nominal design, the tolerances
    (n,) as a tuple, the sample count, distribution and seed, ``axes`` and the tool."""

    design: Design
    tolerances: tuple
    samples: int
    distribution: str
    seed: int
    axes: bool = False
    tool: ToolFrame | None = None


@lru_cache(maxsize=2)
def _sample_set(tolerances: tuple, count: int, distribution: str, seed: int) -> SampleSet:
    # Kept per process: a worker generates a study's samples once for all its batches.
    return SampleSet(tolerance_samples(np.array(tolerances), count, distribution, seed))


def study_batch(poses: np.ndarray, spec: StudySpec) -> ToleranceBatch:
    """:func:`tolerance_batch` of one chunk of task poses (P, 6) of the study ``spec``:
    the function the engine maps over the chunks."""
    sampled = _sample_set(spec.tolerances, spec.samples, spec.distribution, spec.seed)
    return tolerance_batch(spec.design, poses, sampled, axes=spec.axes, tool=spec.tool)


def study_chunks(poses: np.ndarray, samples: int) -> list[np.ndarray]:
    """The task poses (P, 6) in the consecutive chunks of a study of ``samples`` machines:
    about :data:`BATCH_PAIRS` (pose, sample) pairs each."""
    size = max(1, BATCH_PAIRS // samples)
    return [poses[start : start + size] for start in range(0, len(poses), size)]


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
    engine: Engine | None = None,
    workers: int | None = 1,
    scheduler: str | None = None,
    progress: Progress | None = None,
    cancel: CancelToken | None = None,
) -> ToleranceResult:
    """Monte Carlo tolerance study of ``design`` over task poses (P, 6).

    ``tolerances`` (n,) from :func:`tolerance_vector`; ``samples`` quasi-random machines;
    ``validate`` > 0 compares the first-order errors of that many samples (at up to 20
    task poses) with :func:`~hybridpm.analysis.tolerance_exact.exact_pose_errors`.

    The poses go in chunks of :func:`study_chunks` to ``engine`` (kept open), or to one
    made from ``workers`` and ``scheduler`` and closed at the end: by default this
    process (whose chunk threads already use every core), ``workers=N`` a local dask
    cluster, ``scheduler`` an existing one (see :class:`hybridpm.engine.Engine`).  Every
    engine gives the same result.  ``progress(poses done, poses in all)`` is called after
    each chunk (an exception it raises stops the study); a set ``cancel`` token raises
    :class:`hybridpm.engine.Cancelled`.
    """
    params = GeometryParameters(design, axes)
    tol = np.asarray(tolerances, dtype=float)
    if tol.shape != (params.size,):
        raise ValueError(f"tolerances must have shape ({params.size},), got {tol.shape}")
    _check_sampling(samples, distribution)  # before any engine starts
    arr, _ = as_batch(poses, 6)
    if len(arr) > MAX_POSES:
        raise ValueError(f"at most {MAX_POSES} task poses, got {len(arr)}")
    spec = StudySpec(design, tuple(tol.tolist()), samples, distribution, seed, axes, tool)
    chunks = study_chunks(arr, samples)
    ends = np.cumsum([len(c) for c in chunks])

    def report(done: int, total: int) -> None:
        progress(int(ends[done - 1]), len(arr))

    own = engine is None
    if own:
        engine = Engine(workers=workers, scheduler=scheduler)
    try:
        batches = engine.map(
            study_batch, chunks, spec, progress=report if progress else None, cancel=cancel
        )
    finally:
        if own:
            engine.close()
    validation = None
    if validate:
        # The first samples of a Sobol sequence do not depend on how many are drawn.
        first = tolerance_samples(tol, min(validate, samples), distribution, seed)
        sub = arr[np.linspace(0, len(arr) - 1, min(20, len(arr))).astype(int)]
        exact = exact_pose_errors(design, sub, first, axes=axes, tool=tool)
        linear = np.einsum("pin,mn->mpi", sensitivity_matrix(params, sub, tool), first)
        weight = np.array([1.0] * 3 + [design.characteristic_length] * 3)
        scale = np.nanmax(np.abs(exact * weight))
        validation = {
            "samples": len(first),
            "poses": len(sub),
            "max_difference": float(np.nanmax(np.abs((linear - exact) * weight)) / scale),
        }
    return combine(params.names, batches, validation)
