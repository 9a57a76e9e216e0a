"""What only a browser shows of the page as a whole: it loads without errors and draws the
mechanism, every mode fits the window, the analysis tabs draw their results, and a copied
link opens the same state in a second page that is a session of its own.  Headless Chromium
driven by Playwright, on the page the browser tests' files share (tests/app/conftest.py);
the views' logic is tested without a browser."""

from __future__ import annotations

from io import BytesIO

import numpy as np
import pytest
import trimesh
from browser import (
    VIEWPORT,
    body,
    drag_right,
    number_box,
    open_page,
    open_tab,
    readout,
    scene_in_sight,
    wait_for,
)
from PIL import Image

from app.views.actuators import ActuatorsView
from app.views.dynamics import DynamicsView
from app.views.workspace import SURFACE_FILE, WorkspaceView
from app.viser_hooks import PAGE_TITLE
from hybridpm import Design
from hybridpm.io.statecode import encode_state


def coloured_pixels(page) -> tuple[int, int]:
    """How many pixels of the 3D view show the mechanism's blue motor legs and how many its
    green plate."""
    shot = page.locator("canvas").first.screenshot()
    pixels = np.asarray(Image.open(BytesIO(shot)).convert("RGB"), dtype=float)
    blue = (pixels[..., 2] > 150) & (pixels[..., 0] < 90)
    green = (pixels[..., 1] > 150) & (pixels[..., 2] < 200) & (pixels[..., 1] > pixels[..., 0] + 20)
    return int(blue.sum()), int(green.sum())


def has_scene_nodes(page, names: list[str]) -> bool:
    """Whether the page's 3D scene holds a node of every name in ``names``."""
    return page.evaluate(
        f"() => {names!r}.every(n => window.__viserMutable.nodeRefFromName[n] !== undefined)"
    )


def test_the_page_loads_without_errors_and_draws_the_mechanism(ui):
    page, session = ui
    assert page.title() == PAGE_TITLE == "hybridpm"  # the browser tab's, not viser's
    names = [
        "/platform",
        "/platform/plate",
        "/base",
        "/ujoints",
        "/legs/parts",
        "/platform/balls",
    ]
    wait_for(lambda: has_scene_nodes(page, names), what="the mechanism's scene nodes")
    with scene_in_sight(page):
        # Until its shaders are compiled, the view shows nothing of the mechanism.
        wait_for(lambda: min(coloured_pixels(page)) > 200, what="the mechanism's parts drawn")
    assert readout(page, "Motor 1") == 90.0 and readout(page, "Piston 3") == 2000.0
    text = body(page)
    assert "Reachable" in text and "Ready: platform at the reset position" in text
    for mode in ("Explore", "Analyse", "Design", "Data", "Help"):
        assert page.get_by_role("tab", name=mode).count() == 1


def test_a_copied_link_opens_the_same_state_in_a_second_page_of_its_own(ui, app, browser):
    page, session = ui
    session.state.set_design(Design(950.0, 1550.0, 2000.0))
    session.state.set_pose([130.0, -60.0, 1750.0, 0.05, -0.08, 0.2])
    session.state.settle()
    open_tab(page, "Analyse", "Dynamics")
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
    # The app unlists the session, then closes it.
    wait_for(
        lambda: key not in app.sessions and opened.closed, what="the closed tab's session to go"
    )
    assert not session.closed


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


def test_the_analysis_tabs_draw_their_results(ui):
    page, session = ui
    open_tab(page, "Analyse", "Workspace")
    workspace = session.view(WorkspaceView)
    workspace.resolution.value = "24"
    page.get_by_role("button", name="Compute workspace").click()
    wait_for(lambda: workspace.result is not None, timeout=60, what="the workspace")
    nodes = ["/workspace/points", "/workspace/surface", "/accuracy/ellipsoid"]
    wait_for(lambda: has_scene_nodes(page, nodes), what="the workspace and ellipsoid nodes")
    # Its surface downloads as the STL of what is drawn.
    with page.expect_download(timeout=20000) as info:
        page.get_by_role("button", name="Save surface (STL)").click()
    assert info.value.suggested_filename == SURFACE_FILE
    stl = trimesh.load(info.value.path(), file_type="stl", process=False)
    assert len(stl.faces) == len(workspace.result.faces) > 0
    # Hidden again, as the shared page's later tests (a picture) expect the mechanism in view.
    page.get_by_role("checkbox", name="Show workspace").uncheck()
    wait_for(lambda: not workspace.show.value, what="the workspace hidden")
    open_tab(page, "Dynamics")
    page.get_by_role("button", name="Compute", exact=True).click()
    wait_for(lambda: session.view(DynamicsView).result is not None, what="the dynamics")
    wait_for(lambda: "Computed" in body(page), what="the results")
    wait_for(lambda: page.locator(".uplot-container canvas").count() >= 2, what="the plots")
    open_tab(page, "Explore", "Actuators")
    panel = session.view(ActuatorsView)
    thumb = (
        page.locator("label", has_text="Piston 2")
        .last.locator("xpath=ancestor::div[contains(@class, 'Flex-root')][1]")
        .locator("[role=slider]")
        .first
    )
    drag_right(page, thumb, 20)
    wait_for(lambda: session.state.actuators[4] > 2010.0, what="Piston 2 to lengthen")
    assert panel.last_refusal == ""
