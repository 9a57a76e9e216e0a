"""The Jacobian measures of one chunk of (design, pose) pairs: conditioning, efforts,
actuator speeds and accuracy, written out entry by entry (:mod:`.algebra`).

- The homogeneous inverse Jacobian H = S_r J_x S_c (:func:`hybridpm.kinematics.jacobian.
  homogeneous_jacobian`) of every pair from its leg vectors, and Q = H H^T, whose
  eigenvalues are the squared singular values of H.
- Conditioning: the inverse condition number k = sqrt(lambda_min / lambda_max) of Q.  A
  required minimum m is proved pose by pose without an eigenproblem: a Cholesky
  factorisation of Q - m^2 b I that succeeds proves k >= m for any b >= lambda_max (first
  b = trace Q, then the tighter Gershgorin and Frobenius bound where that fails); only the
  poses it cannot prove are computed exactly (LAPACK), at the end.
- Efforts: tau = J^T w (virtual work) with the platform wrench w of Newton-Euler; J^T w =
  diag(L, L, L, 1/s, 1/s, 1/s) Q^-1 H (s f, m / L), solved by the Cholesky factor of Q.
- Accuracy: rows of the forward Jacobian J = S_c H^-1 diag(L, L, L, 1, 1, 1), with
  H^-1 = H^T Q^-1, and the largest eigenvalue of the 3 x 3 error covariance in closed form.
- Stiffness: the unloaded K = A^T diag(k) A (A = J^-1 in SI) has the compliance K^-1 =
  J diag(1/k) J^T, whose translational block is the inverse of the translational stiffness
  (the Schur complement of :mod:`hybridpm.analysis.compliance`): the weakest stiffness is
  1 / its largest eigenvalue, the accuracy covariance with sigma^2 = 1/k.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..analysis.reachable import column_dot
from ..model.units import length_scale
from .algebra import cho_solve, cholesky, gram, largest_bound, largest_eigenvalue3, trace

_S = length_scale("mm")  # metres per mm
#: Relative margin of the conditioning certificates (float64 rounding is about 1e-16).
_CERTIFY = 1.0 + 1e-9


def _cross(u: tuple, v: tuple) -> tuple:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


class Chunk:
    """H, Q and the Cholesky factor of Q for pairs (A designs, n poses), M = A n.

    ``arm`` and ``d`` are the rotated anchors R p and the leg vectors as three (6, A, n)
    arrays in actuator order, ``len2`` (3, A, n) the squared piston leg lengths, ``e1``, ``e2``
    the motor legs' frame columns (3, A, 1) (None for a zero component) and ``L`` (A, 1)
    the characteristic lengths.  ``H``, ``Q`` and the factor's L are (6, 6, M) arrays
    (:mod:`.algebra`).
    """

    def __init__(self, arm: tuple, d: tuple, len2: np.ndarray, e1: tuple, e2: tuple, L):
        self.shape = shape = d[0].shape[1:]
        H = np.empty((6, 6) + shape)
        dm, arm_m = tuple(x[:3] for x in d), tuple(x[:3] for x in arm)
        a, b = column_dot(dm, e2), column_dot(dm, e1)
        w = 1.0 / (a * a + b * b)
        nu = tuple(_combined(b, e2[k], a, e1[k]) for k in range(3))
        Lw = L * w
        for k in range(3):
            np.multiply(nu[k], Lw, out=H[:3, k])
        for k, m in enumerate(_cross(arm_m, nu)):
            np.multiply(m, w, out=H[:3, 3 + k])
        dp, arm_p = tuple(x[3:] for x in d), tuple(x[3:] for x in arm)
        inv_len = 1.0 / np.sqrt(len2)
        for k in range(3):
            np.multiply(dp[k], inv_len, out=H[3:, k])
        inv_len /= L
        for k, m in enumerate(_cross(arm_p, dp)):
            np.multiply(m, inv_len, out=H[3:, 3 + k])
        self.H = H.reshape(6, 6, -1)
        self.Q = gram(self.H)
        self.L = np.broadcast_to(L, shape).reshape(-1)
        # Kept for the actuator rates: leg vectors, arms, motor projections and frames.
        self.d, self.arm, self.ab, self.frame = d, arm, (a, b), (e1, e2)

    @cached_property
    def factor(self):
        """The Cholesky factor of Q (:func:`~hybridpm.optimize.algebra.cholesky`)."""
        return cholesky(self.Q)

    def proxy(self, idx: np.ndarray) -> np.ndarray:
        """An estimate of k^2 at pairs ``idx`` (the smallest Cholesky pivot over the
        trace): it orders poses for the exact computations, it proves nothing."""
        inv = self.factor[1][:, idx]
        return 1.0 / (np.max(inv, axis=0) ** 2 * trace(self.Q[..., idx]))

    def efforts(self, prepared, sl: slice, want_rates: bool):
        """Actuator efforts (6, M) and, if wanted, speeds (6, M) of the chunk (SI)."""
        task = prepared.task
        L = self.L.reshape(self.shape)
        r2 = (L * _S) ** 2
        y = np.empty((6,) + self.shape)
        y[:3] = prepared.force[:, None, sl]
        np.multiply(prepared.moment_r2[:, None, sl], r2, out=y[3:])
        y[3:] += prepared.moment0[:, None, sl]
        y[3:] /= L
        y = y.reshape(6, -1)
        x = np.empty_like(y)
        for k in range(6):
            np.einsum("cm,cm->m", self.H[k], y, out=x[k])
        tau = cho_solve(self.factor, x)
        tau[:3] *= self.L
        tau[3:] *= 1.0 / _S
        load = task.load
        rates = None
        if load.motor_inertia > 0 or load.rod_mass > 0 or want_rates:
            rates, accels = self._actuator_rates(prepared, sl)
            tau[:3] += load.motor_inertia * accels[:3]
            g = np.asarray(load.gravity)
            unit = self.H[3:, :3]  # the piston legs' unit vectors
            tau[3:] += load.rod_mass * (accels[3:] - np.einsum("jkm,k->jm", unit, g))
        return tau, rates

    def _actuator_rates(self, prepared, sl: slice):
        """Actuator rates and accelerations (6, M) by differentiating the IK twice (SI)."""
        tw, tr = prepared.twists[sl], prepared.twist_rates[sl]
        v, w = (tuple(x[None, None, :, k] for k in range(3)) for x in (tw[:, :3], tw[:, 3:]))
        acc, alpha = (tuple(x[None, None, :, k] for k in range(3)) for x in (tr[:, :3], tr[:, 3:]))
        arm = tuple(_S * a for a in self.arm)
        d = tuple(_S * x for x in self.d)
        w_arm = _cross(w, arm)
        adot = tuple(v[k] + w_arm[k] for k in range(3))
        a_arm, w_w_arm = _cross(alpha, arm), _cross(w, w_arm)
        addot = tuple(acc[k] + a_arm[k] + w_w_arm[k] for k in range(3))
        a, b = (_S * x for x in self.ab)
        e1, e2 = self.frame
        vm, am = tuple(x[:3] for x in adot), tuple(x[:3] for x in addot)
        da, db = column_dot(vm, e2), column_dot(vm, e1)
        dda, ddb = column_dot(am, e2), column_dot(am, e1)
        rho2 = a * a + b * b
        theta_d = (b * da - a * db) / rho2
        theta_dd = (b * dda - a * ddb) / rho2 - 2.0 * theta_d * (a * da + b * db) / rho2
        dp, vp, ap = (tuple(x[3:] for x in vec) for vec in (d, adot, addot))
        length = np.sqrt(_dot3(dp, dp))
        length_d = _dot3(dp, vp) / length
        length_dd = (_dot3(vp, vp) + _dot3(dp, ap) - length_d**2) / length
        flat = [x.reshape(3, -1) for x in (theta_d, length_d, theta_dd, length_dd)]
        return np.concatenate(flat[:2]), np.concatenate(flat[2:])

    def accuracy(self, task, blocks: tuple) -> list:
        """Largest 1-sigma position (mm) and orientation (rad) semi-axes (M,) of the
        ``blocks`` asked for ("position", "orientation")."""
        sigma = np.array([task.motor_sigma] * 3 + [task.piston_sigma] * 3)
        return [np.sqrt(np.clip(self._largest_variance(sigma, b), 0.0, None)) for b in blocks]

    def compliance(self, motor: float, piston: float) -> np.ndarray:
        """Largest translational compliance (m/N) (M,) of the unloaded platform held by
        motors of stiffness ``motor`` (N m/rad) and pistons ``piston`` (N/m): 1 / the
        weakest translational stiffness; inf or NaN at a singular pose."""
        # J's motor columns in m/rad are s times those in mm/rad; its piston columns and
        # position rows are the same in m and in mm.
        sigma = np.array([_S / np.sqrt(motor)] * 3 + [1.0 / np.sqrt(piston)] * 3)
        return self._largest_variance(sigma, "position")

    def _largest_variance(self, sigma: np.ndarray, block: str) -> np.ndarray:
        """Largest eigenvalue (M,) of J_b diag(sigma^2) J_b^T for the position or the
        orientation rows J_b of the forward Jacobian (mm, rad), actuator sigmas (6,)."""
        scale = np.where(np.arange(6)[:, None] < 3, self.L * sigma[:, None], sigma[:, None])
        columns = range(0, 3) if block == "position" else range(3, 6)
        # Row c of H^-1 = (Q^-1 H[:, c])^T; the orientation rows of J are those of H^-1
        # divided by L.
        js = [cho_solve(self.factor, self.H[:, c]) * scale for c in columns]
        if block == "orientation":
            js = [j / self.L for j in js]
        cov = {(i, j): np.einsum("km,km->m", js[i], js[j]) for i in range(3) for j in range(i, 3)}
        return largest_eigenvalue3(cov)


def proved_near(center: Chunk, norm_p, rho, spread, required: float) -> np.ndarray:
    """(M,) True where k >= ``required`` is proved for every pose whose leg vectors lie
    within ``rho`` (6, A, G) of the pairs of ``center`` (A designs at G group centres),
    with ||R - R_c||_2 <= ``spread`` (G,); ``norm_p`` (6, A, 1) the anchors' |p|.

    From the leg balls, every row of H moves by a bounded amount (the unit vectors by
    2 rho / |d|, the motor rows' 1 / rho_m by rho / (rho_m (rho_m - rho)), the arms by
    ||R - R_c|| |p|), so ||H - H_c||_2 <= delta, and Weyl's inequality moves every
    singular value by at most delta: k >= (sigma_min(H_c) - delta) / (sigma_max(H_c) +
    delta).  sigma_max(H_c) is bounded from Q_c, sigma_min(H_c) >= t proved by a Cholesky
    factorisation of Q_c - t^2 I.  (All in actuator order.)
    """
    a, b = center.ab
    rho_m = np.sqrt(a * a + b * b)
    length = np.sqrt(_dot3(center.d, center.d)[3:])
    L = center.L.reshape(center.shape)
    moved = spread * norm_p  # |R p - R_c p|
    r_m, r_p = rho[:3], rho[3:]
    gap = rho_m - r_m
    turn = 3.0 * r_m / (rho_m * gap)
    motor = (L * turn) ** 2 + (moved[:3] / gap + norm_p[:3] * turn) ** 2
    unit = 2.0 * r_p / length
    piston = unit**2 + ((moved[3:] + norm_p[3:] * unit) / L) ** 2
    fits = np.all(gap > 0, axis=0) & np.all(length > r_p, axis=0)
    delta = np.sqrt(np.sum(motor, axis=0) + np.sum(piston, axis=0)).reshape(-1)
    top = np.sqrt(largest_bound(center.Q))
    t = (required * _CERTIFY) * (top + delta) + delta
    return fits.reshape(-1) & cholesky(center.Q, t * t)[2]


def prove_conditioning(Q: np.ndarray, required) -> np.ndarray:
    """(M,) True where k >= ``required`` (a number or (M,)) is proved for Q (6, 6, M):
    first with b = trace Q, then with the tighter bound where that fails."""
    ok = cholesky(Q, (np.square(required) * _CERTIFY) * trace(Q))[2]
    rest = np.flatnonzero(~ok)
    if rest.size:
        sub = Q[..., rest]
        need = required if np.ndim(required) == 0 else required[rest]
        ok[rest] = cholesky(sub, (np.square(need) * _CERTIFY) * largest_bound(sub))[2]
    return ok


def _combined(b, e2, a, e1):
    """b e2 - a e1 for frame columns that may be None (zero)."""
    if e1 is None:
        return 0.0 if e2 is None else b * e2
    out = a * e1
    if e2 is None:
        return np.negative(out, out=out)
    np.subtract(b * e2, out, out=out)
    return out


def _dot3(u: tuple, v: tuple):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
