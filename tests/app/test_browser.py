"""What only a browser shows: the page and its 3D scene, sliders dragged and boxes typed into
key by key, downloads, uploads, the demonstration stopped by a double-click, one session per
tab.  Headless Chromium driven by Playwright; the views' logic is tested without a browser.
One file of about 500 lines: its tests share one page (opening one costs seconds here)."""

from __future__ import annotations

from io import BytesIO

import numpy as np
import pytest
from browser import (
    VIEWPORT,
    number_box,
    open_page,
    open_tab,
    scene_in_sight,
    scene_point,
    slider_thumb,
    type_keys,
    wait_for,
)
from PIL import Image
from support import DEFAULT

from app import viser_hooks
from app.views.actuators import ActuatorsView
from app.views.dynamics import DynamicsView
from app.views.file import FileView
from app.views.workspace import WorkspaceView
from hybridpm import Design, inverse_kinematics
from hybridpm.io.ikd import IKDError, format_ikd, parse_ikd, read_ikd, sample_rows
from hybridpm.io.statecode import encode_state


@pytest.fixture
def ui(page_at_rest):
    """The shared page at rest (see ``page_at_rest``), in the Explore mode."""
    page, session = page_at_rest
    open_tab(page, "Explore")
    open_tab(page, "Pose")
    return page, session


def readout(page, label: str) -> float | None:
    """The number that the read-only readouts show for ``label`` ("Motor 2", "Piston 3"):
    its entry in the Motors or Pistons line ("90.00, 97.04, 90.00 deg"); None while a new
    page has not filled the line yet."""
    kind, k = label.split()
    entries = number_box(page, kind + "s").input_value().split()
    return float(entries[int(k) - 1].rstrip(",")) if len(entries) >= int(k) else None


def body(page) -> str:
    return page.locator("body").inner_text()


def coloured_pixels(page) -> tuple[int, int]:
    """How many pixels of the 3D view show the mechanism's blue motor legs and how many its
    green plate."""
    shot = page.locator("canvas").first.screenshot()
    pixels = np.asarray(Image.open(BytesIO(shot)).convert("RGB"), dtype=float)
    blue = (pixels[..., 2] > 150) & (pixels[..., 0] < 90)
    green = (pixels[..., 1] > 150) & (pixels[..., 2] < 200) & (pixels[..., 1] > pixels[..., 0] + 20)
    return int(blue.sum()), int(green.sum())


def test_the_page_loads_without_errors_and_draws_the_mechanism(ui):
    page, session = ui
    names = [
        "/platform",
        "/platform/plate",
        "/base",
        "/ujoints",
        "/legs/parts",
        "/platform/balls",
    ]
    wait_for(
        lambda: page.evaluate(
            f"() => {names!r}.every(n => window.__viserMutable.nodeRefFromName[n] !== undefined)"
        ),
        what="the mechanism's scene nodes",
    )
    with scene_in_sight(page):
        # Until its shaders are compiled, the view shows nothing of the mechanism.
        wait_for(lambda: min(coloured_pixels(page)) > 200, what="the mechanism's parts drawn")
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

    def readouts_of_the_pose() -> bool:
        # The drag's last moves may still be landing: the readouts follow the state.
        shown = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
        expected = np.round(inverse_kinematics(DEFAULT, session.state.pose)[3:], 2)
        return (
            shown != before
            and None not in shown
            and np.allclose(shown, expected, rtol=0, atol=1e-9)
        )

    wait_for(readouts_of_the_pose, what="the readouts of the pose")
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


def test_a_pose_box_typed_into_with_sampling_on_records_only_the_applied_pose(ui):
    page, session = ui
    state = session.state
    state.clear_recording()
    state.start_sampling()
    try:
        # Typed at a human pace: "1", "15" and "150" are not poses the user asked for.
        type_keys(number_box(page, "z"), "1500")
        wait_for(lambda: state.pose[2] == 1500.0, what="the typed z")
        page.wait_for_timeout(500)
    finally:
        state.stop_sampling()
    assert len(state.recording) >= 1
    assert set(state.recording.rows()[:, 3]) == {1500.0}


