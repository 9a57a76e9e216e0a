"""Latency of one live forward-kinematics slider step in the app, server side.

Run by hand from the checkout: ``PYTHONPATH=. python benchmarks/bench_app_fk.py``.  It
starts the app, connects a headless Chromium (so every update is really sent), and drives
the session from Python: each step sets one actuator slider of the Actuators tab by a
typical dragging increment (up to 1 degree or 10 mm), which runs the slider callback in the
calling thread: :func:`hybridpm.tracking.live_step`, then ``Session.set_pose`` (inverse
kinematics, limits, readouts, pose sliders, scene) and every pose hook (singularity readout,
actuator sliders, history chart, the other panels').  The target is a median of 10 ms.

Baseline, measured in the same run and interleaved with the steps: the IK-only pose change
``Session.set_pose`` to the same poses, as the demonstration and the pose sliders make it.
"""

from __future__ import annotations

import math
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

from browser import CHROMIUM, CHROMIUM_ARGS, open_page  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

from app.server import HybridApp  # noqa: E402
from hybridpm.kinematics.tracking import live_step  # noqa: E402

STEPS = 300
TARGET_MS = 10.0
#: Largest increment of one step (deg for motors, mm for pistons) and the walk's bounds
#: around the reset values.
INCREMENT = (1.0, 10.0)
SPAN = (12.0, 250.0)


def timed(fn, *args, **kwargs) -> float:
    """Milliseconds taken by ``fn(*args, **kwargs)``."""
    t0 = time.perf_counter()
    fn(*args, **kwargs)
    return (time.perf_counter() - t0) * 1e3


def report(name: str, ms) -> float:
    ms = np.asarray(ms)
    median = float(np.median(ms))
    print(f"{name:<52} median {median:7.2f} ms   p95 {np.percentile(ms, 95):7.2f} ms")
    return median


def main() -> None:
    app = HybridApp(port=0)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            context = browser.new_context(viewport={"width": 1400, "height": 900})
            page, session = open_page(context, app)
            page.get_by_role("tab", name="Actuators").click()
            run(session)
        finally:
            # The server first: its sessions close before their browser goes away.
            app.stop()
            browser.close()


def run(session) -> None:
    panel = session.actuator_panel
    rng = np.random.default_rng(0)
    home = [90.0] * 3 + [session.design.stroke] * 3
    fk, ik, core = [], [], []
    refused = 0
    for _ in range(STEPS):
        k = int(rng.integers(0, 6))
        slider = panel.sliders[k]
        step = INCREMENT[k >= 3] * rng.uniform(-1.0, 1.0)
        value = float(slider.value) + step
        if abs(value - home[k]) > SPAN[k >= 3]:
            value -= 2 * step
        value = round(value, 2 if k < 3 else 1)
        with session.lock:
            before, current = session.pose.copy(), session.actuators.copy()
        target = current.copy()
        target[k] = math.radians(value) if k < 3 else value
        core.append(timed(live_step, session.design, before, target, actuators=current))
        ms = timed(setattr, slider, "value", value)
        if not np.array_equal(session.pose, before):
            fk.append(ms)
        else:
            refused += 1
        after = session.pose.copy()
        ik.append(timed(session.set_pose, before, sliders=True))
        ik.append(timed(session.set_pose, after, sliders=True))
    hooks = {
        getattr(h, "__qualname__", repr(h)): [timed(h) for _ in range(100)]
        for h in session.on_pose_change
    }
    print(f"{STEPS} slider steps ({refused} refused), machine load {load()}\n")
    step_ms = report("live FK slider step (callback, scene and hooks)", fk)
    base_ms = report("baseline: IK-only pose change (set_pose)", ik)
    report("  of which live_step alone (tracking core)", core)
    print("\nper pose hook, at one pose:")
    for name, ms in hooks.items():
        report(f"  {name}", ms)
    print(f"\nratio live FK step / IK-only pose change (medians): {step_ms / base_ms:.2f}")
    verdict = "met" if step_ms <= TARGET_MS else "NOT met"
    print(f"target median <= {TARGET_MS:g} ms: {verdict}")


def load() -> str:
    try:
        return " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


if __name__ == "__main__":
    main()
