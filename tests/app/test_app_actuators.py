"""The Actuators, Sweep and Replay tabs and the singularity readout of the app.

Browser tests drive headless Chromium (Playwright); in-process checks share one page and
read its session after setting handle values from Python (which runs the callbacks at once).
"""

from __future__ import annotations

import io
import math
import re
import threading
import time
import warnings

import numpy as np
import pytest
import viser.transforms as vtf
from browser import (
    number_box,
    open_page,
    open_tab,
    set_number,
    wait_for,
)

from app.panel_replay import MAX_BYTES
from app.panel_singularity import NEAR
from app.throttle import Throttle
from hybridpm import Design, constraint_jacobians, inverse_kinematics, reachability
from hybridpm.io.ikd import IKDError, format_ikd, read_ikd, sample_rows
from hybridpm.kinematics.forward import assembly_modes
from hybridpm.model.legs import BRANCH_ANGLES

DEFAULT = Design(1000.0, 1500.0, 2000.0)


@pytest.fixture(scope="module")
def shared(app, browser):
    """One page for every test (opening a page is slow here), with its console errors."""
    errors: list[str] = []
    page, session = open_page(browser, app, errors)
    yield page, session, errors
    page.close()


def _settle(session) -> None:
    session.replay_panel.pause()
    session.stop_demo()
    session.actuator_panel.hide_modes()


@pytest.fixture
def ui(shared):
    """The shared page and its session, from the reset position."""
    page, session, errors = shared
    _settle(session)
    session.reset_position()
    hooks = list(session.on_pose_change)
    yield page, session, errors
    session.on_pose_change[:] = hooks
    _settle(session)


@pytest.fixture
def session(ui):
    return ui[1]


# ------------------------------------------------------------ independent helpers


def closed_form_ik(design: Design, pose) -> np.ndarray:
    """Motors (deg) and pistons (mm) by the reference page's formulas, from R and t."""
    R = vtf.SO3.from_rpy_radians(pose[3], pose[4], pose[5]).as_matrix()
    return ik_from_frame(design, R, np.asarray(pose[:3]))