def test_a_number_box_refuses_what_is_not_a_plain_number_and_keeps_its_value(ui):
    page, session = ui
    open_tab(page, "Construction")
    box = number_box(page, "Outer radius")
    for text in ("1e308", "1,5", "-1e9"):
        type_keys(box, text)
        wait_for(lambda text=text: f'"{text}" is not a number' in body(page), what="the refusal")
        wait_for(lambda: box.input_value() == "1500", what="the old value back")
        assert session.state.design.outer_radius == 1500.0
    type_keys(box, "1400")
    wait_for(lambda: session.state.design.outer_radius == 1400.0, what="a plain number applied")
    assert "is not a number" not in body(page)


def test_sliders_show_the_pose_after_quick_key_presses_during_a_demonstration(ui):
    page, session = ui
    state = session.state
    state.start_demo()
    page.wait_for_timeout(1000)
    slider_thumb(page, "x").focus()
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    wait_for(lambda: not state.demo_running, what="the presses to stop the demonstration")
    # What the page shows converges to the state, whatever crossed on the way.
    wait_for(
        lambda: abs(float(number_box(page, "x").input_value()) - state.pose[0]) < 0.051,
        timeout=10,
        what="the x box to show the pose",
    )
    # Every press has landed once the pose stays put: none is left for the next test.
    seen = [state.pose.copy()]
    page.wait_for_timeout(300)
    wait_for(
        lambda: np.array_equal(seen[-1], state.pose) or seen.append(state.pose.copy()),
        interval=0.3,
        what="the pose to stay put",
    )


def test_keys_nudge_the_pose_by_the_step_shown_and_start_and_stop_the_demonstration(ui):
    page, session = ui
    state = session.state
    type_keys(number_box(page, "Key step"), "2")
    wait_for(lambda: state.keys.step == (2.0, 1.0), what="the typed key step")
    with scene_in_sight(page):
        page.mouse.click(*scene_point(page))  # the keys are no longer a box's
    for key in ("ArrowRight", "ArrowRight", "ArrowRight", "Shift+ArrowDown", "Control+ArrowLeft"):
        page.keyboard.press(key)
    expected = DEFAULT.reset_pose + [6.0, 0, -2.0, -np.radians(1.0), 0, 0]
    wait_for(lambda: np.allclose(state.pose, expected, atol=1e-12), what="the nudged pose")
    page.keyboard.press(" ")
    wait_for(lambda: state.demo_running, what="Space to start the demonstration")
    page.keyboard.press("Escape")
    wait_for(lambda: not state.demo_running, what="Escape to stop it")
    wait_for(lambda: "Stop demonstration (Escape)" in body(page), what="the log line")


def test_sample_data_and_save_download_an_ikd_file(ui, tmp_path):
    page, session = ui
    session.state.clear_recording()
    open_tab(page, "Data")
    page.get_by_role("checkbox", name="Sample data").check()
    wait_for(lambda: session.state.sampling, what="sampling to start")
    for x in (120.0, 240.0, 360.0):
        session.state.set_pose(DEFAULT.reset_pose + [x, 0, 0, 0, 0, 0])
    with page.expect_download() as info:
        page.get_by_role("button", name="Save", exact=True).click()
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
        page.get_by_role("button", name="Open .ikd", exact=True).click()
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
    page.get_by_role("button", name="Play", exact=True).click()
    wait_for(
        lambda: any("Replay of recorded.ikd finished" in line for line in session.state.log),
        what="the end",
    )
    np.testing.assert_allclose(session.state.pose, poses[-1], atol=1e-12)
    wait_for(
        lambda: abs(float(number_box(page, "Time (s)").input_value()) - 0.35) < 0.006,
        what="time slider",
    )


