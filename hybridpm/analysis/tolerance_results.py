"""Results of a tolerance study (:mod:`.tolerance`): per chunk of task poses, and joined.

Chunks of the poses see every sample, so joining them is exact: per-pose results are
concatenated, per-sample worst errors maximised, sensitivities summed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Percentile reported besides the worst case.
PERCENTILE = 95.0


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
