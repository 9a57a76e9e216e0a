"""What only a browser shows: the page and its 3D scene, sliders dragged and boxes typed into
key by key, downloads, uploads, the demonstration stopped by a double-click, one session per
tab.  Headless Chromium driven by Playwright; the views' logic is tested without a browser."""

from __future__ import annotations

from io import BytesIO

import numpy as np
import pytest
from browser import number_box, open_page, open_tab, slider_thumb, type_keys, wait_for
from PIL import Image
from support import DEFAULT

from app.views.actuators import ActuatorsView
from app.views.dynamics import DynamicsView
from app.views.file import FileView
from app.views.workspace import WorkspaceView
from hybridpm import inverse_kinematics
from hybridpm.io.ikd import IKDError, format_ikd, parse_ikd, read_ikd, sample_rows


@pytest.fixture(scope="module")
def shared(app, browser):
    """One page for the tests of one session (opening a page costs seconds here), with the
    console errors it logs."""
    errors: list[str] = []
    page, session = open_page(browser, app, errors)
    yield page, session, errors
    page.close()


@pytest.fixture
def ui(shared):
    """The shared page at the reset position, in the Explore mode, nothing playing."""
    page, session, errors = shared
    state = session.state
    state.stop_demo()
    state.pause()
    if state.design != DEFAULT:
        state.set_design(DEFAULT)
    state.reset_position()
    open_tab(page, "Explore")
    open_tab(page, "Pose")
    yield page, session
    assert errors == []


def readout(page, label: str) -> float:
    """The number shown by a read-only actuator readout ("97.04 deg", "2177.32 mm")."""
    return float(number_box(page, label).input_value().split()[0])


def body(page) -> str:
    return page.locator("body").inner_text()


def test_the_page_loads_without_errors_and_draws_the_mechanism(ui):
    page, session = ui
    names = [
        "/platform",
        "/platform/plate",
        "/base",
        "/ujoints",
        "/legs/rods",
        "/legs/balls",
    ]
    wait_for(
        lambda: page.evaluate(
            f"() => {names!r}.every(n => window.__viserMutable.nodeRefFromName[n] !== undefined)"
        ),
        what="the mechanism's scene nodes",
    )
    page.wait_for_timeout(1500)
    pixels = np.asarray(
        Image.open(BytesIO(page.locator("canvas").first.screenshot())).convert("RGB"), dtype=float
    )
    # The mechanism's coloured parts are on screen: blue motor legs and the green plate.
    blue = (pixels[..., 2] > 150) & (pixels[..., 0] < 90)
    green = (pixels[..., 1] > 150) & (pixels[..., 2] < 200) & (pixels[..., 1] > pixels[..., 0] + 20)
    assert blue.sum() > 200 and green.sum() > 200
    assert readout(page, "Motor 1") == 90.0 and readout(page, "Piston 3") == 2000.0
    text = body(page)
    assert "Reachable" in text and "Ready: platform at the reset position" in text
    for mode in ("Explore", "Analyse", "Design", "Data", "Help"):
        assert page.get_by_role("tab", name=mode).count() == 1


def test_dragging_a_slider_and_typing_key_by_key_move_the_platform(ui):
    page, session = ui
    before = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
    box = slider_thumb(page, "x").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    for dx in range(5, 30, 5):
        page.mouse.move(cx + dx, cy)
    page.mouse.up()
    wait_for(lambda: session.state.pose[0] > 100.0, what="x to move")
    wait_for(
        lambda: [readout(page, f"Piston {k}") for k in (1, 2, 3)] != before, what="new readouts"
    )
    after = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
    np.testing.assert_allclose(
        after, np.round(inverse_kinematics(DEFAULT, session.state.pose)[3:], 2)
    )
    # A construction box typed into at a human pace: only the finished value is applied.
    open_tab(page, "Construction")
    log_before = len(session.state.log)
    type_keys(number_box(page, "Outer radius"), "1200")
    wait_for(lambda: session.state.design.outer_radius == 1200.0, what="the typed outer radius")
    page.wait_for_timeout(800)
    assert session.state.design.outer_radius == 1200.0
    assert float(number_box(page, "Outer radius").input_value()) == 1200.0
    new_lines = list(session.state.log)[log_before:]
    assert not any("Invalid construction" in line for line in new_lines)
    assert [line for line in new_lines if "Outer radius changed" in line][-1].endswith("1200 mm")
    # A refused value comes back to the old one and the page says why.
    type_keys(number_box(page, "Outer radius"), "900")
    wait_for(
        lambda: "outer_radius (900) must be greater than inner_radius (1000)" in body(page),
        what="the refusal",
    )
    wait_for(
        lambda: float(number_box(page, "Outer radius").input_value()) == 1200.0,
        what="the old value back",
    )


def test_sample_data_and_save_download_an_ikd_file(ui, tmp_path):
    page, session = ui
    session.state.clear_recording()
    open_tab(page, "Data")
    page.get_by_role("checkbox", name="Sample data").check()
    wait_for(lambda: session.state.sampling, what="sampling to start")
    for x in (120.0, 240.0, 360.0):
        session.state.set_pose(DEFAULT.reset_pose + [x, 0, 0, 0, 0, 0])
    with page.expect_download() as info:
        page.get_by_role("button", name="Save").click()
    path = tmp_path / "saved.ikd"
    info.value.save_as(path)
    assert info.value.suggested_filename == "untitled.ikd"
    data = parse_ikd(path.read_text())
    np.testing.assert_allclose(data.samples[:, 1], [120, 240, 360])
    wait_for(lambda: "Data saved to: untitled.ikd (3 samples)" in body(page), what="the log line")
    assert session.view(FileView).sample_count.value == 3
    page.get_by_role("checkbox", name="Sample data").uncheck()


