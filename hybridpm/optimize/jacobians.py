"""The Jacobian measures of (design, pose) pairs: conditioning, efforts, actuator speeds and
accuracy, computed pair by pair in compiled loops (:mod:`.algebra`).

Per pair the whole pipeline stays in a few 6 x 6 scratch matrices: written with numpy over
arrays of pairs, every step wrote and read temporaries far larger than the cache, and two
processes shared the memory bandwidth instead of the arithmetic.

- The leg vectors d = R p + t - B and the homogeneous inverse Jacobian H = S_r J_x S_c
  (:func:`hybridpm.kinematics.jacobian.homogeneous_jacobian`) from them, and Q = H H^T,
  whose eigenvalues are the squared singular values of H (all in actuator order).
- Conditioning: the inverse condition number k = sqrt(lambda_min / lambda_max) of Q.  A
  required minimum m is proved pair by pair without an eigenproblem: a Cholesky
  factorisation of Q - m^2 b I that succeeds proves k >= m for any b >= lambda_max (first
  b = trace Q, then the tighter Gershgorin and Frobenius bound where that fails); only the
  pairs it cannot prove are computed exactly (LAPACK, :func:`grams`).
- Efforts: tau = J^T w (virtual work) with the platform wrench w of Newton-Euler; J^T w =
  diag(L, L, L, 1/s, 1/s, 1/s) H^-T (s f, m / L), solved by an LU factorisation of H^T
  with partial pivoting (not by the normal equations: Q^-1 H = H^-T for a square H, and
  the condition number of Q is that of H squared).
- Accuracy: rows of the forward Jacobian J = S_c H^-1 diag(L, L, L, 1, 1, 1), row c of
  H^-1 being H^-T e_c, and the largest eigenvalue of the 3 x 3 error covariance in closed
  form.
- Stiffness: the unloaded K = A^T diag(k) A (A = J^-1 in SI) has the compliance K^-1 =
  J diag(1/k) J^T, whose translational block is the inverse of the translational stiffness
  (the Schur complement of :mod:`hybridpm.analysis.compliance`): the weakest stiffness is
  1 / its largest eigenvalue, the accuracy covariance with sigma^2 = 1/k.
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


@njit(**INLINE)
def _scratch():
    """H, Q, F, G (36,), inv (6,), arm and d (18,), ab (6,) of one pair (flat)."""
    return (
        np.empty(36), np.empty(36), np.empty(36), np.empty(36), np.empty(6),
        np.empty(18), np.empty(18), np.empty(6),
    )  # fmt: skip


@njit(**INLINE)
def _jacobian(geometry, poses, i, n, H, arm, d, ab) -> None:
    """H (36,), the arms R p and leg vectors d (18,) (mm) and the motor legs' projections
    (a, b) = (d . e2, d . e1) (6,) of design i at pose n (flat, row by row)."""
    P, B, E1, E2, length = geometry
    R, t = poses
    L = length[i]
    for v in range(6):
        for r in range(3):
            s = P[i, v, 0] * R[r, 0, n] + P[i, v, 1] * R[r, 1, n] + P[i, v, 2] * R[r, 2, n]
            arm[3 * v + r] = s
            d[3 * v + r] = s + t[r, n] - B[i, v, r]
    for v in range(6):
        x, y, z = d[3 * v], d[3 * v + 1], d[3 * v + 2]
        if v < 3:
            e1, e2 = E1[i, v], E2[i, v]
            a = x * e2[0] + y * e2[1] + z * e2[2]
            b = x * e1[0] + y * e1[1] + z * e1[2]
            ab[2 * v], ab[2 * v + 1] = a, b
            w = 1.0 / (a * a + b * b)
            x, y, z = b * e2[0] - a * e1[0], b * e2[1] - a * e1[1], b * e2[2] - a * e1[2]
            scale, moment = L * w, w
        else:
            scale = 1.0 / math.sqrt(x * x + y * y + z * z)
            moment = scale / L
        p0, p1, p2 = arm[3 * v], arm[3 * v + 1], arm[3 * v + 2]
        row = 6 * v
        H[row], H[row + 1], H[row + 2] = x * scale, y * scale, z * scale
        H[row + 3] = (p1 * z - p2 * y) * moment
        H[row + 4] = (p2 * x - p0 * z) * moment
        H[row + 5] = (p0 * y - p1 * x) * moment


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
    H, Q, F, G, inv, arm, d, ab = _scratch()
    ginv, y, tau, speed, accel = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    perm, J = np.empty(6, dtype=np.int64), np.empty((3, 6))
    for k in range(di.size):
        i, n = di[k], pi[k]
        _jacobian(geometry, poses, i, n, H, arm, d, ab)
        if estimate or required[k] >= 0.0:
            gram(H, Q)
            cholesky(Q, 0.0, F, inv)
            top = inv[0]
            for c in range(1, 6):
                if inv[c] > top or inv[c] != inv[c]:
                    top = inv[c]
            proxy[k] = 1.0 / (top * top * trace(Q))
            if required[k] >= 0.0:
                proved[k] = _prove(Q, required[k], G, ginv)
        if not (efforts or position or orientation or stiffness):
            continue
        lu_transposed(H, F, perm)
        if efforts:
            _efforts(motion, n, length[i], F, perm, y, tau)
            if rates:
                _rates(motion, i, n, geometry, arm, d, ab, speed, accel)
                _inertia(motion, H, accel, tau)
                peaks[2, k], peaks[3, k] = _peak(speed, 0), _peak(speed, 3)
            peaks[0, k], peaks[1, k] = _peak(tau, 0), _peak(tau, 3)
        if position:
            errors[0, k] = _root(_variance(sigma_m, sigma_p, length[i], F, perm, 0, y, J))
        if orientation:
            errors[1, k] = _root(_variance(sigma_m, sigma_p, length[i], F, perm, 3, y, J))
        if stiffness:
            compliance[k] = _variance(soft[0], soft[1], length[i], F, perm, 0, y, J)


@njit(**INLINE)
def _efforts(motion, n, L, A, perm, y, tau) -> None:
    """Actuator efforts tau (6,) of the platform wrench alone (SI), for the LU factor
    (A, perm) of H^T."""
    force, moment0, moment_r2 = motion[0], motion[1], motion[2]
    r2 = (L * _S) ** 2
    for c in range(3):
        y[c] = force[c, n]
        y[3 + c] = (moment_r2[c, n] * r2 + moment0[c, n]) / L
    lu_solve(A, perm, y, tau)
    for r in range(3):
        tau[r] *= L
        tau[3 + r] *= 1.0 / _S


@njit(**INLINE)
def _inertia(motion, H, accel, tau) -> None:
    """The motors' rotor inertia and the piston rods' weight and inertia added to tau."""
    gravity, load = motion[5], motion[6]
    for r in range(3):
        tau[r] += load[0] * accel[r]
        row = 6 * (3 + r)  # the piston leg's unit vector
        g = H[row] * gravity[0] + H[row + 1] * gravity[1] + H[row + 2] * gravity[2]
        tau[3 + r] += load[1] * (accel[3 + r] - g)


@njit(**INLINE)
def _rates(motion, i, n, geometry, arm, d, ab, speed, accel) -> None:
    """Actuator rates and accelerations (6,) by differentiating the IK twice (SI)."""
    tw, tr = motion[3], motion[4]
    E1, E2 = geometry[2], geometry[3]
    w0, w1, w2 = tw[n, 3], tw[n, 4], tw[n, 5]
    al0, al1, al2 = tr[n, 3], tr[n, 4], tr[n, 5]
    for v in range(6):
        p0, p1, p2 = _S * arm[3 * v], _S * arm[3 * v + 1], _S * arm[3 * v + 2]
        wa0, wa1, wa2 = w1 * p2 - w2 * p1, w2 * p0 - w0 * p2, w0 * p1 - w1 * p0
        u0, u1, u2 = tw[n, 0] + wa0, tw[n, 1] + wa1, tw[n, 2] + wa2  # d-dot
        q0 = tr[n, 0] + (al1 * p2 - al2 * p1) + (w1 * wa2 - w2 * wa1)  # d-ddot
        q1 = tr[n, 1] + (al2 * p0 - al0 * p2) + (w2 * wa0 - w0 * wa2)
        q2 = tr[n, 2] + (al0 * p1 - al1 * p0) + (w0 * wa1 - w1 * wa0)
        if v < 3:
            a, b = _S * ab[2 * v], _S * ab[2 * v + 1]
            e1, e2 = E1[i, v], E2[i, v]
            da, db = u0 * e2[0] + u1 * e2[1] + u2 * e2[2], u0 * e1[0] + u1 * e1[1] + u2 * e1[2]
            dda = q0 * e2[0] + q1 * e2[1] + q2 * e2[2]
            ddb = q0 * e1[0] + q1 * e1[1] + q2 * e1[2]
            rho2 = a * a + b * b
            speed[v] = (b * da - a * db) / rho2
            accel[v] = (b * dda - a * ddb) / rho2 - 2.0 * speed[v] * (a * da + b * db) / rho2
        else:
            x0, x1, x2 = _S * d[3 * v], _S * d[3 * v + 1], _S * d[3 * v + 2]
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
    H, Q, F, G, inv, arm, d, ab = _scratch()
    for k in range(di.size):
        _jacobian(geometry, poses, di[k], pi[k], H, arm, d, ab)
        gram(H, out[36 * k : 36 * k + 36])


@njit(**JIT)
def _near(geometry, poses, di, pi, rho, spread, required, out) -> None:
    P, length = geometry[0], geometry[4]
    H, Q, F, G, inv, arm, d, ab = _scratch()
    for k in range(di.size):
        i = di[k]
        L = length[i]
        _jacobian(geometry, poses, i, pi[k], H, arm, d, ab)
        gram(H, Q)
        fits, motor, piston = True, 0.0, 0.0
        for v in range(6):
            norm_p = math.sqrt(P[i, v, 0] ** 2 + P[i, v, 1] ** 2 + P[i, v, 2] ** 2)
            moved = spread[k] * norm_p  # |R p - R_c p|
            r = rho[v, k]
            if v < 3:
                rho_m = math.sqrt(ab[2 * v] ** 2 + ab[2 * v + 1] ** 2)
                gap = rho_m - r
                turn = 3.0 * r / (rho_m * gap)
                motor += (L * turn) ** 2 + (moved / gap + norm_p * turn) ** 2
                fits = fits and gap > 0
            else:
                size = math.sqrt(d[3 * v] ** 2 + d[3 * v + 1] ** 2 + d[3 * v + 2] ** 2)
                unit = 2.0 * r / size
                piston += unit**2 + ((moved + norm_p * unit) / L) ** 2
                fits = fits and size > r
        delta = math.sqrt(motor + piston)
        t = (required * _CERTIFY) * (math.sqrt(largest_bound(Q)) + delta) + delta
        out[k] = fits and cholesky(Q, t * t, F, inv)
