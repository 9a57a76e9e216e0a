"""Make the README's screenshots with the browser-test setup (the app in-process, Debian's
headless Chromium): ``python assets/make_screenshots.py``.

Writes ``assets/screenshots/explore.png`` (a pose set by the sliders) and
``assets/screenshots/workspace.png`` (the computed workspace) at 1400 x 900.  With
``--modes DIR`` it also writes every mode at 1400 x 900 and 1024 x 768 into ``DIR``
(``<mode>-<width>.png``), to look over the layout.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from browser import CHROMIUM, CHROMIUM_ARGS, open_page, wait_for  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

from app.layout import MODES  # noqa: E402
from app.server import HybridApp  # noqa: E402
from app.views.workspace import WorkspaceView  # noqa: E402

OUT = ROOT / "assets" / "screenshots"
POSE = [180.0, -120.0, 1900.0, math.radians(8.0), math.radians(-6.0), math.radians(25.0)]
SIZES = ((1400, 900), (1024, 768))


def shoot(page, path: Path) -> None:
    """Close the notifications, let the scene draw, save the page as ``path``."""
    close = page.locator("button.mantine-Notification-closeButton")
    for _ in range(close.count()):
        close.nth(0).click()
    page.wait_for_timeout(2000)
    page.screenshot(path=str(path))
    print(f"wrote {path}")


def tab(page, name: str) -> None:
    page.get_by_role("tab", name=name, exact=True).first.click()


def readme_shots(page, session) -> None:
    session.state.set_pose(POSE)
    session.state.say("Pose set to (180, -120, 1900) mm, (8, -6, 25) deg")
    tab(page, "Explore")
    tab(page, "Pose")
    shoot(page, OUT / "explore.png")
    tab(page, "Analyse")
    tab(page, "Workspace")
    view = session.view(WorkspaceView)
    page.get_by_role("button", name="Compute workspace", exact=True).click()
    wait_for(lambda: view.job.busy, timeout=10, what="the workspace job to start")
    wait_for(lambda: not view.job.busy, timeout=300, what="the workspace")
    shoot(page, OUT / "workspace.png")


def mode_shots(page, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for width, height in SIZES:
        page.set_viewport_size({"width": width, "height": height})
        for mode in MODES:
            tab(page, mode.title)
            shoot(page, folder / f"{mode.title.lower()}-{width}.png")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", type=Path, metavar="DIR", help="also every mode, both sizes")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    app = HybridApp(port=0)
    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                tempfile.mkdtemp(),
                executable_path=CHROMIUM,
                args=CHROMIUM_ARGS,
                headless=True,
                viewport={"width": SIZES[0][0], "height": SIZES[0][1]},
            )
            page, session = open_page(context, app)
            readme_shots(page, session)
            if args.modes:
                mode_shots(page, args.modes)
            context.close()
    finally:
        app.stop()


if __name__ == "__main__":
    main()
