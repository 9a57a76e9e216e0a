"""Kinematic calibration: a built machine's geometry from measured poses and readings.

Measurements are platform poses x_i measured from outside (a laser tracker, a camera) and
the six actuator readings q_i at each.  The geometry (:mod:`.parameters`: 42 parameters,
48 with the motor axes) is found by least squares on the **actuator residuals**
q_i - IK(x_i; geometry), closed form and cheap, weighted so that they are the pose
residuals to first order: with pose noise S_x and reading noise S_q the residual of pose i
has the covariance S_q + J_i^-1 S_x J_i^-T (J_i^-1 the inverse Jacobian), and each
residual is whitened by its Cholesky factor.  This is the first-order maximum-likelihood
estimate of the errors-in-variables problem, the same as the pose-based one (measured pose
against the FK of the readings) without a forward solve in the loop; the weights are made
on the reference geometry, then once more on the estimate.  docs/calibration.md says why.

Identifiability: the whitened identification Jacobian is scaled to unit columns; columns
are taken in :attr:`~.parameters.GeometryParameters.priority` order and a column that adds
nothing to the span of those before it (relative remainder below ``RANK_TOL``) is
redundant: fixed at its reference value and named.  The rank, the condition number and the
observability indices are those of the kept, scaled columns.

Over 400 lines: the residuals, their weights, the identifiability analysis and the report
use the same whitened Jacobian; one module keeps it built once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..kinematics.forward import forward_kinematics
from ..kinematics.jacobian import conditioning, inverse_jacobian
from ..model.design import LENGTH_RANGE, Design
from ..model.pose import as_batch, rotation_angle, wrap_reading
from ..parallel import serial_blas
from .limits import check_limits
from .parameters import GeometryParameters

#: Relative remainder of a unit column below which it is redundant.
RANK_TOL = 1e-8
#: Robust losses of :func:`scipy.optimize.least_squares` that :func:`calibrate` accepts.
LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
#: Most measurements one calibration takes.
MAX_MEASUREMENTS = 100_000


@dataclass(frozen=True)
class NoiseModel:
    """Standard deviations of the measurements (design unit and radians).

    ``position`` and ``orientation`` of each measured pose (per coordinate, the rotation as
    a small rotation vector), ``motor`` and ``piston`` of each reading.  Angles are at most
    pi, lengths at most the largest design length (``LENGTH_RANGE``).
    """

    position: float = 0.01
    orientation: float = math.radians(0.001)
    motor: float = math.radians(0.001)
    piston: float = 0.001

    def __post_init__(self) -> None:
        for name, high in (
            ("position", LENGTH_RANGE[1]),
            ("orientation", math.pi),
            ("motor", math.pi),
            ("piston", LENGTH_RANGE[1]),
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"noise {name} must be a finite number >= 0, got {value!r}")
            if value > high:
                raise ValueError(f"noise {name} must be at most {high:g}, got {value:g}")
        if self.position == self.orientation == 0 and (self.motor == 0 or self.piston == 0):
            raise ValueError("noise: give the pose noise or both reading noises (not all zero)")


def whitening(design: Design, poses: np.ndarray, noise: NoiseModel) -> np.ndarray:
    """Matrices W_i (N, 6, 6) with W_i C_i W_i^T = I for the residual covariances C_i."""
    jinv = inverse_jacobian(design, poses)
    sx = np.array([noise.position] * 3 + [noise.orientation] * 3) ** 2
    sq = np.array([noise.motor] * 3 + [noise.piston] * 3) ** 2
    cov = np.einsum("nij,j,nkj->nik", jinv, sx, jinv) + np.diag(sq)
    chol = np.linalg.cholesky(cov)
    return np.linalg.solve(chol, np.broadcast_to(np.eye(6), chol.shape))


def actuator_residuals(params: GeometryParameters, values, poses, readings) -> np.ndarray:
    """Readings minus the IK of the measured poses (N, 6); motor differences wrapped."""
    r = readings - params.readings(values, poses)
    r[:, :3] = wrap_reading(r[:, :3])
    return r


@dataclass(frozen=True)
class Identifiability:
    """Which parameters a set of poses identifies.

    Attributes
    ----------
    identifiable : array (n,) of bool
        Kept parameters; the others are redundant (fixed at their reference values).
    redundant : tuple of str
        Names of the redundant parameters.
    rank : int
    singular_values : array (rank,)
        Of the whitened Jacobian of the kept parameters, columns scaled to unit norm.
    condition_number : float
        Largest over smallest singular value.
    observability : dict
        ``O1`` (Borm and Menq: geometric mean of the singular values over sqrt(rows)),
        ``O3`` (smallest over largest), ``O4`` (smallest^2 over largest, the noise
        amplification index).
    """

    identifiable: np.ndarray
    redundant: tuple[str, ...]
    rank: int
    singular_values: np.ndarray
    condition_number: float
    observability: dict


def identifiability(params: GeometryParameters, jacobian: np.ndarray) -> Identifiability:
    """Identifiability of the parameters from a (whitened) identification Jacobian (M, n)."""
    A = np.asarray(jacobian, dtype=float)
    norms = np.linalg.norm(A, axis=0)
    scale = norms.max() if norms.size else 0.0
    keep = np.zeros(params.size, dtype=bool)
    basis = np.empty((A.shape[0], 0))
    for j in params.priority:
        if norms[j] <= RANK_TOL * scale:
            continue
        col = A[:, j] / norms[j]
        for _ in range(2):  # twice for the orthogonality lost to rounding
            col = col - basis @ (basis.T @ col)
        remainder = np.linalg.norm(col)
        if remainder > RANK_TOL:
            keep[j] = True
            basis = np.column_stack([basis, col / remainder])
    sv = np.linalg.svd(A[:, keep] / norms[keep], compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv.size else math.inf
    observability = {
        "O1": float(np.exp(np.mean(np.log(sv))) / math.sqrt(A.shape[0])) if sv.size else 0.0,
        "O3": float(sv[-1] / sv[0]) if sv.size else 0.0,
        "O4": float(sv[-1] ** 2 / sv[0]) if sv.size else 0.0,
    }
    redundant = tuple(n for n, k in zip(params.names, keep, strict=True) if not k)
    return Identifiability(keep, redundant, int(keep.sum()), sv, cond, observability)


def pose_errors(design: Design, poses, readings) -> np.ndarray:
    """Position (length) and rotation (radians) errors (N, 2) between measured poses and
    the forward kinematics of the readings on ``design``; NaN where FK fails."""
    fk = forward_kinematics(design, readings, guess=poses)
    out = np.full((len(poses), 2), np.nan)
    ok = np.atleast_1d(fk.converged)
    if ok.any():
        fp = np.atleast_2d(fk.pose)[ok]
        out[ok, 0] = np.linalg.norm(fp[:, :3] - poses[ok, :3], axis=1)
        out[ok, 1] = np.atleast_1d(rotation_angle(fp, poses[ok]))
    return out


def _rms(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(finite**2))) if finite.size else math.nan


def residual_summary(params: GeometryParameters, values, poses, readings) -> dict:
    """Rms residuals of a geometry: pose-based (``position``, ``orientation`` in radians,
    from FK) and actuator-based (``motor`` radians, ``piston``), and ``fk_failures``."""
    errors = pose_errors(params.design(values), poses, readings)
    act = actuator_residuals(params, values, poses, readings)
    return {
        "position": _rms(errors[:, 0]),
        "orientation": _rms(errors[:, 1]),
        "motor": _rms(act[:, :3]),
        "piston": _rms(act[:, 3:]),
        "fk_failures": int(np.count_nonzero(np.isnan(errors[:, 0]))),
    }


@dataclass(frozen=True)
class CalibrationResult:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    design : Design
        The calibrated machine.
    parameters : GeometryParameters
    nominal, estimate, std_error : arrays (n,)
        Reference values, estimates and standard errors (NaN for redundant parameters),
        design unit and radians.
    identifiability : Identifiability
        At the estimate and the measured poses.
    rms_before, rms_after : dict
        :func:`residual_summary` of the reference and of the calibrated geometry.
    variance_factor : float
        Sum of the squared whitened residuals over the degrees of freedom (about 1 when
        the noise model is right); the standard errors are scaled by its square root.
    evaluations : int
        Residual evaluations of the solver.
    """

    design: Design
    parameters: GeometryParameters
    nominal: np.ndarray
    estimate: np.ndarray
    std_error: np.ndarray
    identifiability: Identifiability
    rms_before: dict
    rms_after: dict
    variance_factor: float
    evaluations: int
    noise: NoiseModel = field(default_factory=NoiseModel)

    def rows(self) -> list[dict]:
        """One dict per parameter: name, unit, nominal, estimate, std_error, identifiable
        (angles in radians)."""
        p = self.parameters
        return [
            {
                "name": name,
                "unit": "rad" if p.is_angle[j] else "length",
                "nominal": float(self.nominal[j]),
                "estimate": float(self.estimate[j]),
                "std_error": float(self.std_error[j]),
                "identifiable": bool(self.identifiability.identifiable[j]),
            }
            for j, name in enumerate(p.names)
        ]