def test_a_hostile_file_name_is_shown_as_text_and_inline_script_is_blocked(ui, open_session):
    page, session = ui
    errors = open_session[2]
    open_tab(page, "Data")
    open_tab(page, "Replay")
    rows = sample_rows(
        np.zeros(1), DEFAULT.reset_pose[None], inverse_kinematics(DEFAULT, DEFAULT.reset_pose)[None]
    )
    name = '<iframe srcdoc="<script>parent.pwned=1</script>"></iframe>ok.ikd'
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Open .ikd", exact=True).click()
    chooser.value.set_files(
        {"name": name, "mimeType": "text/plain", "buffer": format_ikd(DEFAULT, rows).encode()}
    )
    wait_for(lambda: name in body(page), what="the name, as text")
    assert page.locator("iframe").count() == 0
    # Even markup that got into the page could not run script: the policy forbids inline.
    with page.expect_console_message(lambda m: "Content Security Policy" in m.text):
        page.evaluate(
            """() => document.body.insertAdjacentHTML('beforeend',
            '<iframe srcdoc="<script>parent.pwned=1</script>"></iframe>')"""
        )
    assert page.evaluate("() => window.pwned") is None
    page.evaluate("() => document.querySelectorAll('iframe').forEach(f => f.remove())")
    errors.clear()  # the block, reported on the console, was the point


def test_an_upload_over_the_cap_is_refused_before_the_server_holds_it(ui, app, tmp_path):
    page, session = ui
    open_tab(page, "Data")
    open_tab(page, "Replay")
    huge = tmp_path / "huge.ikd"
    with huge.open("wb") as f:
        f.truncate(60 * 2**20)
    held, before = [], session.state.replay
    upload(page, huge)
    wait_for(
        lambda: (
            held.append(app.uploads.in_flight(viser_hooks._all_transfers(app.uploads)))
            or "huge.ikd has 60.0 MB, more than the 50 MB accepted" in body(page)
        ),
        what="the refusal",
    )
    assert max(held) == 0  # no byte of it was ever buffered
    assert session.state.replay is before


def test_a_copied_link_opens_the_same_state_in_a_second_page_of_its_own(ui, app, browser):
    page, session = ui
    session.state.set_design(Design(950.0, 1550.0, 2000.0))
    session.state.set_pose([130.0, -60.0, 1750.0, 0.05, -0.08, 0.2])
    session.state.settle()
    open_tab(page, "Analyse")
    open_tab(page, "Dynamics")
    code = session.state.design, session.state.pose.copy()
    # The link carries what the page's code box shows: the state's code once it has come.
    shared = encode_state(*code, session.state.tool)
    wait_for(
        lambda: number_box(page, "Share code").input_value() == shared,
        what="the share box with the state's code",
    )
    page.get_by_role("button", name="Copy link", exact=True).click()
    link = wait_for(lambda: page.evaluate("() => window.hybridpmLastLink"), what="the link")
    assert "mode=Analyse" in link and "tab=Dynamics" in link
    other, opened = open_page(browser, app, url=link)
    try:
        assert opened is not session
        wait_for(
            lambda: opened.state.design == code[0] and np.array_equal(opened.state.pose, code[1]),
            what="the shared design and pose",
        )

        def readouts(p) -> list[str]:
            return [number_box(p, n).input_value() for n in ("Motors", "Pistons")]

        # Both pages' (the first page's too may be a moment behind its state).
        wait_for(lambda: readouts(other) == readouts(page), what="the same readouts")
        shown = readouts(page)
        selected = (
            "() => [...document.querySelectorAll('[role=tab][aria-selected=true]')]"
            ".filter(t => t.offsetParent !== null).map(t => t.textContent.trim()).join()"
        )
        wait_for(lambda: other.evaluate(selected) == "Analyse,Dynamics", what="the link's tabs")
        # From here on, each page is a session of its own.
        opened.state.set_pose(code[1] + [-200.0, 0, 0, 0, 0, 0])
        opened.state.change_construction("stroke", 1500.0)
        assert np.array_equal(session.state.pose, code[1]) and session.state.design == code[0]
        wait_for(lambda: readouts(other)[1] != shown[1], what="the second page to update")
        assert readouts(page) == shown
        key = next(k for k, s in app.sessions.items() if s is opened)
    finally:
        other.close()
    wait_for(lambda: key not in app.sessions, what="the closed tab's session to go")
    assert opened.closed and not session.closed


