"""Make ``assets/screenshot.png`` with the browser-test setup: ``python assets/make_screenshot.py``."""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browser import CHROMIUM, CHROMIUM_ARGS, open_page  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

from app.server import HybridApp  # noqa: E402


def main() -> None:
    app = HybridApp(port=0)
    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                tempfile.mkdtemp(),
                executable_path=CHROMIUM,
                args=CHROMIUM_ARGS,
                headless=True,
                viewport={"width": 1400, "height": 860},
            )
            page, session = open_page(context, app)
            for slider, value in zip(
                session.pose_sliders, [180.0, -120.0, 1900.0, 8.0, -6.0, 25.0], strict=True
            ):
                slider.value = value
            session.say("Pose set to (180, -120, 1900) mm, (8, -6, 25) deg")
            assert math.isclose(session.pose[0], 180.0)
            close = page.locator("button.mantine-Notification-closeButton")
            for _ in range(close.count()):
                close.nth(0).click()
            page.wait_for_timeout(2500)
            page.screenshot(path=str(ROOT / "assets" / "screenshot.png"))
            context.close()
    finally:
        app.stop()


if __name__ == "__main__":
    main()