def _check_measurements(poses, readings) -> tuple[np.ndarray, np.ndarray]:
    x, _ = as_batch(poses, 6, "poses")
    q, _ = as_batch(readings, 6, "readings")
    if x.shape != q.shape:
        raise ValueError(f"poses and readings differ in count: {len(x)} and {len(q)}")
    if len(x) > MAX_MEASUREMENTS:
        raise ValueError(f"at most {MAX_MEASUREMENTS} measurements, got {len(x)}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(q))):
        raise ValueError("poses and readings must be finite")
    return x, q


def calibrate(
    design: Design,
    poses,
    readings,
    *,
    axes: bool = False,
    noise: NoiseModel | None = None,
    loss: str = "linear",
    f_scale: float = 3.0,
) -> CalibrationResult:
    """Identify the geometry of a built machine from measurements.

    Parameters
    ----------
    design : Design
        The reference (nominal) machine, also the start of the solver.
    poses, readings : arrays (N, 6)
        Measured platform poses and the actuator readings at each (design unit, radians).
    axes : bool
        Also identify the motor-axis directions (48 parameters instead of 42).
    noise : NoiseModel, optional
        Measurement noise (the weights); default :class:`NoiseModel`.
    loss, f_scale
        Robust loss of :func:`scipy.optimize.least_squares` (``LOSSES``) and its scale in
        standard deviations; ``"linear"`` is plain least squares.

    Raises ``ValueError`` for bad or too few measurements (at least one more residual than
    identifiable parameters, so the noise can be estimated; several times that is wise).
    """
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}")
    x, q = _check_measurements(poses, readings)
    with serial_blas():
        return _calibrate(
            design, x, q, axes, NoiseModel() if noise is None else noise, loss, f_scale
        )


