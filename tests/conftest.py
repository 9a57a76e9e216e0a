"""Shared fixtures: the default design, the app served in-process and headless Chromium."""

from __future__ import annotations

import pytest
from support import DEFAULT

from hybridpm import Design


@pytest.fixture
def design() -> Design:
    return DEFAULT


@pytest.fixture(scope="module")
def app():
    """The app served in-process on a free port, one per test module."""
    from app.server import HybridApp

    server = HybridApp(port=0)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """A headless Chromium (Debian's) driven by Playwright, one per test module."""
    from browser import CHROMIUM, CHROMIUM_ARGS
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=CHROMIUM,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1400, "height": 900},
            accept_downloads=True,
        )
        yield context
        context.close()
