"""Latency of one live forward-kinematics slider step in the app, server side.

Run by hand from the checkout: ``python benchmarks/bench_app_fk.py``.  It
starts the app, connects a headless Chromium (so every update is really sent), and drives
the session from Python: each step sets one actuator slider of the Actuators tab by a
typical dragging increment (up to 1 degree or 10 mm), which runs the slider callback in the
calling thread: :func:`hybridpm.tracking.live_step`, then ``SessionState.set_pose`` with
the actuator values it found (the pose state, and every view subscribed to "pose": readouts,
pose sliders, scene, actuator sliders, history chart).  The target is a median of 7 ms.

Baseline, measured in the same run and interleaved with the steps: the IK-only pose change
``SessionState.set_pose`` to the same poses, as the demonstration and the pose sliders make
it.  The settled analyses (efforts, stiffness, share code) run later on the timer thread and
are timed apart (``SessionState.settle``).  Medians are given over the run and for the
best of :data:`~common.ROUNDS` rounds of it, which the machine's other load only ever slows.
"""

from __future__ import annotations

import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from browser import CHROMIUM, CHROMIUM_ARGS, open_page  # noqa: E402
from common import ROUNDS, best_round_median  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

from app.server import HybridApp  # noqa: E402
from app.views.actuators import ActuatorsView  # noqa: E402
from hybridpm.kinematics.tracking import live_step  # noqa: E402

STEPS = 300
TARGET_MS = 7.0
#: Largest increment of one step (deg for motors, mm for pistons) and the walk's bounds
#: around the reset values.
INCREMENT = (1.0, 10.0)
SPAN = (12.0, 250.0)


def timed(fn, *args, **kwargs) -> float:
    """Milliseconds taken by ``fn(*args, **kwargs)``."""
    t0 = time.perf_counter()
    fn(*args, **kwargs)
    return (time.perf_counter() - t0) * 1e3


def report(name: str, ms) -> tuple[float, float]:
    """Print and return the median of ``ms`` over the run and in its best round."""
    ms = np.asarray(ms)
    median, best = float(np.median(ms)), best_round_median(ms)
    print(
        f"{name:<52} median {median:7.2f} ms (best of {ROUNDS} rounds {best:6.2f})"
        f"   p95 {np.percentile(ms, 95):7.2f} ms"
    )
    return median, best


def main() -> None:
    app = HybridApp(port=0)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            context = browser.new_context(viewport={"width": 1400, "height": 900})
            page, session = open_page(context, app)
            page.get_by_role("tab", name="Actuators", exact=True).click()
            run(session)
        finally:
            # The server first: its sessions close before their browser goes away.
            app.stop()
            browser.close()


def run(session) -> None:
    state = session.state
    sliders = session.view(ActuatorsView).sliders
    rng = np.random.default_rng(0)
    home = [90.0] * 3 + [state.design.stroke] * 3
    fk, ik, core, settle = [], [], [], []
    refused = 0
    for _ in range(STEPS):
        k = int(rng.integers(0, 6))
        slider = sliders[k]
        step = INCREMENT[k >= 3] * rng.uniform(-1.0, 1.0)
        value = float(slider.value) + step
        if abs(value - home[k]) > SPAN[k >= 3]:
            value -= 2 * step
        value = round(value, 2 if k < 3 else 1)
        with state.lock:
            before, current = state.pose.copy(), state.actuators.copy()
        target = current.copy()
        target[k] = math.radians(value) if k < 3 else value
        core.append(timed(live_step, state.design, before, target, actuators=current))
        ms = timed(setattr, slider, "value", value)
        if not np.array_equal(state.pose, before):
            fk.append(ms)
        else:
            refused += 1
        after = state.pose.copy()
        ik.append(timed(state.set_pose, before))
        ik.append(timed(state.set_pose, after))
        settle.append(timed(state.settle))  # the analyses of the pose just set
    print(f"{STEPS} slider steps ({refused} refused), machine load {load()}\n")
    step_ms = report("live FK slider step (callback, pose state and views)", fk)
    base_ms = report("baseline: IK-only pose change (set_pose)", ik)
    report("  of which live_step alone (tracking core)", core)
    report("settled analyses of one pose (timer thread)", settle)
    print(
        f"\nratio live FK step / IK-only pose change (best rounds): {step_ms[1] / base_ms[1]:.2f}"
    )
    verdict = ["met" if ms <= TARGET_MS else "NOT met" for ms in step_ms]
    print(
        f"target median <= {TARGET_MS:g} ms: {verdict[1]} in the best round, {verdict[0]} over the run"
    )


def load() -> str:
    try:
        return " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


if __name__ == "__main__":
    main()