#: For the mode shown: whether every row of tabs is one row, and where the mode's first
#: control (for a mode of text, its title) is, below its tabs in the control panel.
LAYOUT = """(text) => {
  const lists = [...document.querySelectorAll("[role=tablist]")].filter((l) => l.offsetParent);
  const tabsOf = (l) => [...l.children].filter((c) => c.getAttribute("role") === "tab");
  const oneRow = lists.every((l) => tabsOf(l).every((t) => t.offsetTop === tabsOf(l)[0].offsetTop));
  const panel = lists[0].getBoundingClientRect();
  const below = lists[lists.length - 1].getBoundingClientRect().bottom;
  const inPanel = (e) => {
    const r = e.getBoundingClientRect();
    return e.offsetParent && r.width > 0 && r.top >= below && r.left >= panel.left - 1
      && r.right <= panel.right + 1;
  };
  const controls = "input:not([type=hidden]), button, [role=slider], textarea";
  const first = [...document.querySelectorAll(text ? "h1, h2, h3" : controls)].find(inPanel);
  return { oneRow, rows: lists.length, height: window.innerHeight,
           bottom: first ? first.getBoundingClientRect().bottom : Infinity,
           first: first ? first.outerHTML.slice(0, 60) : "none" };
}"""


def mode_layout(page, mode: str) -> dict:
    """:data:`LAYOUT` of ``mode`` once it is shown with its tabs on one row each and its
    first control (or title) drawn."""
    tab = page.get_by_role("tab", name=mode, exact=True).first
    tab.click()

    def shown():
        # The mode's contents may be drawn a moment after its tab is selected.
        found = page.evaluate(LAYOUT, mode == "Help")
        ready = found["oneRow"] and found["first"] != "none"
        return tab.get_attribute("aria-selected") == "true" and ready and found

    return wait_for(shown, what=f"the {mode} mode on one row of tabs, with its first control")


@pytest.mark.parametrize("size", [(1400, 900), (1024, 768)])
def test_every_mode_shows_one_row_of_tabs_and_its_first_control_without_scrolling(ui, size):
    page, session = ui
    page.set_viewport_size({"width": size[0], "height": size[1]})
    try:
        for mode in ("Explore", "Analyse", "Simulate", "Design", "Data", "Help"):
            layout = mode_layout(page, mode)
            assert layout["bottom"] <= layout["height"], (mode, size, layout["first"])
    finally:
        page.set_viewport_size(VIEWPORT)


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
    # apart, as the browser throttles what it sends.  A browser short of CPU may deliver
    # them further apart than a double-click: then, as a person would, double-click again.
    with scene_in_sight(page):
        point = scene_point(page)
        for _ in range(3):
            page.mouse.click(*point)
            page.wait_for_timeout(250)
            page.mouse.click(*point)
            try:
                wait_for(lambda: not session.state.demo_running, timeout=8, what="the double-click")
                break
            except AssertionError:
                continue
    assert not session.state.demo_running, "three double-clicks did not stop the demonstration"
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
    open_tab(page, "Workspace")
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
    # Hidden again, as the shared page's later tests (a picture) expect the mechanism in view.
    page.get_by_role("checkbox", name="Show workspace").uncheck()
    wait_for(lambda: not workspace.show.value, what="the workspace hidden")
    open_tab(page, "Dynamics")
    page.get_by_role("button", name="Compute", exact=True).click()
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
