"""The exact route of the tolerance analysis: forward kinematics of every sampled machine.

A machine built with the parameter deviations delta (:mod:`.parameters`), driven with the
nominal inverse kinematics of a task pose, reaches another pose; this solves for it, to
validate the first-order errors of :mod:`.tolerance` on a few samples.
"""

from __future__ import annotations

import numpy as np

from ..kinematics.forward import forward_kinematics
from ..kinematics.inverse import inverse_kinematics
from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.toolframe import ToolFrame
from .parameters import GeometryParameters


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
