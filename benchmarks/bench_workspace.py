"""Workspace speed: a constant-orientation workspace on 1,000,000 grid points, and the
throughput of the limit checks against the detailed path measured in the same run.

Run by hand: ``python benchmarks/bench_workspace.py``.  Target: the workspace at
resolution 100 (100^3 grid points, refinement and error estimate included) in <= 1 s.
The baseline is the detailed path (:func:`hybridpm.limits.check_limits`: the core
``reachability`` with its named limits, plus the leg clearances), on the same poses.
"""

from __future__ import annotations

import os

import numpy as np
from common import best_of

from hybridpm import Design, reachability
from hybridpm.analysis.limits import check_limits
from hybridpm.analysis.reachable import reachable_grid, reachable_mask, reachable_positions
from hybridpm.analysis.workspace import constant_orientation_workspace

DEFAULT = Design(1000.0, 1500.0, 2000.0)
IMIDAS = Design(1500.0, 2000.0, 4000.0)


def main() -> None:
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} (other work slows this)")
    for name, design, rpy in (
        ("default 1000/1500/2000, orientation 0", DEFAULT, (0.0, 0.0, 0.0)),
        ("iMIDAS 1500/2000/4000, roll 10 yaw 30 deg", IMIDAS, np.radians([10.0, 0.0, 30.0])),
    ):
        ws = constant_orientation_workspace(design, rpy, 100)
        t = best_of(lambda d=design, o=rpy: constant_orientation_workspace(d, o, 100))
        verdict = "met" if t <= 1.0 else "NOT met"
        print(
            f"workspace {name}, 100^3 = 1,000,000 grid points: {t:.3f} s "
            f"(target <= 1 s {verdict}); volume {ws.volume:.4g} +- {ws.volume_error:.1g}"
        )

    rng = np.random.default_rng(0)
    n = 1_000_000
    s = DEFAULT.stroke
    poses = np.zeros((n, 6))
    poses[:, :3] = rng.uniform([-1.3 * s, -1.3 * s, 0.25 * s], [1.3 * s, 1.3 * s, 1.5 * s], (n, 3))
    poses[:, 3:] = rng.uniform(-0.4, 0.4, (n, 3))
    rpy = np.radians([10.0, 0.0, 30.0])
    fixed = np.concatenate([poses[:, :3], np.broadcast_to(rpy, (n, 3))], axis=1)
    m = 200_000  # the detailed path keeps every value for its messages: a smaller batch
    t_pos = best_of(lambda: reachable_positions(DEFAULT, rpy, poses[:, :3]))
    axes = [np.linspace(-1.3 * s, 1.3 * s, 100)] * 2 + [np.linspace(0.25 * s, 1.5 * s, 100)]
    t_grid = best_of(lambda: reachable_grid(DEFAULT, rpy, axes))
    t_mask = best_of(lambda: reachable_mask(DEFAULT, poses))
    t_detail = best_of(lambda: check_limits(DEFAULT, poses[:m]), repeat=2) * n / m
    t_core = best_of(lambda: reachability(DEFAULT, poses[:m]), repeat=2) * n / m
    assert np.array_equal(reachable_mask(DEFAULT, poses[:m]), check_limits(DEFAULT, poses[:m]).ok)
    assert np.array_equal(
        reachable_positions(DEFAULT, rpy, poses[:m, :3]), check_limits(DEFAULT, fixed[:m]).ok
    )
    rate = lambda t: n / t / 1e6  # noqa: E731
    print(
        f"lean check, one orientation:  {rate(t_pos):6.2f} million poses/s ({t_detail / t_pos:.1f}x the detailed path)"
    )
    print(
        f"lean check, 100^3 grid:       {rate(t_grid):6.2f} million poses/s ({t_detail / t_grid:.1f}x the detailed path)"
    )
    print(
        f"lean check, any poses:        {rate(t_mask):6.2f} million poses/s ({t_detail / t_mask:.1f}x the detailed path)"
    )
    print(f"detailed path (check_limits): {rate(t_detail):6.2f} million poses/s (baseline)")
    print(f"  of which core reachability: {rate(t_core):6.2f} million poses/s (no interference)")


if __name__ == "__main__":
    main()
