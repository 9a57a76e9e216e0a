"""Core kinematics speed: IK and FK throughput, warm FK latency, and FK vs a scipy loop.

Run by hand: ``python benchmarks/bench_kinematics.py``.  The scipy baseline (one
``scipy.optimize.least_squares`` solve per pose on the same residuals, started from the
same guesses) is measured in the same run.
"""

from __future__ import annotations

import time

import numpy as np
from common import best_of, pose_box
from scipy.optimize import least_squares

from hybridpm import Design, forward_kinematics, inverse_kinematics, reachability
from hybridpm.kinematics.jacobian import LegState, constraint_residuals, motor_normals

DESIGN = Design(1000.0, 1500.0, 2000.0)


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = pose_box(DESIGN)
    poses = rng.uniform(lo, hi, (2 * n, 6))
    return poses[reachability(DESIGN, poses).ok][:n]


def scipy_solve(act: np.ndarray, guess: np.ndarray) -> np.ndarray:
    normals = motor_normals(DESIGN, act[None, :3])
    pistons = act[None, 3:]

    def fun(p):
        return constraint_residuals(DESIGN, LegState(DESIGN, p[None]), normals, pistons)[0]

    return least_squares(fun, guess, xtol=1e-12, ftol=1e-12).x


def main() -> None:
    rng = np.random.default_rng(1)
    poses = random_poses(1_000_000)
    t_ik = best_of(lambda: inverse_kinematics(DESIGN, poses))
    print(f"IK, batch of {len(poses):,}: {len(poses) / t_ik / 1e6:.2f} million poses/s")

    n_fk = 100_000
    fk_poses = poses[:n_fk]
    act = inverse_kinematics(DESIGN, fk_poses)
    guess = fk_poses * (1 + rng.uniform(-0.02, 0.02, fk_poses.shape))
    res = forward_kinematics(DESIGN, act, guess)
    t_fk = best_of(lambda: forward_kinematics(DESIGN, act, guess))
    fk_rate = n_fk / t_fk
    print(
        f"FK, batch of {n_fk:,} started 2% away: {fk_rate:,.0f} solves/s "
        f"({res.converged.mean():.2%} converged, {res.iterations.mean():.2f} iterations)"
    )

    # Warm start: the solution of the previous sample of a smooth path (a slider step of
    # about 1 mm and 0.05 degree), as in the live app; and a start 2% away, for reference.
    steps = fk_poses[:2000] + rng.normal(size=(2000, 6)) * [1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3]
    steps_act = inverse_kinematics(DESIGN, steps)
    for name, acts, starts in (
        ("warm-started (previous path sample)", steps_act, fk_poses),
        ("started 2% away", act, guess),
    ):
        lat = []
        for i in range(2000):
            t0 = time.perf_counter()
            forward_kinematics(DESIGN, acts[i], starts[i])
            lat.append(time.perf_counter() - t0)
        print(
            f"one FK solve, {name}: median {np.median(lat) * 1e6:.0f} us, p95 {np.percentile(lat, 95) * 1e6:.0f} us"
        )

    n_sp = 500
    t0 = time.perf_counter()
    for i in range(n_sp):
        scipy_solve(act[i], guess[i])
    sp_rate = n_sp / (time.perf_counter() - t0)
    print(f"scipy least_squares loop: {sp_rate:,.0f} solves/s")
    print(f"batched FK / scipy loop: {fk_rate / sp_rate:.0f}x")


if __name__ == "__main__":
    main()
