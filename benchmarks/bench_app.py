"""Server-side cost of one pose change in the app, and the demonstration's update rate.

Run by hand from the checkout: ``python benchmarks/bench_app.py [--against REV]``.  A headless
Chromium is connected so the scene and GUI updates really go out.  Measured: a pose change
from Python as the pose sliders make it (pose state, scene, readouts, sliders, every view
subscribed to it), then the settled analyses it triggers (live efforts, accuracy ellipsoid,
figures, yaw range), then the demonstration's rate.  The baseline in the same run is the IK
alone; ``--against REV`` (default: the last commit before the app's redesign) measures the
same in a temporary checkout of that revision and prints the ratio.  The medians are given
over the whole run and for the best of :data:`~common.ROUNDS` rounds of it (the other load on
the machine only ever slows a round down); the ratio compares the best rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import ROUNDS, best_round_median

ROOT = Path(__file__).resolve().parents[1]
TARGET_MS = 4.8
#: The last commit of the app before its redesign into state and views.
BEFORE_REDESIGN = "dbaa96e"


def measure(root: Path) -> dict:
    """The figures of the app of the checkout at ``root`` (old or new API)."""
    sys.path[:0] = [str(root), str(root / "tests")]
    from browser import CHROMIUM, CHROMIUM_ARGS, open_page
    from playwright.sync_api import sync_playwright

    from app.server import HybridApp
    from hybridpm import inverse_kinematics

    app = HybridApp(port=0)
    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                tempfile.mkdtemp(), executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True
            )
            page, session = open_page(context, app)
            new = hasattr(session, "state")
            state = session.state if new else session
            d = state.design
            rng = np.random.default_rng(0)
            poses = d.reset_pose + rng.uniform(-1, 1, (400, 6)) * [150, 150, 150, 0.1, 0.1, 0.2]

            def change(pose):
                if new:
                    session.state.set_pose(pose)
                else:
                    session.set_pose(pose, sliders=True)

            def settle():
                session.state.settle() if new else session.settle()

            costs, settled, ik = [], [], []
            for pose in poses:
                t0 = time.perf_counter()
                change(pose)
                costs.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                settle()
                settled.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                inverse_kinematics(d, pose)
                ik.append(time.perf_counter() - t0)
            count = [0]
            if new:
                state.subscribe("pose", lambda c: count.__setitem__(0, count[0] + 1))
            else:
                session.on_pose_change.append(lambda: count.__setitem__(0, count[0] + 1))
            state.start_demo()
            time.sleep(1.0)
            count[0] = 0
            t0 = time.perf_counter()
            time.sleep(5.0)
            rate = count[0] / (time.perf_counter() - t0)
            state.stop_demo()
            context.close()
    finally:
        app.stop()
    return {
        "change_ms": [1e3 * t for t in costs],
        "settled_ms": [1e3 * t for t in settled],
        "ik_median_us": float(np.median(ik) * 1e6),
        "demo_rate": rate,
    }


def summarised(fig: dict) -> dict:
    """``fig`` of :func:`measure` with the medians (over the run and in its best round) and
    the p95 of its pose changes and settled analyses."""
    out = dict(fig)
    for kind in ("change", "settled"):
        ms = fig[f"{kind}_ms"]
        out[f"{kind}_median_ms"] = float(np.median(ms))
        out[f"{kind}_best_ms"] = best_round_median(ms)
    out["change_p95_ms"] = float(np.percentile(fig["change_ms"], 95))
    return out


def measure_revision(rev: str) -> dict:
    """:func:`measure` in a temporary worktree of ``rev``, in a fresh interpreter."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(tree), rev],
            check=True,
        )
        try:
            script = Path(tmp) / "bench.py"
            script.write_text(Path(__file__).read_text())
            helpers = Path(__file__).with_name("common.py")
            (Path(tmp) / helpers.name).write_text(helpers.read_text())
            out = subprocess.run(
                [sys.executable, str(script), "--json"],
                cwd=tree,
                env={**os.environ, "PYTHONPATH": str(tree)},
                capture_output=True,
                text=True,
                check=True,
            ).stdout
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=True
            )
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--against", default=BEFORE_REDESIGN, help="revision to compare with")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON only")
    args = parser.parse_args()
    if args.json:
        print(json.dumps(measure(Path.cwd())))
        return
    now = summarised(measure(ROOT))
    before = summarised(measure_revision(args.against))
    for label, fig in (("now", now), (f"at {args.against}", before)):
        print(
            f"{label:>14}: pose change median {fig['change_median_ms']:.2f} ms "
            f"(best of {ROUNDS} rounds {fig['change_best_ms']:.2f} ms), "
            f"p95 {fig['change_p95_ms']:.2f} ms (IK alone {fig['ik_median_us']:.0f} us); "
            f"settled analyses {fig['settled_median_ms']:.2f} ms; "
            f"demonstration {fig['demo_rate']:.1f} updates/s"
        )
    ratio = now["change_best_ms"] / before["change_best_ms"]
    both = (now["change_best_ms"] + now["settled_best_ms"]) / (
        before["change_best_ms"] + before["settled_best_ms"]
    )
    print(
        f"ratio now / before (best rounds): pose change {ratio:.2f} (target at most 1: "
        f"{'met' if ratio <= 1 else 'NOT met'}); pose change + settled analyses {both:.2f} (no "
        "target: the analyses, at most every 0.1 s on the timer thread, now include more, the "
        "stiffness readout among them)"
    )
    print(
        f"a pose change at most {TARGET_MS:g} ms median: "
        f"{'met' if now['change_best_ms'] <= TARGET_MS else 'NOT met'} in the best round, "
        f"{'met' if now['change_median_ms'] <= TARGET_MS else 'NOT met'} over the whole run"
    )


if __name__ == "__main__":
    main()