def ik_from_frame(design: Design, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    anchors = design.platform_points @ R.T + t
    c, s = np.cos(BRANCH_ANGLES), np.sin(BRANCH_ANGLES)
    motors = [
        math.degrees(math.atan2(anchors[v, 2], s[v] * anchors[v, 0] - c[v] * anchors[v, 1]))
        for v in (0, 2, 4)
    ]
    pistons = [float(np.linalg.norm(anchors[v] - design.base_points[v])) for v in (1, 3, 5)]
    return np.array(motors + pistons)


def fd_inverse_condition(design: Design, pose, h: float = 1e-5) -> float:
    """Inverse condition number of the homogeneous inverse Jacobian by central differences
    of the closed-form IK along twists (v, omega)."""
    R0 = vtf.SO3.from_rpy_radians(pose[3], pose[4], pose[5]).as_matrix()
    t0 = np.asarray(pose[:3], dtype=float)
    L = design.characteristic_length
    cols = []
    for j in range(6):
        q = []
        for sign in (1.0, -1.0):
            d = np.zeros(6)
            d[j] = sign * h * (L if j < 3 else 1.0)
            R = vtf.SO3.exp(d[3:]).as_matrix() @ R0
            q.append(ik_from_frame(design, R, t0 + d[:3]))
        diff = q[0] - q[1]
        diff[:3] = np.radians(diff[:3]) * L  # motor rows in length units
        cols.append(diff / (2 * h))
    sv = np.linalg.svd(np.array(cols).T / L, compute_uv=False)
    return float(sv[-1] / sv[0])


def body(page) -> str:
    return page.locator("body").inner_text()


def in_tab(page, label: str, what: str = "input:not([type=hidden])"):
    """An element of the last GUI row labelled exactly ``label``: an actuator slider of the
    Actuators tab, whose names the Input parameters readouts above it share."""
    row = page.locator("label", has_text=re.compile(f"^{re.escape(label)}$"))
    container = row.last.locator("xpath=ancestor::div[contains(@class, 'Flex-root')][1]")
    return container.locator(what).first


def type_in_tab(page, label: str, value: float) -> None:
    box = in_tab(page, label)
    box.fill(str(value))
    box.press("Enter")


def chart_pixels(page, title: str, rgb: tuple[int, int, int], tol: int = 40) -> int:
    """Pixels near the colour ``rgb`` in a screenshot of the uPlot chart titled ``title``."""
    from PIL import Image

    chart = page.locator(".uplot", has_text=title).first
    chart.scroll_into_view_if_needed()
    pixels = np.asarray(Image.open(io.BytesIO(chart.screenshot())).convert("RGB"), dtype=int)
    return int(np.sum(np.all(np.abs(pixels - np.array(rgb)) <= tol, axis=-1)))


def readout(page, name: str) -> str:
    """The text of an Input parameters readout, e.g. "2000.00 mm"."""
    return number_box(page, name).input_value()


# ------------------------------------------------------------------ browser tests


def test_moving_a_piston_slider_moves_the_platform_and_the_pose_sliders(ui):
    page, session, errors = ui
    open_tab(page, "Actuators")
    type_in_tab(page, "Piston 1", 2150)
    wait_for(lambda: abs(session.actuators[3] - 2150.0) < 1e-6, what="Piston 1 at 2150 mm")
    pose = session.pose.copy()
    # The platform pose found by forward kinematics gives back the inputs, the other
    # actuators held at their reset values.
    np.testing.assert_allclose(
        closed_form_ik(DEFAULT, pose), [90, 90, 90, 2150, 2000, 2000], atol=1e-6
    )
    assert pose[2] > 2000.0 and abs(pose[3]) > 1e-3
    np.testing.assert_allclose(session.view.platform.position, pose[:3])
    # The pose sliders moved with it, in the browser too.
    shown = [float(s.value) for s in session.pose_sliders]
    np.testing.assert_allclose(shown, [*pose[:3], *np.degrees(pose[3:])], atol=1e-9)
    open_tab(page, "Pose")
    wait_for(
        lambda: abs(float(number_box(page, "z").input_value()) - pose[2]) < 0.051,
        what="the z slider in the browser",
    )
    assert abs(float(number_box(page, "roll").input_value()) - math.degrees(pose[3])) < 0.051
    assert readout(page, "Piston 1") == "2150.00 mm"
    # Dragging the thumb of Piston 2 to the right lengthens it.
    open_tab(page, "Actuators")
    box = in_tab(page, "Piston 2", "[role=slider]").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    for dx in range(4, 24, 4):
        page.mouse.move(cx + dx, cy)
    page.mouse.up()
    wait_for(lambda: session.actuators[4] > 2010.0, what="Piston 2 to lengthen")
    wait_for(lambda: not session.pose[:3].tolist() == pose[:3].tolist(), what="the platform")
    np.testing.assert_allclose(
        closed_form_ik(DEFAULT, session.pose)[[0, 1, 2, 3, 5]],
        [90, 90, 90, 2150, 2000],
        atol=1e-6,
    )
    assert errors == []


def test_an_unreachable_target_leaves_the_last_good_pose_with_a_message(ui):
    page, session, _ = ui
    open_tab(page, "Actuators")
    before = session.pose.copy()
    type_in_tab(page, "Piston 1", 3400)  # the piston's maximum is 3000 mm
    wait_for(lambda: "is not reached" in body(page), what="the refusal")
    text = body(page)
    assert "Piston 1 = 3400.00 mm is not reached" in text
    assert "above the maximum 3000.00" in text
    np.testing.assert_array_equal(session.pose, before)
    wait_for(
        lambda: float(in_tab(page, "Piston 1").input_value()) == 2000.0,
        what="the slider back at its value",
    )
    assert session.actuator_panel.sliders[3].value == 2000.0
    # The value it says the piston got to is within the limits and below the target.
    got = float(re.search(r"at Piston 1 = ([\d.]+) mm", text).group(1))
    assert 2900.0 < got <= 3000.0


def record_in_app(session, xs, pause: float = 0.12) -> bytes:
    """Record one pose per x (with y and yaw changing too), spaced in time; the .ikd bytes."""
    session.clear_data()
    session.sample_toggle.value = True
    for i, x in enumerate(xs):
        session.set_pose(DEFAULT.reset_pose + [x, -0.5 * x, 0, 0, 0, 0.01 * (i + 1)], sliders=True)
        time.sleep(pause)
    session.sample_toggle.value = False
    return session.ikd_bytes()


def upload(page, path) -> None:
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Open .ikd").click()
    chooser.value.set_files(str(path))


def test_a_malformed_upload_shows_the_line_and_the_reason(ui, tmp_path):
    page, session, _ = ui
    good = format_ikd(DEFAULT, sample_rows([0.0], [DEFAULT.reset_pose], [[1.0] * 6]))
    bad = good + "0.5 0 abc 2000 0 0 0 90 90 90 2000 2000 2000\n"
    path = tmp_path / "broken.ikd"
    path.write_text(bad)
    with pytest.raises(IKDError) as info:
        read_ikd(path)
    assert info.value.line == 8
    before = session.replay_panel.data
    open_tab(page, "Replay")
    upload(page, path)
    expected = f"broken.ikd: line {info.value.line}: {info.value.reason}"
    wait_for(lambda: expected in body(page), what="the error with its line and reason")
    assert session.replay_panel.data is before


def test_uploading_an_ikd_recorded_by_the_app_replays_it(ui, tmp_path):
    page, session, errors = ui
    data = record_in_app(session, [100.0, 150.0, 200.0, 250.0])
    path = tmp_path / "recorded.ikd"
    path.write_bytes(data)
    recorded = read_ikd(path)
    assert len(recorded.samples) == 4
    session.reset_position()
    visited: list[np.ndarray] = []
    session.on_pose_change.append(lambda: visited.append(session.pose.copy()))
    open_tab(page, "Replay")
    title, orange = "Recorded actuators, played so far", (180, 83, 9)
    legend = chart_pixels(page, title, orange)  # piston 1's legend marker; no line yet
    upload(page, path)
    wait_for(lambda: "recorded.ikd" in body(page) and "4 samples" in body(page), what="opened")
    np.testing.assert_allclose(session.pose, recorded.poses[0], atol=1e-12)
    page.get_by_role("button", name="Play").click()
    panel = session.replay_panel
    wait_for(
        lambda: any("Replay of recorded.ikd finished" in line for line in session.log),
        what="playback to end",
    )
    assert not panel.playing
    np.testing.assert_allclose(session.pose, recorded.poses[-1], atol=1e-12)
    # The recorded actuators are drawn: motor 1 (dark blue) and piston 1 (dark orange).
    wait_for(lambda: chart_pixels(page, title, orange) > legend + 60, what="piston 1's line")
    # Every recorded pose was shown, in order (the samples are 0.12 s apart, the frames
    # 1/30 s), and the actuators followed the file's columns.
    firsts = [
        next(i for i, p in enumerate(visited) if np.allclose(p, pose, atol=1e-9))
        for pose in recorded.poses
    ]
    assert firsts == sorted(firsts)
    np.testing.assert_allclose(
        np.concatenate([np.degrees(session.actuators[:3]), session.actuators[3:]]),
        recorded.samples[-1, 7:],
        atol=1e-9,
    )
    duration = recorded.times[-1] - recorded.times[0]
    wait_for(
        lambda: abs(float(number_box(page, "Time (s)").input_value()) - duration) < 0.006,
        what="the time slider at the end",
    )
    # Seeking with the time slider shows the sample at that time.
    t1 = recorded.times[1] - recorded.times[0]
    set_number(page, "Time (s)", round(t1 + 0.005, 2))
    wait_for(lambda: np.allclose(session.pose, recorded.poses[1], atol=1e-9), what="seek")
    assert errors == []


def test_a_sweep_run_in_the_browser_draws_both_routes(ui):
    page, session, errors = ui
    open_tab(page, "Sweep")
    title = "Platform position (mm)"
    red, blue = (220, 38, 38), (37, 99, 235)  # x and z
    legend = chart_pixels(page, title, red)  # the legend's markers; no line yet
    page.get_by_role("button", name="Run sweep").click()
    wait_for(lambda: "Largest disagreement" in body(page), what="the sweep's summary")
    result = session.sweep_panel.result
    assert result.actuators == (0,) and result.event == "none"
    wait_for(lambda: chart_pixels(page, title, red) > legend + 100, what="the x lines drawn")
    assert chart_pixels(page, title, blue) > legend + 100
    assert errors == []


# --------------------------------------------------------------- in-process checks


def test_actuator_sliders_follow_every_other_pose_change(session):
    panel = session.actuator_panel

    def slider_values():
        return np.array([s.value for s in panel.sliders])

    session.pose_sliders[0].value = 300.0
    session.pose_sliders[4].value = 6.0
    expected = closed_form_ik(DEFAULT, session.pose)
    np.testing.assert_allclose(slider_values(), expected, atol=0.051)
    session.reset_position()
    np.testing.assert_allclose(slider_values(), [90, 90, 90, 2000, 2000, 2000])
    # A new stroke: the piston sliders span its limits (0.5 to 1.5 stroke) with room.
    try:
        session.construction["stroke"].value = 1500.0
        lo, hi = session.design.piston_range
        assert (lo, hi) == (750.0, 2250.0)
        assert all(s.min < lo and s.max > hi for s in panel.sliders[3:])
        np.testing.assert_allclose(
            slider_values(), closed_form_ik(session.design, session.pose), atol=0.051
        )
    finally:
        session.construction["stroke"].value = 2000.0
    session.reset_position()
    # The demonstration: the sliders follow it, and moving one stops it.
    session.start_demo()
    wait_for(lambda: np.linalg.norm(session.pose[:3] - DEFAULT.reset_pose[:3]) > 5.0)
    with session.lock:
        np.testing.assert_allclose(
            slider_values(), closed_form_ik(DEFAULT, session.pose), atol=0.051
        )
        value = float(panel.sliders[3].value)
        target = round(value + (5.0 if value < 2000.0 else -5.0), 1)
    panel.sliders[3].value = target
    assert not session.demo_running
    assert abs(session.actuators[3] - target) < 1e-6


def test_a_move_starting_outside_the_limits_may_bring_the_platform_back(session):
    panel = session.actuator_panel
    session.pose_sliders[2].value = 3100.0  # every piston above its maximum 3000
    assert not session.reach.ok[0]
    assert panel.move(3, 3050.0)
    assert abs(session.actuators[3] - 3050.0) < 1e-6
    for k in (3, 4, 5):
        assert panel.move(k, 2900.0)
    assert session.reach.ok[0]
    np.testing.assert_allclose(closed_form_ik(DEFAULT, session.pose)[3:], 2900.0, atol=1e-6)
    # Back within the limits they hold again.
    assert not panel.move(3, 3200.0)
    assert "above the maximum" in panel.last_refusal


def test_the_singularity_readout_on_constructed_poses(session):
    readout = session.singularity_readout
    assert readout.kind == "none" and readout.near == ""
    c = readout.inverse_condition
    assert c == pytest.approx(fd_inverse_condition(DEFAULT, session.pose), rel=1e-6)
    assert readout.bar.value == pytest.approx(100 * c) and readout.bar.color == "green"
    assert readout.warning.content == ""
    # Second kind: roll -30 deg at z = 500 puts anchor 1 on the y axis, the radial axis of
    # motor 1.
    pose = np.array([0.0, 400.0, 500.0, math.radians(-30.0), 0.0, 0.0])
    R = vtf.SO3.from_rpy_radians(pose[3], 0.0, 0.0).as_matrix()
    a1 = R @ DEFAULT.platform_points[0] + pose[:3]
    assert abs(a1[0]) < 1e-12 and abs(a1[2]) < 1e-9
    session.set_pose(pose, sliders=True)
    assert readout.kind == "second kind"
    assert readout.inverse_condition < 1e-9 and readout.bar.color == "red"
    assert "at a singularity of the second kind" in readout.warning.content
    assert "Class**: second kind" in readout.text.content
    assert any("Warning: The pose is at a singularity" in line for line in session.log)

    # First kind: det J_x changes sign along a pure yaw turn; bisect to the root.
    def det(yaw):
        return np.linalg.det(constraint_jacobians(DEFAULT, [0, 0, 2000, 0, 0, yaw])[0])

    lo, hi = math.radians(100.0), math.radians(130.0)
    assert np.sign(det(lo)) != np.sign(det(hi))
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if np.sign(det(mid)) == np.sign(det(lo)) else (lo, mid)
    session.set_pose(np.array([0, 0, 2000, 0, 0, (lo + hi) / 2]), sliders=True)
    assert readout.kind == "first kind"
    assert "at a singularity of the first kind" in readout.warning.content
    # Near it, but not at it: a warning naming the kind, and the number agrees with finite
    # differences.
    near = np.array([0, 0, 2000, 0, 0, math.radians(112.0)])
    session.set_pose(near, sliders=True)
    c = readout.inverse_condition
    assert c == pytest.approx(fd_inverse_condition(DEFAULT, near), rel=1e-5)
    assert readout.kind == "none" and c < NEAR and readout.near == "first kind"
    assert "near a singularity of the first kind" in readout.warning.content
    assert readout.bar.color == "red"
    session.reset_position()
    assert readout.warning.content == "" and readout.bar.color == "green"


def test_assembly_modes_are_drawn_as_ghosts_and_cleared(session):
    panel = session.actuator_panel
    session.pose_sliders[0].value = 120.0
    actuators = closed_form_ik(DEFAULT, session.pose)
    panel.modes_button.value = True  # a click: the search runs in this thread
    n = panel.ghosts.count
    assert n >= 1
    assert f"**{n + 1} assembly modes**" in panel.modes_text.content
    # Every ghost is another solution of the same inputs: by its frame in the scene.
    poses = []
    for frame in panel.ghosts.frames:
        R = vtf.SO3(np.asarray(frame.wxyz)).as_matrix()
        np.testing.assert_allclose(
            ik_from_frame(DEFAULT, R, np.asarray(frame.position)), actuators, atol=1e-6
        )
        poses.append(np.concatenate([frame.position, R.ravel()]))
    poses.append(
        np.concatenate(
            [session.pose[:3], vtf.SO3.from_rpy_radians(*session.pose[3:]).as_matrix().ravel()]
        )
    )
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(poses) for b in poses[i + 1 :]]
    assert min(gaps) > 1e-3
    # A search from other random starts finds as many modes.
    other = assembly_modes(
        DEFAULT, np.radians(actuators[:3]).tolist() + list(actuators[3:]), seed=11
    )
    assert len(other.pose) == n + 1
    # A pose change clears them; so does the hide button.
    session.pose_sliders[0].value = 130.0
    assert panel.ghosts.count == 0 and "cleared" in panel.modes_text.content
    panel.modes_button.value = True
    assert panel.ghosts.count == n
    panel.hide_button.value = True
    assert panel.ghosts.count == 0 and panel.hide_button.disabled


