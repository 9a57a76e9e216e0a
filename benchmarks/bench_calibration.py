"""A 42-parameter kinematic calibration from 100 measured poses; target <= 1 s.

Run by hand: ``python benchmarks/bench_calibration.py``.  The measurements are synthetic
(a perturbed machine, tracker noise 0.01 mm and 0.001 deg, readings 0.0005 deg / mm).
Baselines measured in the same run on the same data: the same actuator residuals with
scipy's finite-difference Jacobian, and the cost of one evaluation of the pose-based
residual (measured pose against the batched FK of the readings on the candidate geometry)
against one of the actuator residual (closed-form IK).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from common import best_of
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from analysis.test_calibration import NOISE, measure, radial_truth  # noqa: E402

from hybridpm import Design, forward_kinematics  # noqa: E402
from hybridpm.analysis.calibration import (  # noqa: E402
    actuator_residuals,
    calibrate,
    candidate_poses,
    whitening,
)
from hybridpm.analysis.parameters import GeometryParameters  # noqa: E402
from hybridpm.model.pose import rotation_angle  # noqa: E402

DESIGN = Design(1000.0, 1500.0, 2000.0)
POSES = 100
TARGET = 1.0


def main() -> None:
    truth = radial_truth(1)
    poses = candidate_poses(DESIGN, POSES, seed=1)
    measured, readings = measure(truth, poses, NOISE, np.random.default_rng(1))
    result = calibrate(DESIGN, measured, readings, noise=NOISE)
    seconds = best_of(lambda: calibrate(DESIGN, measured, readings, noise=NOISE))
    params = GeometryParameters(DESIGN)
    free = result.identifiability.identifiable
    start = params.values(DESIGN)
    weights = whitening(DESIGN, measured, NOISE)

    def values_of(u):
        v = start.copy()
        v[free] = u
        return v

    def actuator(u):
        r = actuator_residuals(params, values_of(u), measured, readings)
        return np.matmul(weights, r[..., None]).ravel()

    def pose_based(u):
        fk = forward_kinematics(params.design(values_of(u)), readings, guess=measured)
        pos = (fk.pose[:, :3] - measured[:, :3]) / NOISE.position
        rot = np.atleast_1d(rotation_angle(fk.pose, measured)) / NOISE.orientation
        return np.nan_to_num(np.concatenate([pos.ravel(), rot]), nan=1e6)

    fd = best_of(lambda: least_squares(actuator, start[free], method="lm"), repeat=1)
    u = start[free]
    per_ik = best_of(lambda: actuator(u), repeat=20)
    per_fk = best_of(lambda: pose_based(u), repeat=5)
    print(f"{params.size} parameters ({free.sum()} identifiable), {POSES} poses")
    print(
        f"rms position before {result.rms_before['position']:.3f} mm, after "
        f"{result.rms_after['position']:.4f} mm; orientation after "
        f"{math.degrees(result.rms_after['orientation']):.2e} deg"
    )
    verdict = "meets" if seconds <= TARGET else "MISSES"
    print(
        f"calibrate (analytic Jacobian, two weightings): {seconds * 1e3:7.1f} ms  ({verdict} {TARGET:g} s)"
    )
    print(
        f"baseline, same residuals, finite differences:  {fd * 1e3:7.1f} ms  (x{fd / seconds:.1f})"
    )
    print(
        f"one residual evaluation: actuator-based {per_ik * 1e3:.2f} ms, pose-based (FK) "
        f"{per_fk * 1e3:.2f} ms (x{per_fk / per_ik:.1f})"
    )


if __name__ == "__main__":
    main()
