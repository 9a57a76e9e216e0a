"""The app with a real browser: headless Chromium driven by Playwright.

Each test opens its own page (its own session).  Checks made through the session object
read the server-side state of that page; the others read what the browser shows.
"""

from __future__ import annotations

import math

import numpy as np
from browser import (
    number_box,
    open_page,
    open_tab,
    set_number,
    slider_thumb,
    wait_for,
)
from viser.transforms import SO3

from hybridpm import Design, inverse_kinematics
from hybridpm.io.ikd import format_ikd, parse_ikd
from hybridpm.model.pose import platform_anchors


def readout(page, label: str) -> float:
    """The number shown by a read-only actuator readout ("97.04 deg", "2177.32 mm")."""
    return float(number_box(page, label).input_value().split()[0])


def test_page_loads_without_errors_and_draws_the_mechanism(app, browser):
    errors: list[str] = []
    page, session = open_page(browser, app, errors)
    names = [
        "/platform",
        "/platform/plate",
        "/base",
        "/ujoints",
        "/legs/leg1/rod",
        "/legs/leg2/body",
        "/legs/leg2/rod",
        "/legs/leg6/ball",
    ]
    wait_for(
        lambda: page.evaluate(
            f"() => {names!r}.every(n => window.__viserMutable.nodeRefFromName[n] !== undefined)"
        ),
        what="the mechanism's scene nodes",
    )
    page.wait_for_timeout(1500)
    canvas = page.locator("canvas").first
    png = canvas.screenshot()
    from io import BytesIO

    import trimesh.path.util  # noqa: F401  (trimesh is installed; PIL comes with viser)
    from PIL import Image

    pixels = np.asarray(Image.open(BytesIO(png)).convert("RGB"), dtype=float)
    # The mechanism's coloured parts are on screen: blue motor legs and the green plate.
    blue = (pixels[..., 2] > 150) & (pixels[..., 0] < 90)
    green = (
        (pixels[..., 1] > 150)
        & (pixels[..., 0] < 200)
        & (pixels[..., 2] < 200)
        & (pixels[..., 1] > pixels[..., 0] + 20)
    )
    assert blue.sum() > 200 and green.sum() > 200
    assert readout(page, "Motor 1") == 90.0 and readout(page, "Piston 3") == 2000.0
    assert "Reachable" in page.locator("body").inner_text()
    assert errors == []
    page.close()


def test_slider_values_drive_the_readouts_and_the_scene(app, browser):
    page, session = open_page(browser, app)
    d = session.design
    values = [250.0, -120.0, 1800.0, 5.0, -4.0, 20.0]
    for slider, v in zip(session.pose_sliders, values, strict=True):
        slider.value = v
    pose = np.array(values[:3] + [math.radians(v) for v in values[3:]])
    act = inverse_kinematics(d, pose)
    np.testing.assert_allclose(session.pose, pose)
    shown = np.concatenate([np.degrees(act[:3]), act[3:]])
    assert [h.value.split()[0] for h in session.readouts] == [f"{v:.2f}" for v in shown]
    A = platform_anchors(d.platform_points, pose)
    np.testing.assert_allclose(session.view.platform.position, pose[:3])
    for v, leg in enumerate(session.view.legs):
        # Each leg frame sits at its U-joint with +z along the leg; the ball ends it at A_v
        # and the rod, whatever it starts, ends there too.
        turn = SO3(np.asarray(leg.frame.wxyz))
        np.testing.assert_allclose(leg.frame.position, d.base_points[v])
        np.testing.assert_allclose(
            leg.frame.position + turn.apply(np.asarray(leg.ball.position)), A[v], atol=1e-6
        )
        rod_end = np.asarray(leg.rod.position) + [0, 0, leg.rod.scale[2]]
        np.testing.assert_allclose(leg.frame.position + turn.apply(rod_end), A[v], atol=1e-6)
    # The browser shows the same numbers.
    wait_for(
        lambda: abs(readout(page, "Piston 1") - round(act[3], 2)) < 1e-9,
        what="the piston readout",
    )
    # Out of limits: a leg turns red and the status names the limit.
    session.pose_sliders[2].value = 3500.0
    assert session.view.legs[1].body.color == (220, 38, 38)
    assert session.view.legs[0].body.color != (220, 38, 38) or "Leg 1" in session.status.content
    assert "Piston 1" in session.status.content and "above the maximum" in session.status.content
    page.close()


def test_moving_the_x_slider_in_the_browser_changes_the_pistons(app, browser):
    page, session = open_page(browser, app)
    before = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
    # Drag the thumb of the x slider to the right, as a user would.
    box = slider_thumb(page, "x").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    for dx in range(5, 30, 5):
        page.mouse.move(cx + dx, cy)
    page.mouse.up()
    wait_for(lambda: session.pose[0] > 100.0, what="x to move")
    wait_for(
        lambda: [readout(page, f"Piston {k}") for k in (1, 2, 3)] != before,
        what="new piston readouts",
    )
    after = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
    expected = inverse_kinematics(session.design, session.pose)[3:]
    np.testing.assert_allclose(after, np.round(expected, 2))
    # Typing into the number box works as well.
    set_number(page, "y", 150)
    wait_for(lambda: abs(session.pose[1] - 150.0) < 1e-9, what="y from the number box")
    page.close()


