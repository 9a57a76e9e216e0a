"""Batch evaluation: many designs against every task pose at once, in numpy.

The population of a search shares the task's poses, so the per-pose work (rotations,
twists, the parts of the platform wrench that do not depend on the design) is done once
per task (:func:`prepare`) and the per-pair work is laid out as arrays over (design, pose)
pairs: leg components (6, D, n) for the limit checks of :mod:`hybridpm.analysis.reachable`
and the interference of :mod:`hybridpm.analysis.interference` (their batched forms), and
structure-of-arrays 6 x 6 algebra for the Jacobians, written out entry by entry, since a
LAPACK call per 6 x 6 matrix costs microseconds.

- The homogeneous inverse Jacobian H = S_r J_x S_c (:func:`hybridpm.kinematics.jacobian.
  homogeneous_jacobian`) of every pair, and Q = H H^T, whose eigenvalues are the squared
  singular values of H.
- Conditioning: the inverse condition number k = sqrt(lambda_min / lambda_max) of Q.
  Exact eigenvalues for every pair would cost a LAPACK call each, so the worst pose is
  found by certificates: an upper bound of k from Rayleigh quotients with reference
  eigenvectors (from one design, once per task), the exact k (LAPACK) at the few poses
  with the smallest bound, and for every other pose a Cholesky factorisation of
  Q - m^2 b I (b >= lambda_max, from Gershgorin and Frobenius) that proves k >= m.  The
  poses it cannot prove are computed exactly, so the result is the exact minimum.
- Efforts: tau = J^T w (virtual work) with the platform wrench w of Newton-Euler; J^T w =
  diag(L, L, L, 1/s, 1/s, 1/s) Q^-1 H (s f, m / L), solved by the Cholesky factor of Q.
- Accuracy: rows of the forward Jacobian J = S_c H^-1 diag(L, L, L, 1, 1, 1), with
  H^-1 = H^T Q^-1, and the largest eigenvalue of the 3 x 3 error covariance in closed form.

Every value equals the core function's to rounding (the tests compare them on perturbed
machines); the search re-checks the designs it returns with the core functions anyway.
This module is over 400 lines because the algebra of one evaluation belongs together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.interference import leg_components_from, pair_gaps_from
from ..analysis.limits import leg_radius_arg
from ..analysis.reachable import LimitBounds, angles_ok, lengths_ok
from ..kinematics.jacobian import homogeneous_jacobian
from ..model.design import Design
from ..model.legs import ACTUATOR_LEGS, MOTOR_LEGS
from ..model.pose import rotation_matrix
from ..model.units import length_scale
from .check import REQUIREMENTS

#: Measures the batch evaluation computes (objectives name them as ``fast``).
MEASURES = (
    "footprint",
    "conditioning",
    "peak_torque",
    "peak_force",
    "position_error",
    "orientation_error",
)
#: (design, pose) pairs per chunk: the temporaries of a chunk stay in the cache.
CHUNK = 4096
#: Most (design, pose) pairs held at once (the per-pair Q of a group of designs).
MAX_PAIRS = 1 << 18
#: Poses per design whose conditioning is computed exactly before the certificates.
CANDIDATES = 4
#: Most poses per design computed exactly when the certificates leave more open; beyond
#: it the value is the minimum over the ones computed (an upper bound of the true one).
MAX_EXACT = 64
_S = length_scale("mm")  # metres per mm
# Index of the lower-triangle entry (i, j), i >= j, of a symmetric 6 x 6 matrix.
_T = [
    [i * (i + 1) // 2 + j if j <= i else j * (j + 1) // 2 + i for j in range(6)] for i in range(6)
]


@dataclass(frozen=True)
class Prepared:
    """The per-pose data of a task, computed once (:func:`prepare`) and shared by batches."""

    task: object
    R: np.ndarray  # (N, 3, 3)
    needs: frozenset  # what the task needs: "conditioning", "efforts", "speeds", "accuracy"
    reference_max: np.ndarray | None  # (N, 6) unit eigenvectors of lambda_max of a design's Q
    reference_min: np.ndarray | None  # (N, 6) of lambda_min
    twists: np.ndarray | None  # (N, 6) SI
    twist_rates: np.ndarray | None  # (N, 6) SI
    wrench0: np.ndarray | None  # (N, 6) SI: force and the moment of the force about the origin
    inertia_moments: np.ndarray | None  # (6, N, 3): moment per unit entry of the inertia
    inertia_model: tuple | None  # (A, B): the inertia A + B r^2 of Load.inertia_model


@dataclass
class BatchResult:
    """Per-design outcomes of :func:`evaluate_batch` (D designs).

    Attributes
    ----------
    violations : array (D, len(REQUIREMENTS))
        How far each requirement is missed, as in :meth:`DesignCheck.violations`.
    measures : dict
        Measure name -> (values (D,), pose index (D,), -1 for none); NaN for designs that
        fail reachability (their measures are not computed).
    first_unreachable : array (D,)
        Index of the first unreachable task pose, -1 when all are reachable.
    """

    violations: np.ndarray
    measures: dict
    first_unreachable: np.ndarray


def prepare(task, measures) -> Prepared:
    """The per-pose data of ``task`` for the batch measures ``measures`` it needs."""
    req = task.requirements
    needs = set()
    if "conditioning" in measures or req.min_conditioning > 0:
        needs.add("conditioning")
    if {"peak_torque", "peak_force"} & set(measures) or req.efforts_rated:
        needs.add("efforts")
    if req.speeds_rated:
        needs.add("speeds")
    if {"position_error", "orientation_error"} & set(measures):
        needs.add("accuracy")
    poses = task.poses
    R = rotation_matrix(poses)
    ref_max = ref_min = None
    if "conditioning" in needs:
        ref_max, ref_min = _reference_vectors(task, poses)
    out = dict(
        twists=None, twist_rates=None, wrench0=None, inertia_moments=None, inertia_model=None
    )
    if needs & {"efforts", "speeds"}:
        out.update(_motion_data(task, R))
    return Prepared(task, R, frozenset(needs), ref_max, ref_min, **out)


def _any_design(task) -> Design:
    """One valid design in the bounds: the centre, else the corner with the smallest inner
    and the largest outer radii (which the task's checks guarantee valid)."""
    lo, hi = task.bounds
    try:
        return task.design(0.5 * (lo + hi))
    except ValueError:
        corner = [lo[i] if "inner" in n else hi[i] for i, n in enumerate(task.variable_names)]
        return task.design(corner)


def _reference_vectors(task, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvectors of the largest and smallest eigenvalues of Q for one design."""
    with np.errstate(invalid="ignore", divide="ignore"):
        h = homogeneous_jacobian(_any_design(task), poses)
    h = np.where(np.isfinite(h), h, 0.0)
    _, vectors = np.linalg.eigh(h @ np.swapaxes(h, 1, 2))
    return vectors[:, :, -1], vectors[:, :, 0]


#: The six independent entries (i, j) of a symmetric 3 x 3 tensor.
_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _motion_data(task, R: np.ndarray) -> dict:
    """Twists and the design-independent parts of the Newton-Euler wrench (SI).

    The moment I alpha + omega x I omega of the platform is linear in its inertia tensor I
    (platform frame), the one part that depends on the design (the plate's radius): it is
    kept as the moments of the six unit tensors, to be weighted by each design's I.  Mass
    and centre of mass of platform and payload do not depend on the design (the plate is
    centred on the platform origin).
    """
    n = len(task.poses)
    twists, rates = np.zeros((n, 6)), np.zeros((n, 6))
    for motion in task.motions:
        rows = slice(motion.start, motion.start + len(motion.trajectory))
        twists[rows] = motion.trajectory.twists
        rates[rows] = motion.trajectory.twist_rates
    twists[:, :3] *= _S
    rates[:, :3] *= _S
    body = task.load.massprops(_any_design(task)).moving
    c = R @ body.com
    w, alpha = twists[:, 3:], rates[:, 3:]
    a_com = rates[:, :3] + np.cross(alpha, c) + np.cross(w, np.cross(w, c))
    force = body.mass * (a_com - np.asarray(task.load.gravity))
    moments = np.empty((6, n, 3))
    for k, (i, j) in enumerate(_SYM):
        E = np.zeros((3, 3))
        E[i, j] = E[j, i] = 1.0
        ER = R @ E @ np.swapaxes(R, 1, 2)
        moments[k] = np.einsum("nij,nj->ni", ER, alpha)
        moments[k] += np.cross(w, np.einsum("nij,nj->ni", ER, w))
    return dict(
        twists=twists,
        twist_rates=rates,
        wrench0=np.concatenate([force, np.cross(c, force)], axis=1),
        inertia_moments=moments,
        inertia_model=task.load.inertia_model(),
    )


# -- the designs of a batch -----------------------------------------------------------


class _Stack:
    """Per-leg constants of D designs as columns (6, D, 1) (or (3, D, 1), motor legs)."""

    def __init__(self, designs: list[Design], task):
        req = task.requirements
        self.designs = designs
        radii = np.array([leg_radius_arg(d, req.leg_radius) for d in designs])
        self.bounds = LimitBounds.stacked([req.checked_design(d) for d in designs], radii)
        self.contact2 = ((2.0 * radii) ** 2)[:, None]
        data = [d.derived for d in designs]

        def columns(name: str, legs=slice(None)) -> tuple:
            arr = np.stack([getattr(x, name)[legs] for x in data], axis=1)
            return tuple(arr[:, :, k : k + 1] for k in range(3))

        self.p, self.b = columns("platform_points"), columns("base_points")
        self.e1, self.e2 = columns("tangents", MOTOR_LEGS), columns("normals", MOTOR_LEGS)
        self.flat = all(x.flat_platform for x in data)
        self.planar = all(x.planar_base for x in data)
        self.L = np.array([d.characteristic_length for d in designs])[:, None]

    def legs(self, R: np.ndarray, t: np.ndarray) -> tuple:
        """Leg components (6, D, n) at poses with rotations R (n, 3, 3), positions t (n, 3)."""
        return leg_components_from(self.p, self.b, self.flat, R, t)

    def reachable(self, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(D, n) verdicts of :func:`hybridpm.analysis.reachable.reachable_mask`."""
        d = self.legs(R, t)
        len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        ok = lengths_ok(self.bounds, len2)
        normal = tuple(R[None, :, k, 2] for k in range(3))
        ok &= angles_ok(self.bounds, *d, len2, normal)
        if np.any(self.contact2 > 0.0):
            for gap2 in pair_gaps_from(self.b, self.planar, d, len2):
                ok &= np.min(gap2, axis=0) >= self.contact2
        return ok


def _dot3(u: tuple, v: tuple):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u: tuple, v: tuple) -> tuple:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


class _Pairs:
    """The Jacobian algebra of one chunk of (design, pose) pairs, flattened to (M,) arrays."""

    def __init__(self, stack: _Stack, R: np.ndarray, t: np.ndarray):
        d = stack.legs(R, t)
        shape = d[0].shape[1:]
        tt = tuple(t[None, :, k] for k in range(3))
        arm = tuple(d[k] + stack.b[k] - tt[k] for k in range(3))
        m = MOTOR_LEGS
        dm, arm_m = tuple(x[m] for x in d), tuple(x[m] for x in arm)
        a, b = _dot3(dm, stack.e2), _dot3(dm, stack.e1)
        rho = np.sqrt(a * a + b * b)
        normal = tuple((b * stack.e2[k] - a * stack.e1[k]) / rho for k in range(3))
        p = ACTUATOR_LEGS[3:]
        dp, arm_p = tuple(x[p] for x in d), tuple(x[p] for x in arm)
        length = np.sqrt(_dot3(dp, dp))
        unit = tuple(x / length for x in dp)
        L = stack.L
        H = np.empty((6, 6) + shape)
        H[:3, :3] = np.stack(normal, axis=1) * (L / rho)[:, None]
        H[:3, 3:] = np.stack(_cross(arm_m, normal), axis=1) / rho[:, None]
        H[3:, :3] = np.stack(unit, axis=1)
        H[3:, 3:] = np.stack(_cross(arm_p, unit), axis=1) / L
        self.shape = shape
        self.H = H.reshape(6, 6, -1)
        self.L = np.broadcast_to(L, shape).reshape(-1)
        # Kept for the actuator rates: leg vectors, arms, unit vectors, motor projections.
        self.d, self.arm, self.unit, self.ab = d, arm, unit, (a, b)
        self.Q = np.empty((21, self.H.shape[-1]))
        for i in range(6):
            for j in range(i + 1):
                q = self.Q[_T[i][j]]
                np.multiply(self.H[i, 0], self.H[j, 0], out=q)
                for c in range(1, 6):
                    q += self.H[i, c] * self.H[j, c]
        self._chol = None

    def q(self, i: int, j: int) -> np.ndarray:
        return self.Q[_T[i][j]]

    def cholesky(self):
        if self._chol is None:
            self._chol = cholesky(self.Q)
        return self._chol

    def solve(self, x: list) -> list:
        """Q^-1 x for six (M,) arrays x."""
        return cho_solve(self.cholesky(), x)


# -- structure-of-arrays 6 x 6 algebra ----------------------------------------------------


def cholesky(Q: np.ndarray, shift=0.0, sign: float = 1.0):
    """Cholesky factor of A = sign Q - shift I for packed symmetric matrices Q (21, M).

    Returns (L packed (21, M), 1 / diag(L) (6, M), ok (M,)): ok is False where A is not
    positive definite (or not finite); L is then not meaningful there.
    """
    L = np.empty_like(Q)
    inv = np.empty((6, Q.shape[1]))
    ok = np.ones(Q.shape[1], dtype=bool)
    for j in range(6):
        s = sign * Q[_T[j][j]] - shift
        for k in range(j):
            s = s - L[_T[j][k]] ** 2
        ok &= s > 0.0
        L[_T[j][j]] = root = np.sqrt(np.where(s > 0.0, s, 1.0))
        inv[j] = 1.0 / root
        for i in range(j + 1, 6):
            s = sign * Q[_T[i][j]]
            for k in range(j):
                s = s - L[_T[i][k]] * L[_T[j][k]]
            L[_T[i][j]] = s * inv[j]
    return L, inv, ok


def cho_solve(factor, x: list) -> list:
    """A^-1 x for the factor of :func:`cholesky` and six (M,) arrays x."""
    L, inv, _ = factor
    w = []
    for i in range(6):
        s = x[i]
        for k in range(i):
            s = s - L[_T[i][k]] * w[k]
        w.append(s * inv[i])
    z = [None] * 6
    for i in reversed(range(6)):
        s = w[i]
        for k in range(i + 1, 6):
            s = s - L[_T[k][i]] * z[k]
        z[i] = s * inv[i]
    return z


def _quadratic(Q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v^T Q v for packed Q (21, M) and vectors v (M, 6)."""
    total = 0.0
    for i in range(6):
        for j in range(i + 1):
            term = Q[_T[i][j]] * v[:, i] * v[:, j]
            total = total + (term if i == j else 2.0 * term)
    return total


def _product_norm(Q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """|Q v| for packed Q (21, M) and vectors v (M, 6)."""
    total = 0.0
    for i in range(6):
        row = sum(Q[_T[i][j]] * v[:, j] for j in range(6))
        total = total + row * row
    return np.sqrt(total)


def _largest_bound(Q: np.ndarray) -> np.ndarray:
    """An upper bound of lambda_max: the smaller of Gershgorin's and the Frobenius norm."""
    rows = [sum(np.abs(Q[_T[i][j]]) for j in range(6)) for i in range(6)]
    gershgorin = np.max(rows, axis=0)
    frobenius = np.sqrt(
        sum((1.0 if i == j else 2.0) * Q[_T[i][j]] ** 2 for i in range(6) for j in range(i + 1))
    )
    return np.minimum(gershgorin, frobenius)


def exact_conditioning(Q: np.ndarray) -> np.ndarray:
    """sqrt(lambda_min / lambda_max) of packed Q (21, M) by LAPACK; 0 where not finite."""
    full = np.empty((Q.shape[1], 6, 6))
    for i in range(6):
        for j in range(6):
            full[:, i, j] = Q[_T[i][j]]
    finite = np.all(np.isfinite(full), axis=(1, 2))
    lam = np.linalg.eigvalsh(np.where(finite[:, None, None], full, 0.0))
    out = np.sqrt(np.clip(lam[:, 0], 0.0, None) / np.where(lam[:, -1] > 0, lam[:, -1], np.inf))
    return np.where(finite, out, 0.0)


def _largest_eigenvalue3(c: dict) -> np.ndarray:
    """Largest eigenvalue of symmetric 3 x 3 matrices with entries c[(i, j)], i <= j, in
    closed form (the trigonometric solution of the characteristic cubic)."""
    q = (c[0, 0] + c[1, 1] + c[2, 2]) / 3.0
    off = c[0, 1] ** 2 + c[0, 2] ** 2 + c[1, 2] ** 2
    p2 = (c[0, 0] - q) ** 2 + (c[1, 1] - q) ** 2 + (c[2, 2] - q) ** 2 + 2.0 * off
    p = np.sqrt(p2 / 6.0)
    safe = np.where(p > 0, p, 1.0)
    b00, b11, b22 = ((c[k, k] - q) / safe for k in range(3))
    b01, b02, b12 = c[0, 1] / safe, c[0, 2] / safe, c[1, 2] / safe
    det = (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    phi = np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0
    return np.where(p > 0, q + 2.0 * p * np.cos(phi), q)


# -- the evaluation -------------------------------------------------------------------


def evaluate_batch(designs: list[Design], prepared: Prepared, measures=()) -> BatchResult:
    """Requirements and ``measures`` (names of :data:`MEASURES`) of ``designs``.

    A design that misses reachability is not evaluated further (its measures are NaN):
    it is infeasible whatever they are.
    """
    unknown = [m for m in measures if m not in MEASURES]
    if unknown:
        raise ValueError(f"unknown measure {unknown[0]!r}; use one of {', '.join(MEASURES)}")
    count, n = len(designs), len(prepared.task.poses)
    result = BatchResult(
        violations=np.zeros((count, len(REQUIREMENTS))),
        measures={m: (np.full(count, np.nan), np.full(count, -1)) for m in measures},
        first_unreachable=np.full(count, -1),
    )
    group = max(1, MAX_PAIRS // n)
    with np.errstate(all="ignore"):
        for start in range(0, count, group):
            rows = np.arange(start, min(start + group, count))
            _reach(designs[start : start + group], prepared, measures, result, rows)
    return result


def _chunks(n: int, designs: int):
    step = max(1, CHUNK // designs)
    return [slice(s, min(s + step, n)) for s in range(0, n, step)]


def _reach(designs, prepared: Prepared, measures, result: BatchResult, rows) -> None:
    task = prepared.task
    stack = _Stack(designs, task)
    n = len(task.poses)
    ok = np.empty((len(designs), n), dtype=bool)
    for sl in _chunks(n, len(designs)):
        ok[:, sl] = stack.reachable(prepared.R[sl], task.poses[sl, :3])
    bad = ~ok
    result.violations[rows, 0] = bad.mean(axis=1)
    result.first_unreachable[rows] = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
    if "footprint" in measures:
        radius = np.hypot(stack.b[0][..., 0], stack.b[1][..., 0]).max(axis=0)
        result.measures["footprint"][0][rows] = radius
    good = np.flatnonzero(ok.all(axis=1))
    if good.size and (prepared.needs or set(measures) - {"footprint"}):
        _jacobians([designs[i] for i in good], prepared, measures, result, rows[good])


class _Running:
    """The largest value over poses seen so far per design, and its pose."""

    def __init__(self, count: int):
        self.value, self.index = np.full(count, -np.inf), np.full(count, -1)

    def add(self, values: np.ndarray, offset: int) -> None:
        values = np.where(np.isnan(values), np.inf, values)
        best = values.argmax(axis=1)
        top = values[np.arange(len(values)), best]
        better = top > self.value
        self.value[better], self.index[better] = top[better], best[better] + offset


def _jacobians(designs, prepared: Prepared, measures, result: BatchResult, rows) -> None:
    task, needs = prepared.task, prepared.needs
    stack = _Stack(designs, task)
    count, n = len(designs), len(task.poses)
    shape = (count, n)
    if "conditioning" in needs:
        Q, up, beta = np.empty((21,) + shape), np.empty(shape), np.empty(shape)
    dynamics = needs & {"efforts", "speeds"}
    if dynamics:
        base, slope = prepared.inertia_model
        radii = np.array([d.platform_outer * _S for d in designs])
        tensors = base + radii[:, None, None] ** 2 * slope
        inertia = np.stack([tensors[:, i, j] for i, j in _SYM], axis=1)
        peaks = {key: _Running(count) for key in ("torque", "force", "motor_speed", "piston_speed")}
    if "accuracy" in needs:
        errors = {key: _Running(count) for key in ("position", "orientation")}
    for sl in _chunks(n, count):
        pairs = _Pairs(stack, prepared.R[sl], task.poses[sl, :3])
        size = sl.stop - sl.start
        if "conditioning" in needs:
            Q[:, :, sl] = pairs.Q.reshape(21, count, size)
            vmax, vmin = (
                np.broadcast_to(v[sl][None], (count, size, 6)).reshape(-1, 6)
                for v in (prepared.reference_max, prepared.reference_min)
            )
            bound = np.sqrt(
                np.clip(_quadratic(pairs.Q, vmin), 0.0, None) / _product_norm(pairs.Q, vmax)
            )
            up[:, sl] = np.where(np.isfinite(bound), np.minimum(bound, 1.0), 0.0).reshape(
                count, size
            )
            beta[:, sl] = _largest_bound(pairs.Q).reshape(count, size)
        if dynamics:
            tau, rates = _efforts(pairs, prepared, sl, stack, inertia)
            for key, values in (("torque", tau[:3]), ("force", tau[3:])):
                peaks[key].add(np.max(np.abs(values), axis=0).reshape(count, size), sl.start)
            if rates is not None:
                for key, values in (("motor_speed", rates[:3]), ("piston_speed", rates[3:])):
                    peaks[key].add(np.max(np.abs(values), axis=0).reshape(count, size), sl.start)
        if "accuracy" in needs:
            for key, values in zip(
                ("position", "orientation"), _accuracy(pairs, task), strict=True
            ):
                errors[key].add(values.reshape(count, size), sl.start)
    req = task.requirements
    if "conditioning" in needs:
        worst, where = _conditioning(Q, up, beta, "conditioning" in measures, req.min_conditioning)
        if "conditioning" in measures:
            result.measures["conditioning"][0][rows] = worst
            result.measures["conditioning"][1][rows] = where
        if req.min_conditioning > 0:
            result.violations[rows, 1] = np.maximum(0.0, 1.0 - worst / req.min_conditioning)
    if dynamics:
        for k, (key, limit) in enumerate(
            (
                ("torque", req.max_torque),
                ("force", req.max_force),
                ("motor_speed", req.max_motor_speed),
                ("piston_speed", req.max_piston_speed),
            )
        ):
            if math.isfinite(limit):
                result.violations[rows, 2 + k] = np.maximum(0.0, peaks[key].value / limit - 1.0)
        for key in ("torque", "force"):
            if f"peak_{key}" in measures:
                result.measures[f"peak_{key}"][0][rows] = peaks[key].value
                result.measures[f"peak_{key}"][1][rows] = peaks[key].index
    if "accuracy" in needs:
        for key in ("position", "orientation"):
            if f"{key}_error" in measures:
                values = errors[key].value
                result.measures[f"{key}_error"][0][rows] = (
                    np.degrees(values) if key == "orientation" else values
                )
                result.measures[f"{key}_error"][1][rows] = errors[key].index


def _conditioning(Q, up, beta, exact_minimum: bool, required: float):
    """Worst inverse condition number per design (see the module docstring) and its pose.

    With ``exact_minimum`` False only ``required`` matters: poses proved at or above it are
    not computed, and a design whose poses are all proved gets +inf.
    """
    count, n = up.shape
    worst, where = np.full(count, np.inf), np.full(count, -1)
    done = np.zeros((count, n), dtype=bool)

    def exact(mask: np.ndarray) -> None:
        di, pi = np.nonzero(mask)
        if di.size == 0:
            return
        k = exact_conditioning(Q[:, di, pi])
        done[di, pi] = True
        order = np.lexsort((k, di))
        di, pi, k = di[order], pi[order], k[order]
        first = np.concatenate([[True], di[1:] != di[:-1]])
        di, pi, k = di[first], pi[first], k[first]
        better = k < worst[di]
        worst[di[better]], where[di[better]] = k[better], pi[better]

    if exact_minimum:
        take = min(CANDIDATES, n)
        pick = np.argpartition(up, take - 1, axis=1)[:, :take]
        mask = np.zeros((count, n), dtype=bool)
        mask[np.arange(count)[:, None], pick] = True
        exact(mask)
        threshold = worst
    else:
        threshold = np.full(count, required)
    tau = (threshold**2)[:, None] * beta
    flat_q, flat_tau = Q.reshape(21, -1), tau.reshape(-1)
    proved = np.empty(count * n, dtype=bool)
    step = 4 * CHUNK
    for s in range(0, count * n, step):
        proved[s : s + step] = cholesky(flat_q[:, s : s + step], flat_tau[s : s + step])[2]
    open_ = ~proved.reshape(count, n) & ~done
    many = np.flatnonzero(open_.sum(axis=1) > MAX_EXACT)
    for d in many:
        idx = np.flatnonzero(open_[d])
        open_[d, idx[np.argsort(up[d, idx])[MAX_EXACT:]]] = False
    exact(open_)
    return worst, where


def _efforts(pairs: _Pairs, prepared: Prepared, sl: slice, stack: _Stack, inertia: np.ndarray):
    """Actuator efforts (6, M) and, if rated or needed, speeds (6, M) of a chunk (SI)."""
    task = prepared.task
    count, size = pairs.shape
    w0 = prepared.wrench0[sl]
    moments = prepared.inertia_moments[:, sl]
    L = stack.L
    y = [np.broadcast_to(_S * w0[None, :, c], pairs.shape) for c in range(3)]
    for c in range(3):
        moment = w0[None, :, 3 + c] + np.einsum("dk,kn->dn", inertia, moments[:, :, c])
        y.append(moment / L)
    y = [v.reshape(-1) for v in y]
    H = pairs.H
    x = [sum(H[k, c] * y[c] for c in range(6)) for k in range(6)]
    z = pairs.solve(x)
    tau = np.array([pairs.L * z[k] for k in range(3)] + [z[k] / _S for k in range(3, 6)])
    load = task.load
    rates = None
    if load.motor_inertia > 0 or load.rod_mass > 0 or "speeds" in prepared.needs:
        rates, accels, unit = _actuator_rates(pairs, prepared, sl, stack)
        tau[:3] += load.motor_inertia * accels[:3]
        g = np.asarray(load.gravity)
        tau[3:] += load.rod_mass * (accels[3:] - _dot3(unit, g))
    return tau, rates


def _actuator_rates(pairs: _Pairs, prepared: Prepared, sl: slice, stack: _Stack):
    """Actuator rates and accelerations (6, M) by differentiating the IK twice (SI), and
    the piston legs' unit vectors (three (3, M) arrays)."""
    tw, tr = prepared.twists[sl], prepared.twist_rates[sl]
    v, w = (tuple(x[None, None, :, k] for k in range(3)) for x in (tw[:, :3], tw[:, 3:]))
    acc, alpha = (tuple(x[None, None, :, k] for k in range(3)) for x in (tr[:, :3], tr[:, 3:]))
    arm = tuple(_S * a for a in pairs.arm)
    d = tuple(_S * x for x in pairs.d)
    w_arm = _cross(w, arm)
    adot = tuple(v[k] + w_arm[k] for k in range(3))
    a_arm, w_w_arm = _cross(alpha, arm), _cross(w, w_arm)
    addot = tuple(acc[k] + a_arm[k] + w_w_arm[k] for k in range(3))
    m, p = MOTOR_LEGS, ACTUATOR_LEGS[3:]
    a, b = (_S * x for x in pairs.ab)
    da, db = _dot3(tuple(x[m] for x in adot), stack.e2), _dot3(tuple(x[m] for x in adot), stack.e1)
    dda, ddb = (_dot3(tuple(x[m] for x in addot), e) for e in (stack.e2, stack.e1))
    rho2 = a * a + b * b
    theta_d = (b * da - a * db) / rho2
    theta_dd = (b * dda - a * ddb) / rho2 - 2.0 * theta_d * (a * da + b * db) / rho2
    dp, vp, ap = (tuple(x[p] for x in vec) for vec in (d, adot, addot))
    length = np.sqrt(_dot3(dp, dp))
    length_d = _dot3(dp, vp) / length
    length_dd = (_dot3(vp, vp) + _dot3(dp, ap) - length_d**2) / length
    flat = [x.reshape(3, -1) for x in (theta_d, length_d, theta_dd, length_dd)]
    unit = tuple(u.reshape(3, -1) for u in pairs.unit)
    return np.concatenate(flat[:2]), np.concatenate(flat[2:]), unit


def _accuracy(pairs: _Pairs, task) -> tuple[np.ndarray, np.ndarray]:
    """Largest 1-sigma position (mm) and orientation (rad) semi-axes of a chunk, (M,) each."""
    H = pairs.H
    sigma = np.array([task.motor_sigma] * 3 + [task.piston_sigma] * 3)
    scale = [pairs.L * sigma[j] if j < 3 else sigma[j] for j in range(6)]
    out = []
    for block, factor in ((range(0, 3), 1.0), (range(3, 6), 1.0 / pairs.L)):
        # Row c of the forward Jacobian: row c of H^-1 = (Q^-1 H[:, c])^T, scaled.
        js = [
            [r * scale[j] * factor for j, r in enumerate(pairs.solve([H[k, c] for k in range(6)]))]
            for c in block
        ]
        cov = {
            (i, j): sum(js[i][k] * js[j][k] for k in range(6))
            for i in range(3)
            for j in range(i, 3)
        }
        out.append(np.sqrt(np.clip(_largest_eigenvalue3(cov), 0.0, None)))
    return out[0], out[1]