def _calibrate(design, x, q, axes, noise, loss, f_scale) -> CalibrationResult:
    params = GeometryParameters(design, axes)
    nominal = params.values(design)
    needed = -(-(params.structural_rank + 1) // 6)
    if len(x) < needed:
        raise ValueError(
            f"calibration needs at least {needed} measurements for {params.structural_rank} "
            f"identifiable parameters, got {len(x)}"
        )
    weights = whitening(design, x, noise)
    free = identifiability(params, _whitened(weights, params.jacobian(nominal, x))).identifiable
    estimate = nominal.copy()
    evaluations = 0
    for _ in range(2):  # weights on the reference, then on the first estimate
        sol = _solve(params, estimate, free, x, q, weights, loss, f_scale)
        estimate[free] = sol.x
        evaluations += sol.nfev
        weights = whitening(params.design(estimate), x, noise)
    A = _whitened(weights, params.jacobian(estimate, x))
    ident = identifiability(params, A)
    r = _whitened(weights, actuator_residuals(params, estimate, x, q)[..., None])[:, 0]
    dof = max(r.size - int(free.sum()), 1)
    variance_factor = float(r @ r / dof)
    std = np.full(params.size, np.nan)
    std[free] = math.sqrt(variance_factor) * _standard_errors(A[:, free])
    return CalibrationResult(
        design=params.design(estimate),
        parameters=params,
        nominal=nominal,
        estimate=estimate,
        std_error=std,
        identifiability=ident,
        rms_before=residual_summary(params, nominal, x, q),
        rms_after=residual_summary(params, estimate, x, q),
        variance_factor=variance_factor,
        evaluations=evaluations,
        noise=noise,
    )


def _whitened(weights: np.ndarray, per_pose: np.ndarray) -> np.ndarray:
    """Rows W_i X_i of per-pose blocks X_i (N, 6, k), stacked to (6 N, k)."""
    return np.matmul(weights, per_pose).reshape(-1, per_pose.shape[-1])


def _solve(params, start, free, x, q, weights, loss, f_scale):
    values = start.copy()

    def residuals(u):
        values[free] = u
        return _whitened(weights, actuator_residuals(params, values, x, q)[..., None])[:, 0]

    def jacobian(u):
        values[free] = u
        return -_whitened(weights, params.jacobian(values, x)[:, :, free])

    method = "lm" if loss == "linear" else "trf"
    return least_squares(
        residuals, start[free], jac=jacobian, method=method, loss=loss, f_scale=f_scale,
        x_scale="jac",
    )  # fmt: skip


def _standard_errors(A: np.ndarray) -> np.ndarray:
    """sqrt(diag((A^T A)^-1)) through the SVD of the column-scaled A."""
    norms = np.linalg.norm(A, axis=0)
    _, s, vt = np.linalg.svd(A / norms, full_matrices=False)
    return np.sqrt(np.sum((vt / s[:, None]) ** 2, axis=0)) / norms


def candidate_poses(
    design: Design, count: int, seed: int = 0, min_conditioning: float = 0.05
) -> np.ndarray:
    """Random reachable, well-conditioned poses (count, 6) for measurement planning.

    Drawn in a box about the reset pose (x, y within 0.3 stroke, z from 0.7 to 1.3 stroke,
    roll and pitch within 20 degrees, yaw within 45); reachable with leg interference and
    an inverse condition number of at least ``min_conditioning``.
    """
    if not (isinstance(count, int) and 1 <= count <= MAX_MEASUREMENTS):
        raise ValueError(f"count must be an integer in 1..{MAX_MEASUREMENTS}, got {count!r}")
    rng = np.random.default_rng(seed)
    s = design.stroke
    hi = np.array([0.3 * s, 0.3 * s, 1.3 * s, math.radians(20), math.radians(20), math.radians(45)])
    lo = -hi
    lo[2] = 0.7 * s
    found = np.empty((0, 6))
    for _ in range(50):
        cand = rng.uniform(lo, hi, (4 * count, 6))
        ok = check_limits(design, cand).ok
        ok[ok] = np.atleast_1d(conditioning(design, cand[ok])[0]) >= min_conditioning
        found = np.concatenate([found, cand[ok]])
        if len(found) >= count:
            return found[:count]
    raise ValueError(f"found only {len(found)} reachable, well-conditioned poses of {count}")


def select_poses(
    design: Design,
    candidates,
    count: int,
    *,
    axes: bool = False,
    noise: NoiseModel | None = None,
) -> np.ndarray:
    """Indices (count,) of the candidate poses that make the identification best conditioned.

    Greedy D-optimal design: each step adds the candidate that most increases the
    determinant of the information matrix A^T A of the identifiable parameters (whitened,
    unit-scaled columns over all candidates); a tiny ridge makes the first steps defined.
    """
    x, _ = as_batch(candidates, 6, "candidates")
    if not (isinstance(count, int) and 1 <= count <= len(x)):
        raise ValueError(f"count must be an integer in 1..{len(x)}, got {count!r}")
    noise = NoiseModel() if noise is None else noise
    with serial_blas():
        return _greedy_d_optimal(design, x, count, axes, noise)


def _greedy_d_optimal(design, x, count, axes, noise) -> np.ndarray:
    params = GeometryParameters(design, axes)
    G = np.matmul(whitening(design, x, noise), params.jacobian(params.values(design), x))
    ident = identifiability(params, G.reshape(-1, params.size))
    A = G[:, :, ident.identifiable]
    A = A / np.linalg.norm(A.reshape(-1, A.shape[-1]), axis=0)
    info = 1e-9 * np.eye(A.shape[-1])
    chosen = np.zeros(len(x), dtype=bool)
    out = []
    for _ in range(count):
        chol = np.linalg.cholesky(info)
        B = np.linalg.solve(chol, np.swapaxes(A, 1, 2))  # (N, k, 6): L^-1 A_i^T
        gain = np.linalg.slogdet(np.eye(6) + np.swapaxes(B, 1, 2) @ B)[1]
        gain[chosen] = -np.inf
        best = int(np.argmax(gain))
        chosen[best] = True
        out.append(best)
        info = info + A[best].T @ A[best]
    return np.array(out)
