"""The Jacobian measures of (design, pose) pairs: conditioning, efforts, actuator speeds and
accuracy, computed pair by pair in compiled loops (:mod:`.algebra`).

Per pair the whole pipeline stays in a few 6 x 6 scratch matrices: written with numpy over
arrays of pairs, every step wrote and read temporaries far larger than the cache, and two
processes shared the memory bandwidth instead of the arithmetic.  The pairs go LANES at a
time (:mod:`.lanes`): the Jacobians and the efforts' solve are loops over the lanes that
LLVM vectorises (one pair per SIMD lane); one pair at a time, the 6 x 6 elimination is a
chain of dependent operations and the CPU mostly waits.

- The leg vectors d = R p + t - B and the homogeneous inverse Jacobian H = S_r J_x S_c
  (:func:`hybridpm.kinematics.jacobian.homogeneous_jacobian`) from them, and Q = H H^T,
  whose eigenvalues are the squared singular values of H (all in actuator order).
- Conditioning: the inverse condition number k = sqrt(lambda_min / lambda_max) of Q.  A
  required minimum m is proved pair by pair without an eigenproblem: a Cholesky
  factorisation of Q - m^2 b I that succeeds proves k >= m for any b >= lambda_max (first
  b = trace Q, then the tighter Gershgorin and Frobenius bound where that fails); only the
  pairs it cannot prove are computed exactly (LAPACK, :func:`grams`).
- Efforts: tau = J^T w (virtual work) with the platform wrench w of Newton-Euler; J^T w =
  diag(L, L, L, 1/s, 1/s, 1/s) H^-T (s f, m / L), solved by Gaussian elimination of H^T
  with partial pivoting (:func:`.lanes.solve`; not by the normal equations: Q^-1 H = H^-T
  for a square H, and the condition number of Q is that of H squared).
- Accuracy: rows of the forward Jacobian J = S_c H^-1 diag(L, L, L, 1, 1, 1), row c of
  H^-1 being H^-T e_c, and the largest eigenvalue of the 3 x 3 error covariance in closed
  form.
- Stiffness: the unloaded K = A^T diag(k) A (A = J^-1 in SI) has the compliance K^-1 =
  J diag(1/k) J^T, whose translational block is the inverse of the translational stiffness
  (the Schur complement of :mod:`hybridpm.analysis.compliance`): the weakest stiffness is
  1 / its largest eigenvalue, the accuracy covariance with sigma^2 = 1/k.

Over 400 lines: every measure comes from the same H and Q of a pair, in the same scratch
matrices, in kernels that call one another; split across modules they would pass them
around between compiled units or compute them again.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.legs import ACTUATOR_LEGS, MOTOR_LEGS
from ..model.units import length_scale
from .algebra import (
    INLINE,
    JIT,
    cholesky,
    gram,
    largest_bound,
    largest_eigenvalue3,
    lu_solve,
    lu_transposed,
    trace,
)
from .lanes import LANES, solve

_S = length_scale("mm")  # metres per mm
#: Relative margin of the conditioning certificates (float64 rounding is about 1e-16).
_CERTIFY = 1.0 + 1e-9
_NONE3, _NONE6 = np.zeros((3, 0)), np.zeros((0, 6))


class Pairs:
    """What the kernels read of D designs (:class:`~hybridpm.optimize.designs.DesignArrays`)
    and of a task's poses (:class:`~hybridpm.optimize.batch.Prepared`).  A pair is given
    by index: design di (into the D designs), pose pi (into the task's poses)."""

    def __init__(self, arrays, prepared):
        def legs(points: np.ndarray, which) -> np.ndarray:
            return np.ascontiguousarray(points[:, which], dtype=float)

        self.geometry = (
            legs(arrays.platform, ACTUATOR_LEGS),
            legs(arrays.base, ACTUATOR_LEGS),
            legs(arrays.tangents, MOTOR_LEGS),
            legs(arrays.normals, MOTOR_LEGS),
            np.ascontiguousarray(arrays.length, dtype=float),
        )
        self.poses = (prepared.rotation, prepared.position)
        task = prepared.task
        load = task.load
        moving = prepared.force is not None
        inertia = (load.motor_inertia, load.rod_mass) if load is not None else (0.0, 0.0)
        self.motion = (
            prepared.force if moving else _NONE3,
            prepared.moment0 if moving else _NONE3,
            prepared.moment_r2 if moving else _NONE3,
            prepared.twists if moving else _NONE6,
            prepared.twist_rates if moving else _NONE6,
            np.asarray(load.gravity if load is not None else (0.0, 0.0, 0.0), dtype=float),
            np.array([*inertia, task.motor_sigma, task.piston_sigma], dtype=float),
        )
        # Inertia of the motors or the rods needs the actuator accelerations for the efforts.
        self.inertia = inertia[0] > 0 or inertia[1] > 0

    def measures(
        self,
        di,
        pi,
        required,
        proxy: bool,
        efforts: bool,
        speeds: bool,
        blocks=(False, False),
        springs=None,
    ):
        """The measures of pairs (di, pi) (K,).

        ``required`` (K,) is the conditioning to prove at each pair (negative: none);
        ``proxy``, ``efforts``, ``speeds`` and ``blocks`` (position, orientation accuracy)
        say what else to compute.  Returns proxy (K,), an estimate of k^2 that orders the
        pairs for the exact computations (it proves nothing), wherever asked for or a
        proof was tried; proved (K,); peaks (4, K): the largest
        |torque|, |force| (SI) and, with ``speeds``, |motor speed|, |piston speed| of the
        pair (NaN where not finite); errors (2, K): the largest 1-sigma position (mm) and
        orientation (rad) semi-axes; compliance (K,), with ``springs`` (motor N m/rad,
        piston N/m): the largest translational compliance (m/N), 1 / the weakest
        translational stiffness (inf or NaN at a singular pose).  What was not asked for is
        NaN.
        """
        di, pi = _indices(di), _indices(pi)
        estimate, proved = np.full(di.size, np.nan), np.zeros(di.size, dtype=bool)
        peaks, errors = np.full((4, di.size), np.nan), np.full((2, di.size), np.nan)
        required = np.ascontiguousarray(required, dtype=float)
        compliance = np.full(di.size, np.nan)
        rates = speeds or (efforts and self.inertia)
        flags = (proxy, efforts, rates, bool(blocks[0]), bool(blocks[1]), springs is not None)
        # The compliance is the accuracy covariance with sigma^2 = 1/k; J's motor columns
        # in m/rad are s times those in mm/rad, its piston columns and position rows are
        # the same in m and in mm.
        motor, piston = springs if springs is not None else (1.0, 1.0)
        soft = np.array([_S / math.sqrt(motor), 1.0 / math.sqrt(piston)])
        _measures(self.geometry, self.poses, self.motion, di, pi, required, flags, soft,
                  estimate, proved, peaks, errors, compliance)  # fmt: skip
        return estimate, proved, peaks, errors, compliance

    def grams(self, di, pi) -> np.ndarray:
        """Q = H H^T (K, 6, 6) of pairs (di, pi) (K,)."""
        di, pi = _indices(di), _indices(pi)
        out = np.empty(36 * di.size)
        _grams(self.geometry, self.poses, di, pi, out)
        return out.reshape(-1, 6, 6)

    def proved_near(self, di, pi, rho, spread, required: float) -> np.ndarray:
        """(K,) True where k >= ``required`` is proved for every pose whose leg vectors lie
        within ``rho`` (6, K), actuator order, of those of pairs (di, pi) (K,) (group
        centres), with ||R - R_c||_2 <= ``spread`` (K,).

        From the leg balls, every row of H moves by a bounded amount (the unit vectors by
        2 rho / |d|, the motor rows' 1 / rho_m by rho / (rho_m (rho_m - rho)), the arms by
        ||R - R_c|| |p|), so ||H - H_c||_2 <= delta, and Weyl's inequality moves every
        singular value by at most delta: k >= (sigma_min(H_c) - delta) / (sigma_max(H_c)
        + delta).  sigma_max(H_c) is bounded from Q_c, sigma_min(H_c) >= t proved by a
        Cholesky factorisation of Q_c - t^2 I.
        """
        di, pi = _indices(di), _indices(pi)
        out = np.zeros(di.size, dtype=bool)
        rho = np.ascontiguousarray(rho, dtype=float)
        spread = np.ascontiguousarray(spread, dtype=float)
        _near(self.geometry, self.poses, di, pi, rho, spread, float(required), out)
        return out


def _indices(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.int64)


#: Where the entries of one lane lie in the Jacobian buffer of :func:`_jacobians`: H (36),
#: the arms R p (18), the leg vectors d (18), the motor legs' (a, b) (6).
_ARM, _D, _AB, _OUT = 36, 54, 72, 78
#: ... and in its staging buffer of the inputs: p and B (18 each), e1 and e2 (9 each), L,
#: R (9), t (3).
_P, _B, _E1, _E2, _L, _R, _T, _IN = 0, 18, 36, 45, 54, 55, 64, 67


@njit(**INLINE)
def _scratch():
    """Q, F, G (36,), inv (6,), h (36,) of one pair; the Jacobian buffer of LANES pairs
    and its views H, arm, d, ab (:data:`_ARM`), the staging buffer of the inputs."""
    out = np.empty(_OUT * LANES)
    return (
        np.empty(36), np.empty(36), np.empty(36), np.empty(6), np.empty(36), out,
        out[: _ARM * LANES], out[_ARM * LANES : _D * LANES], out[_D * LANES : _AB * LANES],
        out[_AB * LANES :], np.empty(_IN * LANES),
    )  # fmt: skip


@njit(**INLINE)
def _stage(geometry, poses, di, pi, first, inputs) -> None:
    """What the LANES pairs from ``first`` read, side by side (lanes past the last pair
    repeat it): gathered once, so that the arithmetic reads one array and writes another
    (LLVM vectorises a loop only where it can rule out overlaps between its arrays)."""
    P, B, E1, E2, length = geometry
    R, t = poses
    last = di.size - 1
    for lane in range(LANES):
        k = min(first + lane, last)
        i, n = di[k], pi[k]
        for v in range(6):
            for c in range(3):
                inputs[(_P + 3 * v + c) * LANES + lane] = P[i, v, c]
                inputs[(_B + 3 * v + c) * LANES + lane] = B[i, v, c]
        for v in range(3):
            for c in range(3):
                inputs[(_E1 + 3 * v + c) * LANES + lane] = E1[i, v, c]
                inputs[(_E2 + 3 * v + c) * LANES + lane] = E2[i, v, c]
        inputs[_L * LANES + lane] = length[i]
        for r in range(3):
            for c in range(3):
                inputs[(_R + 3 * r + c) * LANES + lane] = R[r, c, n]
            inputs[(_T + r) * LANES + lane] = t[r, n]


@njit(**INLINE)
def _leg(inputs, out, v, lane):
    """The arm R p and the leg vector d = R p + t - B (mm) of leg v in lane ``lane``,
    into ``out``; returns d and the arm."""
    x = inputs[(_P + 3 * v) * LANES + lane]
    y = inputs[(_P + 3 * v + 1) * LANES + lane]
    z = inputs[(_P + 3 * v + 2) * LANES + lane]
    p0 = _turned(inputs, v, 0, lane, x, y, z)
    p1 = _turned(inputs, v, 1, lane, x, y, z)
    p2 = _turned(inputs, v, 2, lane, x, y, z)
    return _shifted(inputs, out, v, 0, lane, p0), _shifted(inputs, out, v, 1, lane, p1), \
        _shifted(inputs, out, v, 2, lane, p2), p0, p1, p2  # fmt: skip


@njit(**INLINE)
def _turned(inputs, v, r, lane, x, y, z) -> float:
    """Component r of R p, p = (x, y, z), in lane ``lane``."""
    return (
        x * inputs[(_R + 3 * r) * LANES + lane]
        + y * inputs[(_R + 3 * r + 1) * LANES + lane]
        + z * inputs[(_R + 3 * r + 2) * LANES + lane]
    )


@njit(**INLINE)
def _shifted(inputs, out, v, r, lane, arm) -> float:
    """Component r of d = R p + t - B from that of the arm R p, both stored into ``out``."""
    leg = arm + inputs[(_T + r) * LANES + lane] - inputs[(_B + 3 * v + r) * LANES + lane]
    out[(_ARM + 3 * v + r) * LANES + lane] = arm
    out[(_D + 3 * v + r) * LANES + lane] = leg
    return leg


@njit(**INLINE)
def _row(out, v, lane, x, y, z, p0, p1, p2, scale, moment) -> None:
    """Row v of H in lane ``lane``: the direction (x, y, z) times ``scale`` and its moment
    arm x (x, y, z) times ``moment``."""
    row = 6 * v * LANES + lane
    out[row] = x * scale
    out[row + LANES] = y * scale
    out[row + 2 * LANES] = z * scale
    out[row + 3 * LANES] = (p1 * z - p2 * y) * moment
    out[row + 4 * LANES] = (p2 * x - p0 * z) * moment
    out[row + 5 * LANES] = (p0 * y - p1 * x) * moment


@njit(**JIT)
def _jacobians(geometry, poses, di, pi, first, inputs, out) -> None:
    """H (36 entries), the arms R p and leg vectors d (18) (mm) and the motor legs'
    projections (a, b) = (d . e2, d . e1) (6) of the LANES pairs from ``first``, into
    ``out`` (:data:`_ARM`).  One loop over the lanes per leg: LLVM vectorises it."""
    _stage(geometry, poses, di, pi, first, inputs)
    for v in range(3):
        for lane in range(LANES):
            x, y, z, p0, p1, p2 = _leg(inputs, out, v, lane)
            e10 = inputs[(_E1 + 3 * v) * LANES + lane]
            e11 = inputs[(_E1 + 3 * v + 1) * LANES + lane]
            e12 = inputs[(_E1 + 3 * v + 2) * LANES + lane]
            e20 = inputs[(_E2 + 3 * v) * LANES + lane]
            e21 = inputs[(_E2 + 3 * v + 1) * LANES + lane]
            e22 = inputs[(_E2 + 3 * v + 2) * LANES + lane]
            a = x * e20 + y * e21 + z * e22
            b = x * e10 + y * e11 + z * e12
            out[(_AB + 2 * v) * LANES + lane] = a
            out[(_AB + 2 * v + 1) * LANES + lane] = b
            w = 1.0 / (a * a + b * b)
            x, y, z = b * e20 - a * e10, b * e21 - a * e11, b * e22 - a * e12
            _row(out, v, lane, x, y, z, p0, p1, p2, inputs[_L * LANES + lane] * w, w)
    for v in range(3, 6):
        for lane in range(LANES):
            x, y, z, p0, p1, p2 = _leg(inputs, out, v, lane)
            scale = 1.0 / math.sqrt(x * x + y * y + z * z)
            _row(out, v, lane, x, y, z, p0, p1, p2, scale, scale / inputs[_L * LANES + lane])


@njit(**INLINE)
def _lane(H, lane, h) -> None:
    """The H of one lane, into h (36,)."""
    for e in range(36):
        h[e] = H[e * LANES + lane]


@njit(**INLINE)
def _prove(Q, required, F, inv) -> bool:
    """k >= required proved for Q: first with b = trace Q, then with the tighter bound."""
    m = required * required * _CERTIFY
    return cholesky(Q, m * trace(Q), F, inv) or cholesky(Q, m * largest_bound(Q), F, inv)


@njit(**INLINE)
def _peak(x, start) -> float:
    """max |x[start:start + 3]|, NaN if one is NaN."""
    top = 0.0
    for k in range(start, start + 3):
        a = abs(x[k])
        if a != a:
            return a
        top = max(top, a)
    return top


@njit(**JIT)
def _measures(
    geometry, poses, motion, di, pi, required, flags, soft, proxy, proved, peaks, errors, compliance
):
    estimate, efforts, rates, position, orientation, stiffness = flags
    sigma_m, sigma_p = motion[6][2], motion[6][3]
    length = geometry[4]
    Q, F, G, inv, h, legs, H, arm, d, ab, inputs = _scratch()
    Y, X = np.empty(6 * LANES), np.empty(6 * LANES)
    ginv, y, tau, speed, accel = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    perm, J = np.empty(6, dtype=np.int64), np.empty((3, 6))
    size = di.size
    for first in range(0, size, LANES):
        count = min(LANES, size - first)
        _jacobians(geometry, poses, di, pi, first, inputs, legs)
        for lane in range(count):
            k = first + lane
            if estimate or required[k] >= 0.0:
                _lane(H, lane, h)
                gram(h, Q)
                cholesky(Q, 0.0, F, inv)
                top = inv[0]
                for c in range(1, 6):
                    if inv[c] > top or inv[c] != inv[c]:
                        top = inv[c]
                proxy[k] = 1.0 / (top * top * trace(Q))
                if required[k] >= 0.0:
                    proved[k] = _prove(Q, required[k], G, ginv)
        if efforts:
            _wrenches(motion, di, pi, first, length, Y)
            solve(H, Y, X)
            for lane in range(count):
                k = first + lane
                i, n = di[k], pi[k]
                for r in range(3):
                    tau[r] = X[r * LANES + lane] * length[i]
                    tau[3 + r] = X[(3 + r) * LANES + lane] * (1.0 / _S)
                if rates:
                    _rates(motion, i, n, geometry, arm, d, ab, lane, speed, accel)
                    _inertia(motion, H, lane, accel, tau)
                    peaks[2, k], peaks[3, k] = _peak(speed, 0), _peak(speed, 3)
                peaks[0, k], peaks[1, k] = _peak(tau, 0), _peak(tau, 3)
        if not (position or orientation or stiffness):
            continue
        for lane in range(count):
            k = first + lane
            L = length[di[k]]
            _lane(H, lane, h)
            lu_transposed(h, F, perm)
            if position:
                errors[0, k] = _root(_variance(sigma_m, sigma_p, L, F, perm, 0, y, J))
            if orientation:
                errors[1, k] = _root(_variance(sigma_m, sigma_p, L, F, perm, 3, y, J))
            if stiffness:
                compliance[k] = _variance(soft[0], soft[1], L, F, perm, 0, y, J)


@njit(**INLINE)
def _wrenches(motion, di, pi, first, length, Y) -> None:
    """The right-hand sides (s f, m / L) (6) of the efforts of the platform wrench alone
    (:func:`.lanes.solve` gives H^-T of them) of the LANES pairs from ``first``."""
    force, moment0, moment_r2 = motion[0], motion[1], motion[2]
    last = di.size - 1
    for lane in range(LANES):
        k = min(first + lane, last)
        n, L = pi[k], length[di[k]]
        r2 = (L * _S) ** 2
        for c in range(3):
            Y[c * LANES + lane] = force[c, n]
            Y[(3 + c) * LANES + lane] = (moment_r2[c, n] * r2 + moment0[c, n]) / L


@njit(**INLINE)
def _inertia(motion, H, lane, accel, tau) -> None:
    """The motors' rotor inertia and the piston rods' weight and inertia added to tau."""
    gravity, load = motion[5], motion[6]
    for r in range(3):
        tau[r] += load[0] * accel[r]
        row = 6 * (3 + r) * LANES + lane  # the piston leg's unit vector
        g = H[row] * gravity[0] + H[row + LANES] * gravity[1] + H[row + 2 * LANES] * gravity[2]
        tau[3 + r] += load[1] * (accel[3 + r] - g)


@njit(**INLINE)
def _rates(motion, i, n, geometry, arm, d, ab, lane, speed, accel) -> None:
    """Actuator rates and accelerations (6,) by differentiating the IK twice (SI)."""
    tw, tr = motion[3], motion[4]
    E1, E2 = geometry[2], geometry[3]
    w0, w1, w2 = tw[n, 3], tw[n, 4], tw[n, 5]
    al0, al1, al2 = tr[n, 3], tr[n, 4], tr[n, 5]
    for v in range(6):
        at = 3 * v * LANES + lane
        p0, p1, p2 = _S * arm[at], _S * arm[at + LANES], _S * arm[at + 2 * LANES]
        wa0, wa1, wa2 = w1 * p2 - w2 * p1, w2 * p0 - w0 * p2, w0 * p1 - w1 * p0
        u0, u1, u2 = tw[n, 0] + wa0, tw[n, 1] + wa1, tw[n, 2] + wa2  # d-dot
        q0 = tr[n, 0] + (al1 * p2 - al2 * p1) + (w1 * wa2 - w2 * wa1)  # d-ddot
        q1 = tr[n, 1] + (al2 * p0 - al0 * p2) + (w2 * wa0 - w0 * wa2)
        q2 = tr[n, 2] + (al0 * p1 - al1 * p0) + (w0 * wa1 - w1 * wa0)
        if v < 3:
            a, b = _S * ab[2 * v * LANES + lane], _S * ab[(2 * v + 1) * LANES + lane]
            e1, e2 = E1[i, v], E2[i, v]
            da, db = u0 * e2[0] + u1 * e2[1] + u2 * e2[2], u0 * e1[0] + u1 * e1[1] + u2 * e1[2]
            dda = q0 * e2[0] + q1 * e2[1] + q2 * e2[2]
            ddb = q0 * e1[0] + q1 * e1[1] + q2 * e1[2]
            rho2 = a * a + b * b
            speed[v] = (b * da - a * db) / rho2
            accel[v] = (b * dda - a * ddb) / rho2 - 2.0 * speed[v] * (a * da + b * db) / rho2
        else:
            x0, x1, x2 = _S * d[at], _S * d[at + LANES], _S * d[at + 2 * LANES]
            size = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
            speed[v] = (x0 * u0 + x1 * u1 + x2 * u2) / size
            accel[v] = (
                (u0 * u0 + u1 * u1 + u2 * u2) + (x0 * q0 + x1 * q1 + x2 * q2) - speed[v] ** 2
            ) / size


@njit(**INLINE)
def _variance(sigma_m, sigma_p, L, A, perm, first, y, J) -> float:
    """Largest eigenvalue of the position (``first`` 0, mm^2) or orientation (``first`` 3,
    rad^2) error covariance for actuator errors of 1 sigma ``sigma_m`` (motors, rad) and
    ``sigma_p`` (pistons, mm), for the LU factor (A, perm) of H^T."""
    for c in range(3):
        # Row c of H^-1 = H^-T e_c; the orientation rows of J are those of H^-1 divided
        # by L.
        for r in range(6):
            y[r] = 1.0 if r == first + c else 0.0
        lu_solve(A, perm, y, J[c])
        for r in range(6):
            J[c, r] *= L * sigma_m if r < 3 else sigma_p
            if first:
                J[c, r] /= L
    return largest_eigenvalue3(
        _row_dot(J, 0, 0), _row_dot(J, 1, 1), _row_dot(J, 2, 2),
        _row_dot(J, 0, 1), _row_dot(J, 0, 2), _row_dot(J, 1, 2),
    )  # fmt: skip


@njit(**INLINE)
def _root(lam) -> float:
    """The semi-axis of a largest variance: 0 for a rounding below 0, NaN kept."""
    return math.sqrt(lam) if lam > 0 else (0.0 if lam <= 0 else lam)


@njit(**INLINE)
def _row_dot(J, a, b) -> float:
    s = J[a, 0] * J[b, 0]
    for r in range(1, 6):
        s += J[a, r] * J[b, r]
    return s


@njit(**JIT)
def _grams(geometry, poses, di, pi, out) -> None:
    Q, F, G, inv, h, legs, H, arm, d, ab, inputs = _scratch()
    for first in range(0, di.size, LANES):
        _jacobians(geometry, poses, di, pi, first, inputs, legs)
        for lane in range(min(LANES, di.size - first)):
            k = first + lane
            _lane(H, lane, h)
            gram(h, out[36 * k : 36 * k + 36])


@njit(**JIT)
def _near(geometry, poses, di, pi, rho, spread, required, out) -> None:
    P, length = geometry[0], geometry[4]
    Q, F, G, inv, h, legs, H, arm, d, ab, inputs = _scratch()
    for first in range(0, di.size, LANES):
        _jacobians(geometry, poses, di, pi, first, inputs, legs)
        for lane in range(min(LANES, di.size - first)):
            k = first + lane
            _lane(H, lane, h)
            out[k] = _near_one(P, length, di[k], rho[:, k], spread[k], required, h, Q, F,
                               inv, d, ab, lane)  # fmt: skip


@njit(**INLINE)
def _near_one(P, length, i, rho, spread, required, h, Q, F, inv, d, ab, lane) -> bool:
    """:meth:`Pairs.proved_near` of one pair (lane ``lane`` of d and ab, H in h)."""
    L = length[i]
    gram(h, Q)
    fits, motor, piston = True, 0.0, 0.0
    for v in range(6):
        norm_p = math.sqrt(P[i, v, 0] ** 2 + P[i, v, 1] ** 2 + P[i, v, 2] ** 2)
        moved = spread * norm_p  # |R p - R_c p|
        r = rho[v]
        if v < 3:
            a, b = ab[2 * v * LANES + lane], ab[(2 * v + 1) * LANES + lane]
            rho_m = math.sqrt(a**2 + b**2)
            gap = rho_m - r
            turn = 3.0 * r / (rho_m * gap)
            motor += (L * turn) ** 2 + (moved / gap + norm_p * turn) ** 2
            fits = fits and gap > 0
        else:
            at = 3 * v * LANES + lane
            x, y, z = d[at], d[at + LANES], d[at + 2 * LANES]
            size = math.sqrt(x**2 + y**2 + z**2)
            unit = 2.0 * r / size
            piston += unit**2 + ((moved + norm_p * unit) / L) ** 2
            fits = fits and size > r
    delta = math.sqrt(motor + piston)
    t = (required * _CERTIFY) * (math.sqrt(largest_bound(Q)) + delta) + delta
    return fits and cholesky(Q, t * t, F, inv)
