"""Latency of one live forward-kinematics slider step (the core part: ``live_step``).

Run by hand: ``python benchmarks/bench_tracking.py``.  Each step moves one actuator by a
typical slider increment (up to 2 degrees or 20 length units) from a random well-posed
pose; the target for the median is 10 ms.  The same steps are also timed from the
KnownPose of the step before, as the app makes them.  Baselines measured in the same run
on the same targets: a cold ``scipy.optimize.least_squares`` solve of the leg constraints
from the reset pose, and a warm Newton solve (``forward_kinematics`` from the current
pose, without the tracker's assembly-mode, singularity and limit checks).
"""

from __future__ import annotations

import time

import numpy as np
from common import pose_box
from scipy.optimize import least_squares

from hybridpm import Design, conditioning, forward_kinematics, inverse_kinematics, reachability
from hybridpm.kinematics.jacobian import LegState, constraint_residuals, motor_normals
from hybridpm.kinematics.tracking import live_step

DESIGN = Design(1000.0, 1500.0, 2000.0)
STEPS = 300


def slider_steps(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Well-posed poses, their actuators and targets with one actuator moved."""
    rng = np.random.default_rng(seed)
    lo, hi = pose_box(DESIGN)
    cand = rng.uniform(lo, hi, (8 * n, 6))
    good = reachability(DESIGN, cand).ok & (conditioning(DESIGN, cand)[0] > 1e-2)
    poses = cand[good][:n]
    current = inverse_kinematics(DESIGN, poses)
    target = current.copy()
    k = rng.integers(0, 6, n)
    motor = k < 3
    size = rng.uniform(-1.0, 1.0, n)
    target[np.arange(n), k] += np.where(motor, np.radians(2.0) * size, 20.0 * size)
    return poses, current, target


def cold_scipy(target: np.ndarray) -> np.ndarray:
    normals = motor_normals(DESIGN, target[None, :3])
    pistons = target[None, 3:]

    def fun(p):
        return constraint_residuals(DESIGN, LegState(DESIGN, p[None]), normals, pistons)[0]

    return least_squares(fun, DESIGN.reset_pose, xtol=1e-12, ftol=1e-12).x


def latencies(fn, cases) -> np.ndarray:
    fn(*cases[0])  # warm-up
    out = np.empty(len(cases))
    for i, args in enumerate(cases):
        t0 = time.perf_counter()
        fn(*args)
        out[i] = time.perf_counter() - t0
    return out * 1e3


def report(name: str, ms: np.ndarray) -> float:
    median = float(np.median(ms))
    print(f"{name:<44} median {median:7.2f} ms   p95 {np.percentile(ms, 95):7.2f} ms")
    return median


def main() -> None:
    poses, current, target = slider_steps(STEPS)
    cases = list(zip(poses, current, target, strict=True))
    reached = [live_step(DESIGN, p, t, actuators=c).ok for p, c, t in cases]
    print(f"{len(cases)} slider steps, {sum(reached)} reached\n")

    live = report(
        "live_step (tracking core)",
        latencies(lambda p, c, t: live_step(DESIGN, p, t, actuators=c), cases),
    )
    # As the app steps: from what the step before knows of the start (its KnownPose).
    before = [live_step(DESIGN, p, c, actuators=c) for p, c in zip(poses, current, strict=True)]
    chained = report(
        "live_step from the step before's KnownPose",
        latencies(
            lambda b, t: live_step(DESIGN, b.pose, t, actuators=b.actuators, known=b.known),
            list(zip(before, target, strict=True)),
        ),
    )
    scipy_ms = report(
        "baseline: cold scipy least_squares", latencies(lambda p, c, t: cold_scipy(t), cases)
    )
    newton_ms = report(
        "reference: warm Newton, no checks",
        latencies(lambda p, c, t: forward_kinematics(DESIGN, t, p), cases),
    )

    # A step that runs into the piston limit: the event is located and explained.
    top = DESIGN.reset_pose.copy()
    top[2] = 2990.0
    up = inverse_kinematics(DESIGN, top) + np.array([0, 0, 0, 20.0, 20.0, 20.0])
    event = report(
        "live_step into the limits (event located)",
        latencies(lambda p, t: live_step(DESIGN, p, t), [(top, up)] * 50),
    )

    print(f"\ntarget: median <= 10 ms -> {'met' if live <= 10.0 else 'NOT met'}")
    print(f"cold scipy / live_step median ratio: {scipy_ms / live:.1f}x")
    print(f"live_step from a KnownPose / without: {chained / live:.2f}x")
    print(f"live_step / warm Newton median ratio: {live / newton_ms:.1f}x (cost of the checks)")
    print(f"event step / plain step median ratio: {event / live:.1f}x")


if __name__ == "__main__":
    main()
