"""A 100,000-sample tolerance study on a 1,000-pose task; target <= 10 s.

Run by hand: ``python benchmarks/bench_tolerance.py``.  Tolerances: 0.05 mm on every base
and platform coordinate, 0.01 deg on each motor offset, 0.02 mm on each piston offset
(normal, 1 sigma).  The baseline, measured in the same run, is the exact route: batched FK
of every sampled machine driven with the nominal readings, timed on 20 machines and scaled
to the study's size.  The first-order route's error against it is printed too.
"""

from __future__ import annotations

import math

from common import best_of

from hybridpm import Design
from hybridpm.analysis.calibration import candidate_poses
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.analysis.tolerance import (
    exact_pose_errors,
    tolerance_samples,
    tolerance_study,
    tolerance_vector,
)

DESIGN = Design(1000.0, 1500.0, 2000.0)
SAMPLES, POSES, TARGET = 100_000, 1_000, 10.0
EXACT_MACHINES = 20


def main() -> None:
    params = GeometryParameters(DESIGN)
    tol = tolerance_vector(
        params, base=0.05, platform=0.05, motor_offset=math.radians(0.01), piston_offset=0.02
    )
    poses = candidate_poses(DESIGN, POSES, seed=0)
    result = tolerance_study(DESIGN, poses, tol, SAMPLES, validate=EXACT_MACHINES)
    seconds = best_of(lambda: tolerance_study(DESIGN, poses, tol, SAMPLES), repeat=2)
    dev = tolerance_samples(tol, EXACT_MACHINES, seed=1)
    exact = best_of(lambda: exact_pose_errors(DESIGN, poses, dev), repeat=1)
    exact_full = exact * SAMPLES / EXACT_MACHINES
    verdict = "meets" if seconds <= TARGET else "MISSES"
    print(f"{SAMPLES:,} machines x {POSES:,} task poses, {params.size} parameters")
    print(
        f"worst error over the task: 95th percentile {result.position_pct:.4f} mm, "
        f"{math.degrees(result.orientation_pct):.5f} deg; worst {result.position_worst:.4f} mm"
    )
    top = result.sensitivities[0]
    print(
        f"largest contribution: {top['name']} ({100 * top['position_share']:.1f} % of the position variance)"
    )
    print(f"first-order route against exact FK: {result.validation['max_difference']:.2e} relative")
    print(f"study (first order, float32 products): {seconds:6.2f} s  ({verdict} {TARGET:g} s)")
    print(
        f"baseline, exact batched FK per machine: {exact_full:8.0f} s for the study (x{exact_full / seconds:,.0f})"
    )


if __name__ == "__main__":
    main()
