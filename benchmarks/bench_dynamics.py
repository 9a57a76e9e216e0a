"""Inverse-dynamics throughput over a 10,000-sample trajectory; target >= 50,000 samples/s
for Newton-Euler.

Run by hand: ``python benchmarks/bench_dynamics.py``.  Both formulations are timed on the
thesis model (platform, payload, input links) and with leg bodies added; the baseline, a
per-sample Python loop over the same Newton-Euler function, is measured in the same run.
"""

from __future__ import annotations

import numpy as np
from common import best_of

from hybridpm import Design
from hybridpm.dynamics import inverse_dynamics, newton_euler
from hybridpm.dynamics.massprops import LegBody, MassProperties
from hybridpm.kinematics.trajectory import circle

DESIGN = Design(1000.0, 1500.0, 2000.0)
SAMPLES = 10_000
LOOP_SAMPLES = 300
TARGET = 50_000


def main() -> None:
    centre = DESIGN.reset_pose + np.array([0.0, 0.0, 0.0, 0.1, -0.05, 0.3])
    traj = circle(centre, 300.0, 2.0, SAMPLES)
    thesis = MassProperties.uniform(
        150.0, 1.5, payload=50.0, payload_com=[0.1, 0.0, 0.2], motor_inertia=0.8, rod_mass=4.0
    )
    legs = MassProperties.uniform(
        150.0,
        1.5,
        payload=50.0,
        payload_com=[0.1, 0.0, 0.2],
        motor_inertia=0.8,
        cylinder=LegBody.tube(12.0, 1.2, 0.06, 0.6),
        rod=LegBody.tube(6.0, 1.2, 0.04, 0.6),
    )
    poses, twists, rates = traj.poses, traj.twists, traj.twist_rates

    def loop():
        for i in range(LOOP_SAMPLES):
            newton_euler(DESIGN, thesis, poses[i], twists[i], rates[i])

    baseline = LOOP_SAMPLES / best_of(loop, repeat=3)
    print(f"trajectory: circle, {SAMPLES} samples")
    print(f"baseline, per-sample Python loop (Newton-Euler): {baseline:,.0f} samples/s")
    for label, mp in (("thesis model", thesis), ("with leg bodies", legs)):
        for method in ("newton-euler", "lagrange"):
            seconds = best_of(
                lambda mp=mp, method=method: inverse_dynamics(DESIGN, mp, traj, method=method)
            )
            rate = SAMPLES / seconds
            # The target is Newton-Euler's, the default formulation; Lagrange-Euler
            # is its independent cross-check.
            if method == "newton-euler":
                verdict = ("meets" if rate >= TARGET else "MISSES") + f" {TARGET:,}"
            else:
                verdict = "cross-check, no target"
            print(
                f"{label:<16} {method:<13} {rate:>12,.0f} samples/s  "
                f"({seconds * 1e3:6.1f} ms, x{rate / baseline:,.0f} the loop; {verdict})"
            )


if __name__ == "__main__":
    main()
