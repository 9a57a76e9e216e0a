"""Stiffness throughput: matrices per second in a batch (target >= 200,000/s), a 100 x 100
stiffness map (target <= 0.2 s) and the live readout of one pose.

Run by hand: ``python benchmarks/bench_stiffness.py``.  Baselines measured in the same run:
a per-pose Python loop over the same function, the finite-difference route (central
differences of the batched closed-form IK, J^T diag(k) J), and for the readout one call of
the house's single-pose ``constraint_jacobians``.  The readout is also measured as the app
makes it on every settled pose: from the pose state's J_x, J_q and readings, under the
weight of the Dynamics tab's default 100 kg platform.
"""

from __future__ import annotations

import time

import numpy as np
from common import best_of, pose_box
from scipy.spatial.transform import Rotation

from app.state.load import MassInputs
from app.state.pose import PoseState
from app.state.stiffness import StiffnessInputs, readout_of
from hybridpm import Design, constraint_jacobians, inverse_kinematics
from hybridpm.analysis.compliance import min_stiffness
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.stiffness import stiffness_matrix
from hybridpm.analysis.stiffness_views import plane_axes, stiffness_map, stiffness_readout
from hybridpm.dynamics import MassProperties
from hybridpm.model.pose import euler_from_matrix, rotation_matrix

DESIGN = Design(1000.0, 1500.0, 2000.0)
ACTUATORS = ActuatorStiffness(motor=4e8, piston=1e8)
LOAD = PlatformLoad.weight(MassProperties.uniform(150.0, 1.5, payload=50.0)) + PlatformLoad.force(
    [0.0, 500.0, -300.0], [0.0, 0.0, 0.3]
)
BATCH = 200_000
LOOP = 300
TARGET_RATE = 200_000
TARGET_MAP = 0.2
MM = 1e-3


def finite_difference_route(poses: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """J^T diag(k) J with J by central differences of the batched IK along (dp, dphi)."""
    n = len(poses)
    R = rotation_matrix(poses)
    J = np.empty((n, 6, 6))
    for i in range(6):
        cols = []
        for sign in (1.0, -1.0):
            x = np.zeros(6)
            x[i] = sign * h
            moved = poses.copy()
            moved[:, :3] += x[:3] / MM
            moved[:, 3:] = euler_from_matrix(Rotation.from_rotvec(x[3:]).as_matrix() @ R)
            q = inverse_kinematics(DESIGN, moved)
            q[:, 3:] *= MM
            cols.append(q)
        J[:, :, i] = (cols[0] - cols[1]) / (2 * h)
    k = np.array([4e8] * 3 + [1e8] * 3)
    return np.swapaxes(J * k[:, None], 1, 2) @ J


def median_time(fn, repeat: int = 200) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    rng = np.random.default_rng(0)
    lo, hi = pose_box(DESIGN)
    poses = rng.uniform(lo, hi, (BATCH, 6))

    def loop():
        for p in poses[:LOOP]:
            stiffness_matrix(DESIGN, p, ACTUATORS)

    loop_rate = LOOP / best_of(loop)
    fd_rate = 20_000 / best_of(lambda: finite_difference_route(poses[:20_000]))
    print(f"baselines: per-pose loop {loop_rate:,.0f}/s; finite-difference route {fd_rate:,.0f}/s")
    for label, load in (("unloaded", None), ("loaded", LOAD)):
        rate = BATCH / best_of(lambda load=load: stiffness_matrix(DESIGN, poses, ACTUATORS, load))
        verdict = "meets" if rate >= TARGET_RATE else "MISSES"
        print(
            f"stiffness matrices, {label:<8} batch of {BATCH:,}: {rate:>10,.0f}/s "
            f"(x{rate / loop_rate:,.0f} the loop, x{rate / fd_rate:,.1f} finite differences; "
            f"{verdict} {TARGET_RATE:,}/s)"
        )
    rate = BATCH / best_of(lambda: min_stiffness(DESIGN, poses, 4e8, 1e8))
    print(f"min_stiffness objective, batch of {BATCH:,}: {rate:,.0f} poses/s")

    axes = plane_axes(DESIGN, DESIGN.stroke, 100)
    seconds = best_of(lambda: stiffness_map(DESIGN, ACTUATORS, axes))
    m = stiffness_map(DESIGN, ACTUATORS, axes)
    inside = np.argwhere(m.reachable[:, :, 0])
    sample = inside[:: max(1, len(inside) // 200)]

    def map_loop():
        for i, j in sample:
            stiffness_readout(DESIGN, [axes[0][i], axes[1][j], axes[2][0], 0, 0, 0], ACTUATORS)

    per_node = best_of(map_loop, repeat=1) / len(sample)
    loop_map = per_node * len(inside)
    verdict = "meets" if seconds <= TARGET_MAP else "MISSES"
    print(
        f"stiffness map 100 x 100 at z = stroke ({len(inside):,} reachable nodes): "
        f"{seconds * 1e3:.0f} ms (x{loop_map / seconds:,.0f} a per-node readout loop, "
        f"{loop_map:.1f} s; {verdict} {TARGET_MAP * 1e3:.0f} ms)"
    )

    pose = DESIGN.reset_pose + np.array([120.0, -80.0, 150.0, 0.1, -0.05, 0.3])
    jacobians, readings = constraint_jacobians(DESIGN, pose), inverse_kinematics(DESIGN, pose)
    reference = median_time(lambda: constraint_jacobians(DESIGN, pose))
    print(f"reference: one constraint_jacobians call {reference * 1e6:.0f} us (median)")
    for label, load in (("unloaded", None), ("under the weight and a tool force", LOAD)):
        t = median_time(lambda load=load: stiffness_readout(DESIGN, pose, ACTUATORS, load))
        print(
            f"live readout, {label}: {t * 1e6:.0f} us median "
            f"({t / reference:.1f} constraint_jacobians calls; target well under 1 ms)"
        )
        at_hand = median_time(
            lambda load=load: stiffness_readout(
                DESIGN, pose, ACTUATORS, load, jacobians=jacobians, readings=readings
            )
        )
        print(
            f"  from the Jacobians at hand: {at_hand * 1e6:.0f} us median "
            f"(x{t / at_hand:.2f} faster than recomputing them)"
        )
    ps = PoseState.of(DESIGN, pose)
    inputs, weight = StiffnessInputs(), PlatformLoad.weight(MassInputs().build(DESIGN))
    app = median_time(lambda: readout_of(ps, weight, inputs))
    print(
        f"app readout per settled pose (pose state, {weight.total_force[2]:.0f} N weight): "
        f"{app * 1e6:.0f} us median ({app / reference:.1f} constraint_jacobians calls; "
        f"it runs at most every 0.1 s)"
    )


if __name__ == "__main__":
    main()
