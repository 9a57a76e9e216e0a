"""The worked example of docs/calibration.md: a synthetic calibration, printed.

Run by hand: ``python benchmarks/make_calibration_example.py``.  A machine built with errors
(``perturbed(DEFAULT, 3)`` of tests/support.py: points moved by about 15 mm, motor axes
tilted by about 0.6 deg, offsets of about 0.6 deg and 15 mm) is measured at 60 poses with
the noise of tests/analysis/test_calibration.py, chosen from 2,000 reachable candidates by
:func:`select_poses` or at random, and calibrated with 42 and with 48 parameters.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from analysis.test_calibration import NOISE, measure  # noqa: E402
from support import DEFAULT, perturbed  # noqa: E402

from hybridpm.analysis.calibration import calibrate, candidate_poses, select_poses  # noqa: E402


def main() -> None:
    truth = perturbed(DEFAULT, 3)
    candidates = candidate_poses(DEFAULT, 2000, seed=3)
    chosen = {
        "selected (D-optimal)": candidates[select_poses(DEFAULT, candidates, 60, axes=True)],
        "random": candidates[np.random.default_rng(3).choice(2000, 60, replace=False)],
    }
    for label, poses in chosen.items():
        measured, readings = measure(truth, poses, NOISE, np.random.default_rng(30))
        for axes in (False, True):
            res = calibrate(DEFAULT, measured, readings, axes=axes, noise=NOISE)
            ident = res.identifiability
            before, after = res.rms_before, res.rms_after
            print(
                f"{label:<21} {res.parameters.size} parameters: rank {ident.rank}, condition "
                f"number {ident.condition_number:.1f}, O1 {ident.observability['O1']:.3g}; rms "
                f"position {before['position']:.2f} -> {after['position']:.4f} mm, orientation "
                f"{math.degrees(before['orientation']):.4f} -> "
                f"{math.degrees(after['orientation']):.5f} deg; variance factor "
                f"{res.variance_factor:.2f}"
            )
            if axes and label.startswith("selected"):
                print("redundant:", ", ".join(ident.redundant))
                expected = res.parameters.values(res.parameters.canonical(truth))
                for name in ("leg1.base.e1", "leg2.base.x", "leg4.platform.z", "motor2.offset",
                             "piston3.offset", "leg5.axis.e2"):
                    j = res.parameters.names.index(name)
                    scale = math.degrees(1.0) if res.parameters.is_angle[j] else 1.0
                    print(
                        f"  {name:<16} nominal {res.nominal[j] * scale:10.4f}  true "
                        f"{expected[j] * scale:10.4f}  estimate {res.estimate[j] * scale:10.4f}"
                        f"  +- {res.std_error[j] * scale:.4f}"
                    )


if __name__ == "__main__":
    main()
