"""Closed-loop simulation speed: simulated seconds per wall second; target >= 20x real time.

Run by hand: ``python benchmarks/bench_simulate.py``.  The default design (r_a = 1000,
r_b = 1500, stroke 2000 mm, 100 kg platform) tracks a 5 s circle with computed torque at
1 kHz control (one 1 ms physics step per control step).  The baselines, measured in the
same run: MuJoCo stepping the same model with constant controls in a Python loop (what
the physics alone costs here), and the set-up of a simulation (model, inverse dynamics).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from common import best_of

from hybridpm import Design
from hybridpm.dynamics.massprops import MassProperties
from hybridpm.dynamics.simulate import Simulation
from hybridpm.kinematics.trajectory import circle

DESIGN = Design(1000.0, 1500.0, 2000.0)
MASS = MassProperties.uniform(100.0, 1.5)
DURATION = 5.0
TARGET = 20.0


def main() -> None:
    traj = circle(DESIGN.reset_pose, 200.0, DURATION, 501)
    setup = best_of(lambda: Simulation(DESIGN, MASS, traj), repeat=3)

    def bare() -> None:
        sim = Simulation(DESIGN, MASS, traj)
        sim.step(1)  # sets the controls of the first step, which are then held
        model, data = sim.model.model, sim.data
        start = time.perf_counter()
        for _ in range(sim.total - 2):
            mujoco.mj_step(model, data)
        times.append(time.perf_counter() - start)

    def run() -> None:
        sim = Simulation(DESIGN, MASS, traj)
        result = sim.run()
        factors.append(result.realtime_factor)
        errors.append(result.max_position_error)

    times: list[float] = []
    factors: list[float] = []
    errors: list[float] = []
    for _ in range(3):
        bare()
        run()
    physics = DURATION / min(times)
    best = max(factors)
    verdict = "meets" if best >= TARGET else "MISSES"
    print(f"default design, circle 200 mm in {DURATION:g} s, computed torque at 1 kHz")
    print(f"set-up of a simulation (model, inverse dynamics):   {setup * 1e3:7.1f} ms")
    print(f"baseline, bare MuJoCo steps in a Python loop:       {physics:7.1f} x real time")
    print(
        f"simulation (control, recording, events):           {best:7.1f} x real time "
        f"({best / physics:.0%} of the bare stepping; {verdict} {TARGET:g}x); "
        f"max position error {np.max(errors):.3g} mm"
    )


if __name__ == "__main__":
    main()