def test_the_history_chart_holds_the_recent_actuator_values(session):
    history = session.actuator_panel.history
    for x in (10.0, 20.0, 30.0):
        session.pose_sliders[0].value = x
    with session.lock:
        history.redraw()
    t, *series = history.chart.data
    assert np.all(np.diff(t) >= 0)
    last = np.array([s[-1] for s in series])
    np.testing.assert_allclose(last, closed_form_ik(DEFAULT, session.pose), atol=1e-9)
    assert t[-1] - t[0] <= 20.0 + 1.0


def test_throttle_calls_at_a_modest_rate_and_ends_on_the_last_request():
    calls: list[float] = []
    state = {"value": 0}
    seen: list[int] = []
    lock = threading.RLock()

    def update():
        calls.append(time.monotonic())
        seen.append(state["value"])

    throttle = Throttle(update, 0.1, lock, lambda: False)
    start = time.monotonic()
    for i in range(200):
        state["value"] = i
        throttle.request()
    elapsed = time.monotonic() - start
    wait_for(lambda: seen and seen[-1] == 199, timeout=5.0, what="the trailing update")
    assert len(calls) <= 2 + elapsed / 0.1
    assert all(b - a >= 0.1 - 1e-3 for a, b in zip(calls, calls[1:], strict=False))
    with pytest.raises(ValueError, match="interval must be positive"):
        Throttle(update, 0.0, lock, lambda: False)


