"""Helpers for the app's tests: waiting for a condition, a clock moved by hand and, for the
browser tests, the app in-process and headless Chromium via Playwright."""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
]
#: The page size of the browser tests: a laptop's.  The 3D view is drawn in software here
#: (SwiftShader), continuously, at a cost that grows with the pixels: a larger page slows
#: every test beside it.
VIEWPORT = {"width": 1024, "height": 768}
# Console noise of headless software rendering, not errors of the app.
HARMLESS_CONSOLE = ("WebGL", "GPU stall", "swiftshader", "Automatic fallback to software")


class FakeClock:
    """A monotonic clock the test moves by hand."""

    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def wait_for(
    predicate: Callable[[], object],
    timeout: float = 20.0,
    interval: float = 0.05,
    what: str = "condition",
):
    """Poll ``predicate`` until it is truthy; return its value or fail after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(interval)


#: A page script that keeps the 3D view out of the viewport unless the page's root has the
#: class ``scene-in-sight`` (see :func:`scene_in_sight`).  viser draws the view only while
#: it is in sight (an IntersectionObserver on the view's container, the grandparent of
#: three.js's canvas wrapper), and here it is drawn in software: compiling its shaders
#: costs seconds of CPU per page, drawing it a third of a core with the page still and more
#: than a core while the pose moves, taken from the tests beside it.  Out of sight, the
#: scene is still built from the server's messages; only the drawing waits.
SCENE_OUT_OF_SIGHT = """document.addEventListener("DOMContentLoaded", () => {
  const style = document.createElement("style");
  style.textContent = "html:not(.scene-in-sight) div:has(> div > div > canvas[data-engine])"
    + " { transform: translateX(-100000px); }";
  document.head.appendChild(style);
});"""


@contextmanager
def scene_in_sight(page) -> Iterator[None]:
    """The page's 3D view drawn, for a test that looks at it or clicks it (pages of the
    browser fixture keep it out of sight: :data:`SCENE_OUT_OF_SIGHT`)."""
    page.evaluate("() => document.documentElement.classList.add('scene-in-sight')")
    try:
        yield
    finally:
        page.evaluate("() => document.documentElement.classList.remove('scene-in-sight')")


def open_page(context, app, errors: list[str] | None = None, url: str | None = None):
    """Open the app (``url``, else its own) in a new page; return (page, its session) once
    both are ready."""
    before = set(app.sessions)
    page = context.new_page()
    if errors is not None:
        page.on(
            "console",
            lambda m: (
                errors.append(m.text)
                if m.type == "error" and not any(h in m.text for h in HARMLESS_CONSOLE)
                else None
            ),
        )
        page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(url or app.url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=30000)
    new = wait_for(lambda: set(app.sessions) - before, what="the session of the new page")
    return page, app.sessions[max(new)]


def number_box(page, label: str):
    """The visible number box of the GUI row labelled exactly ``label``."""
    row = page.locator("label", has_text=re.compile(f"^{re.escape(label)}$"))
    container = row.first.locator("xpath=ancestor::div[contains(@class, 'Flex-root')][1]")
    return container.locator("input:not([type=hidden])").first


def slider_thumb(page, label: str):
    """The slider thumb of the GUI row labelled exactly ``label``."""
    row = page.locator("label", has_text=re.compile(f"^{re.escape(label)}$"))
    container = row.first.locator("xpath=ancestor::div[contains(@class, 'Flex-root')][1]")
    return container.locator("[role=slider]").first


def type_keys(box, text: str, delay: float = 150) -> None:
    """Replace the contents of ``box`` by typing ``text`` key by key, ``delay`` ms apart, as
    a person does (every keystroke reaches the server), then press Enter."""
    box.click()
    box.press("ControlOrMeta+a")
    box.press_sequentially(text, delay=delay)
    box.press("Enter")


def set_number(page, label: str, value: float) -> None:
    """Type ``value`` into the number box of row ``label`` and press Enter."""
    type_keys(number_box(page, label), str(value))


def open_tab(page, name: str, *inner: str) -> None:
    """Click the tab ``name``, then the tabs ``inner`` within it, in turn."""
    for tab in (name, *inner):
        page.get_by_role("tab", name=tab).click()


def drag_right(page, handle, pixels: int, moves: int = 5) -> None:
    """Drag ``handle`` (a locator, e.g. a slider thumb) ``pixels`` to the right in
    ``moves`` steps of the mouse, as a hand does."""
    box = handle.bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    for k in range(1, moves + 1):
        page.mouse.move(cx + pixels * k / moves, cy)
    page.mouse.up()


def scene_point(page) -> tuple[float, float]:
    """A point of the 3D view clear of the control panel: a quarter of the way in from its
    left edge, half-way down (page coordinates, for ``page.mouse.click``: a locator's click
    waits for frames to settle, which here can part a double-click's clicks by seconds)."""
    box = page.locator("canvas[data-engine^='three']").first.bounding_box()
    return box["x"] + 0.25 * box["width"], box["y"] + 0.5 * box["height"]


def body(page) -> str:
    """The page's text."""
    return page.locator("body").inner_text()


def readout(page, label: str) -> float | None:
    """The number that the read-only readouts show for ``label`` ("Motor 2", "Piston 3"):
    its entry in the Motors or Pistons line ("90.00, 97.04, 90.00 deg"); None while a new
    page has not filled the line yet."""
    kind, k = label.split()
    entries = number_box(page, kind + "s").input_value().split()
    return float(entries[int(k) - 1].rstrip(",")) if len(entries) >= int(k) else None


def upload(page, file) -> None:
    """Choose ``file`` with the Replay tab's ``Open .ikd`` button: a path, or a Playwright
    file payload ({"name", "mimeType", "buffer"}) for a name no file on disk can have."""
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Open .ikd", exact=True).click()
    chooser.value.set_files(file)
