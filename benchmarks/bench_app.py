"""Server-side cost of one pose change in the app, and the demonstration's update rate.

Run by hand: ``python benchmarks/bench_app.py``.  A headless Chromium is connected so the
scene and GUI updates really go out.  The baseline is the IK alone for the same poses,
measured in the same run.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from browser import CHROMIUM, CHROMIUM_ARGS, open_page  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

from app.server import HybridApp  # noqa: E402
from hybridpm import inverse_kinematics  # noqa: E402


def main() -> None:
    app = HybridApp(port=0)
    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                tempfile.mkdtemp(), executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True
            )
            page, session = open_page(context, app)
            rng = np.random.default_rng(0)
            d = session.design
            poses = d.reset_pose + rng.uniform(-1, 1, (400, 6)) * [150, 150, 150, 0.1, 0.1, 0.2]
            costs, ik = [], []
            for pose in poses:
                t0 = time.perf_counter()
                session.set_pose(pose, sliders=True)
                costs.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                inverse_kinematics(d, pose)
                ik.append(time.perf_counter() - t0)
            costs_ms = np.array(costs) * 1e3
            print(
                f"one pose change (IK + scene + GUI): median {np.median(costs_ms):.2f} ms, "
                f"p95 {np.percentile(costs_ms, 95):.2f} ms; "
                f"{np.median(costs) / np.median(ik):.0f}x the IK alone ({np.median(ik) * 1e6:.0f} us)"
            )
            count = [0]
            session.on_pose_change.append(lambda: count.__setitem__(0, count[0] + 1))
            session.start_demo()
            time.sleep(1.0)
            count[0] = 0
            t0 = time.perf_counter()
            time.sleep(6.0)
            rate = count[0] / (time.perf_counter() - t0)
            session.stop_demo()
            print(f"demonstration: {rate:.1f} updates/s sustained (paced at 30/s)")
            context.close()
    finally:
        app.stop()


if __name__ == "__main__":
    main()