def test_sweep_panel_plots_the_thesis_case_and_a_custom_choice(session):
    panel = session.sweep_panel
    panel.case.value = "Piston 1"
    panel.piston_from.value, panel.piston_to.value, panel.steps.value = 1500.0, 2500.0, 11
    panel.run_button.value = True
    x, px, py, pz, nx, ny, nz = panel.position_chart.data
    _, roll, pitch, yaw, nroll, npitch, nyaw = panel.orientation_chart.data
    np.testing.assert_allclose(x, np.linspace(1500.0, 2500.0, 11))
    tracked = np.column_stack([px, py, pz, np.radians([roll, pitch, yaw]).T])
    newton = np.column_stack([nx, ny, nz, np.radians([nroll, npitch, nyaw]).T])
    for pose, value in zip(tracked, x, strict=True):
        np.testing.assert_allclose(
            closed_form_ik(DEFAULT, pose), [90, 90, 90, value, 2000, 2000], atol=1e-6
        )
    # The largest disagreement shown is the one between the plotted routes.
    gap = np.max(np.linalg.norm(tracked[:, :3] - newton[:, :3], axis=1))
    shown = float(re.search(r"position ([\d.e+-]+) mm", panel.summary.content).group(1))
    assert shown == pytest.approx(gap, rel=1e-2, abs=1e-12)
    assert "followed to the end" in panel.summary.content
    # A custom choice: Motor 2 and Piston 3 together, the others held.
    panel.case.value = "Custom"
    assert panel.custom_folder.visible
    panel.custom[1].value = panel.custom[5].value = True
    panel.motor_from.value, panel.motor_to.value = 80.0, 100.0
    panel.piston_from.value, panel.piston_to.value, panel.steps.value = 1900.0, 2100.0, 5
    panel.run_button.value = True
    assert panel.result.actuators == (1, 5)
    x, px, py, pz, *_ = panel.position_chart.data
    _, roll, pitch, yaw, *_ = panel.orientation_chart.data
    tracked = np.column_stack([px, py, pz, np.radians([roll, pitch, yaw]).T])
    for i, pose in enumerate(tracked):
        expected = [90, 80 + 5 * i, 90, 2000, 2000, 1900 + 50 * i]
        np.testing.assert_allclose(closed_form_ik(DEFAULT, pose), expected, atol=1e-6)
    # The sample slider puts the platform at a sample of the sweep.
    panel.sample.value = 3
    np.testing.assert_allclose(closed_form_ik(DEFAULT, session.pose)[[1, 5]], [95, 2050], atol=1e-6)
    # Into the limits: the tracking stops and says where; the plot ends there.
    panel.case.value = "Motor 1"
    panel.motor_from.value, panel.motor_to.value, panel.steps.value = 60.0, 175.0, 24
    session.reset_position()
    panel.run_button.value = True
    assert "Tracking stopped" in panel.summary.content
    assert "leaves the limits" in panel.summary.content
    px = panel.position_chart.data[1]
    reached = np.isfinite(px)
    k = int(np.argmin(reached))
    assert 0 < k < 24 and not reached[k:].any()
    assert reachability(DEFAULT, panel.result.tracked[k - 1]).ok[0]
    # No actuator ticked: refused with a message, the last result kept.
    panel.case.value = "Custom"
    for box in panel.custom:
        box.value = False
    before = panel.result
    panel.run_button.value = True
    assert panel.result is before
    assert "Invalid sweep: tick at least one actuator" in session.log[-1]