def upload(page, path) -> None:
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Open .ikd").click()
    chooser.value.set_files(str(path))


def test_an_uploaded_recording_replays_and_a_malformed_one_is_refused(ui, tmp_path):
    page, session = ui
    open_tab(page, "Data")
    open_tab(page, "Replay")
    poses = np.array(
        [DEFAULT.reset_pose + [20.0 * i, -10.0 * i, 0, 0, 0, 0.01 * i] for i in range(8)]
    )
    rows = sample_rows(np.arange(8) * 0.05, poses, inverse_kinematics(DEFAULT, poses))
    bad = tmp_path / "broken.ikd"
    bad.write_text(format_ikd(DEFAULT, rows) + "0.5 0 abc 2000 0 0 0 90 90 90 2000 2000 2000\n")
    try:
        read_ikd(bad)
    except IKDError as exc:
        expected = f"broken.ikd: line {exc.line}: {exc.reason}"
    upload(page, bad)
    wait_for(lambda: expected in body(page), what="the error with its line and reason")
    assert session.state.replay is None
    good = tmp_path / "recorded.ikd"
    good.write_text(format_ikd(DEFAULT, rows))
    upload(page, good)
    wait_for(lambda: "recorded.ikd" in body(page) and "8 samples" in body(page), what="opened")
    page.get_by_role("button", name="Play").click()
    wait_for(
        lambda: any("Replay of recorded.ikd finished" in line for line in session.state.log),
        what="the end",
    )
    np.testing.assert_allclose(session.state.pose, poses[-1], atol=1e-12)
    wait_for(
        lambda: abs(float(number_box(page, "Time (s)").input_value()) - 0.35) < 0.006,
        what="time slider",
    )


def test_two_pages_are_independent_and_closing_frees_a_session(app, browser):
    page_a, a = open_page(browser, app)
    page_b, b = open_page(browser, app)
    assert a is not b
    a.state.set_pose(DEFAULT.reset_pose + [400.0, 0, 0, 0, 0, 0])
    a.state.change_construction("stroke", 1500.0)
    assert b.state.pose[0] == 0.0 and b.state.design.stroke == 2000.0
    wait_for(lambda: readout(page_a, "Piston 1") != 2000.0, what="page A to update")
    assert readout(page_b, "Piston 1") == 2000.0
    key = next(k for k, s in app.sessions.items() if s is a)
    page_a.close()
    wait_for(lambda: key not in app.sessions, what="the closed tab's session to go")
    assert a.closed and not b.closed
    page_b.close()


def test_the_demonstration_moves_the_platform_and_a_double_click_stops_it(ui):
    page, session = ui
    page.get_by_role("checkbox", name="Demonstration").check()
    wait_for(lambda: session.state.demo_running, what="the demonstration to start")
    wait_for(
        lambda: np.linalg.norm(session.state.pose[:3] - DEFAULT.reset_pose[:3]) > 5.0,
        what="the platform to move",
    )
    wait_for(
        lambda: abs(float(number_box(page, "x").input_value())) > 0.05,
        what="the x slider to follow",
    )
    # A double-click on the 3D view, left of the control panel; its two clicks a little
    # apart, as the browser throttles what it sends.
    page.mouse.click(400, 450)
    page.wait_for_timeout(250)
    page.mouse.click(400, 450)
    wait_for(lambda: not session.state.demo_running, what="the double-click to stop it")
    wait_for(
        lambda: not page.get_by_role("checkbox", name="Demonstration").is_checked(), what="the box"
    )
    stopped = session.state.pose.copy()
    page.wait_for_timeout(400)
    np.testing.assert_array_equal(session.state.pose, stopped)
    assert "Stop demonstration (double-click)" in body(page)


def test_the_analysis_tabs_draw_their_results(ui):
    page, session = ui
    open_tab(page, "Analyse")
    workspace = session.view(WorkspaceView)
    workspace.resolution.value = "24"
    page.get_by_role("button", name="Compute workspace").click()
    wait_for(lambda: workspace.result is not None, timeout=60, what="the workspace")
    nodes = ["/workspace/points", "/workspace/surface", "/accuracy/ellipsoid"]
    wait_for(
        lambda: page.evaluate(
            f"() => {nodes!r}.every(n => window.__viserMutable.nodeRefFromName[n] !== undefined)"
        ),
        what="the workspace and ellipsoid nodes",
    )
    open_tab(page, "Dynamics")
    page.get_by_role("button", name="Compute").click()
    wait_for(lambda: session.view(DynamicsView).result is not None, what="the dynamics")
    wait_for(lambda: "Computed" in body(page), what="the results")
    wait_for(lambda: page.locator(".uplot-container canvas").count() >= 2, what="the plots")
    open_tab(page, "Explore")
    open_tab(page, "Actuators")
    panel = session.view(ActuatorsView)
    box = (
        page.locator("label", has_text="Piston 2")
        .last.locator("xpath=ancestor::div[contains(@class, 'Flex-root')][1]")
        .locator("[role=slider]")
        .first.bounding_box()
    )
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    for dx in range(4, 24, 4):
        page.mouse.move(cx + dx, cy)
    page.mouse.up()
    wait_for(lambda: session.state.actuators[4] > 2010.0, what="Piston 2 to lengthen")
    assert panel.last_refusal == ""