def test_invalid_construction_is_rejected_and_reverted(app, browser):
    page, session = open_page(browser, app)
    open_tab(page, "Construction")
    set_number(page, "Outer radius", 900)
    wait_for(lambda: "outer_radius" in session.construction_message.content, what="the rejection")
    assert session.design.outer_radius == 1500.0
    wait_for(
        lambda: float(number_box(page, "Outer radius").input_value()) == 1500.0,
        what="the old value back",
    )
    assert (
        "outer_radius (900) must be greater than inner_radius (1000)"
        in page.locator("body").inner_text()
    )
    # A valid change is taken, and the stroke rescales the position sliders.
    session.construction["stroke"].value = 1000.0
    assert session.design.stroke == 1000.0 and session.pose_sliders[2].max == 2000.0
    session.construction["inner_radius"].value = 1200.0
    assert session.design.inner_radius == 1200.0
    np.testing.assert_allclose(
        session.actuators, inverse_kinematics(Design(1200, 1500, 1000), session.pose)
    )
    page.close()


def test_two_pages_are_independent_and_closing_frees_a_session(app, browser):
    page_a, a = open_page(browser, app)
    page_b, b = open_page(browser, app)
    assert a is not b
    a.pose_sliders[0].value = 400.0
    a.construction["stroke"].value = 1500.0
    assert b.pose[0] == 0.0 and b.design.stroke == 2000.0
    wait_for(lambda: readout(page_a, "Piston 1") != 2000.0, what="page A to update")
    assert readout(page_b, "Piston 1") == 2000.0
    key = next(k for k, s in app.sessions.items() if s is a)
    page_a.close()
    wait_for(lambda: key not in app.sessions, what="the closed tab's session to go")
    assert a.closed and not b.closed
    page_b.close()


def test_recording_round_trips_through_the_ikd_writer_and_reader(app, browser):
    page, session = open_page(browser, app)
    session.sample_toggle.value = True
    poses = []
    for x in (100.0, 200.0, 300.0):
        session.pose_sliders[0].value = x
        poses.append(session.pose.copy())
    session.sample_toggle.value = False
    session.pose_sliders[0].value = 50.0  # not recorded
    rows = session.recording.rows()
    assert rows.shape == (3, 13) and np.all(np.diff(rows[:, 0]) >= 0)
    np.testing.assert_allclose(
        rows[:, 1:7], [[p[0], p[1], p[2], *np.degrees(p[3:])] for p in poses]
    )
    data = parse_ikd(session.ikd_bytes().decode())
    assert np.array_equal(data.samples, rows)
    assert format_ikd(session.design, data.samples).encode() == session.ikd_bytes()
    page.close()


def test_sample_data_and_save_download_an_ikd_file(app, browser, tmp_path):
    page, session = open_page(browser, app)
    open_tab(page, "File")
    page.get_by_role("checkbox", name="Sample data").check()
    wait_for(lambda: session.sampling, what="sampling to start")
    open_tab(page, "Pose")
    for x in (120, 240, 360):
        set_number(page, "x", x)
        wait_for(lambda x=x: abs(session.pose[0] - x) < 1e-9, what=f"x = {x}")
    open_tab(page, "File")
    with page.expect_download() as info:
        page.get_by_role("button", name="Save").click()
    path = tmp_path / "saved.ikd"
    info.value.save_as(path)
    assert info.value.suggested_filename == "untitled.ikd"
    data = parse_ikd(path.read_text())
    np.testing.assert_allclose(data.samples[:, 1], [120, 240, 360])
    np.testing.assert_allclose(
        data.actuators, inverse_kinematics(session.design, data.poses), atol=1e-9
    )
    assert "Data saved to: untitled.ikd (3 samples)" in page.locator("body").inner_text()
    page.close()


def test_demonstration_moves_the_platform_and_a_double_click_stops_it(app, browser):
    page, session = open_page(browser, app)
    open_tab(page, "Analysis")
    page.get_by_role("checkbox", name="Demonstration").check()
    wait_for(lambda: session.demo_running, what="the demonstration to start")
    start = session.pose.copy()
    wait_for(
        lambda: np.linalg.norm(session.pose[:3] - start[:3]) > 5.0,
        timeout=20,
        what="the platform to move",
    )
    assert session.reach.ok[0]
    wait_for(
        lambda: abs(float(number_box(page, "x").input_value()) - 0.0) > 0.05,
        what="the x slider to follow",
    )
    page.mouse.dblclick(400, 450)  # on the 3D view, left of the control panel
    wait_for(lambda: not session.demo_running, what="the double-click to stop the demonstration")
    wait_for(
        lambda: not page.get_by_role("checkbox", name="Demonstration").is_checked(),
        what="the toggle to clear",
    )
    stopped = session.pose.copy()
    page.wait_for_timeout(500)
    np.testing.assert_array_equal(session.pose, stopped)
    assert "Stop demonstration (double-click)" in page.locator("body").inner_text()
    page.close()


def test_a_change_from_another_thread_during_a_quiet_update_is_not_dropped(app, browser):
    # A background update (demonstration, replay) moves the sliders quietly; a user's
    # change arriving meanwhile must wait for it, not be taken for its echo.
    import threading

    page, session = open_page(browser, app)
    entered, release = threading.Event(), threading.Event()

    def background():
        with session._quietly():
            entered.set()
            release.wait(5)

    worker = threading.Thread(target=background)
    worker.start()
    entered.wait(5)
    user = threading.Thread(target=lambda: setattr(session.pose_sliders[0], "value", 321.0))
    user.start()
    user.join(0.3)
    assert user.is_alive()  # waiting for the session lock, not returned as an echo
    release.set()
    worker.join(5)
    user.join(5)
    assert session.pose[0] == 321.0
    page.close()