def test_replay_applies_the_file_construction_and_refuses_bad_files(session):
    panel = session.replay_panel
    other = Design(1200.0, 1600.0, 1800.0)
    poses = np.array([other.reset_pose + [10.0 * i, 0, 5.0 * i, 0, 0, 0.01 * i] for i in range(5)])
    rows = sample_rows(np.arange(5) * 0.1, poses, inverse_kinematics(other, poses))
    try:
        assert panel.load("other.ikd", format_ikd(other, rows).encode())
        d = session.design
        assert (d.inner_radius, d.outer_radius, d.stroke) == (1200.0, 1600.0, 1800.0)
        assert [
            session.construction[f].value for f in ("inner_radius", "outer_radius", "stroke")
        ] == [1200.0, 1600.0, 1800.0]
        assert "construction was applied" in panel.info.content
        np.testing.assert_allclose(session.pose, poses[0], atol=1e-12)
        panel.seek(0.25)
        np.testing.assert_allclose(session.pose, poses[2], atol=1e-12)
        np.testing.assert_allclose(closed_form_ik(other, session.pose), rows[2, 7:], atol=1e-9)
    finally:
        session.construction["stroke"].value = 2000.0
        session.construction["outer_radius"].value = 1500.0
        session.construction["inner_radius"].value = 1000.0
    assert session.design == DEFAULT
    # Refused: too large, no samples; the file opened before stays.
    assert not panel.load("huge.ikd", b"#" * (MAX_BYTES + 1))
    assert "File too large" in session.log[-1] and "more than the 50 MB" in session.log[-1]
    header_only = format_ikd(DEFAULT, np.zeros((0, 13))).encode()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpy's "input contained no data"
        assert not panel.load("empty.ikd", header_only)
    assert "holds no samples" in session.log[-1]
    assert panel.name == "other.ikd"
    # Actuator columns that do not match the poses are noted; the poses are replayed.
    wrong = rows.copy()
    wrong[:, 10] += 1.0
    assert panel.load("odd.ikd", format_ikd(DEFAULT, wrong).encode())
    assert "differ from the inverse kinematics" in panel.info.content


def test_playback_stops_the_demonstration_and_pauses_when_the_pose_is_changed(session):
    panel = session.replay_panel
    poses = np.array([DEFAULT.reset_pose + [2.0 * i, 0, 0, 0, 0, 0] for i in range(300)])
    rows = sample_rows(np.arange(300) / 30.0, poses, inverse_kinematics(DEFAULT, poses))
    assert panel.load("long.ikd", format_ikd(DEFAULT, rows).encode())
    session.start_demo()
    panel.play_button.value = True
    assert panel.playing and not session.demo_running
    wait_for(lambda: panel.index > 3, what="playback to advance")
    session.pose_sliders[1].value = 100.0
    assert not panel.playing
    assert "Replay paused (the pose was changed)" in session.log[-1]
    stopped = panel.index
    time.sleep(0.2)
    assert panel.index == stopped and session.pose[1] == 100.0
