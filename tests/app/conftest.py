"""Fixtures of the app's tests: a headless session on a viser server without a browser,
and for the browser tests the app served in-process with headless Chromium."""

from __future__ import annotations

import pytest
import viser
from support import DEFAULT

from app.jobs import Scheduler
from app.session import Session
from app.shared import Shared
from app.state.session import SessionState
from app.surface import Surface
from hybridpm.engine import Engine


class Recorded:
    """What a headless surface was asked to show: notifications and downloads."""

    def __init__(self):
        self.notices: list[tuple[str, str, str]] = []
        self.downloads: list[tuple[str, bytes]] = []


@pytest.fixture(scope="module")
def viser_server():
    """A viser server nobody connects to: its GUI and scene stand in for a tab's."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def scheduler():
    s = Scheduler()
    yield s
    s.stop()


@pytest.fixture
def state(scheduler):
    """A headless session state of the thesis design (no GUI), closed at the end."""
    s = SessionState(DEFAULT, scheduler, seed=1)
    yield s
    s.close()


@pytest.fixture
def recorded() -> Recorded:
    return Recorded()


@pytest.fixture
def shared():
    """What a server's sessions share, with a serial engine (no cluster starts); its
    ``made`` lists the engines it started."""
    made: list[Engine] = []

    def serial() -> Engine:
        made.append(Engine(workers=1))
        return made[-1]

    s = Shared(serial)
    s.made = made
    yield s
    s.close()


@pytest.fixture
def make_session(viser_server, scheduler, recorded, shared):
    """Makes sessions drawn on the server's own GUI and scene (no browser), sharing
    ``shared`` as a server's sessions do (``render`` stands in for the browser's render,
    other keywords go to :class:`Session`); all are closed at the end."""
    made: list[Session] = []

    def make(render=None, **options) -> Session:
        surface = Surface(
            viser_server.gui,
            viser_server.scene,
            viser_server.atomic,
            lambda title, text, color: recorded.notices.append((title, text, color)),
            lambda name, data: recorded.downloads.append((name, data)),
            render=render,
        )
        made.append(Session(surface, scheduler, seed=0, shared=shared, **options))
        return made[-1]

    yield make
    for s in made:
        s.close()


@pytest.fixture
def session(make_session):
    """A fresh session drawn on the server's own GUI and scene (no browser)."""
    return make_session()


@pytest.fixture(scope="package")
def app():
    """The app served in-process on a free port, shared by the browser tests' files (one
    xdist group, see tests/conftest.py).  A typed value that would be refused is refused
    1 s after its last key, not 3 s: the tests type a key every 0.15 s (test_binding.py
    tests the patience itself)."""
    from app import binding
    from app.server import HybridApp

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(binding, "PATIENCE", 1.0)
        server = HybridApp(port=0)
        yield server
        server.stop()


@pytest.fixture(scope="package")
def open_session(app, browser):
    """One page of the app for the browser tests' files (opening a page costs seconds of
    CPU here): (page, its session, the console errors it logs)."""
    from browser import open_page

    errors: list[str] = []
    page, session = open_page(browser, app, errors)
    yield page, session, errors
    page.close()


@pytest.fixture
def page_at_rest(open_session):
    """The shared page with its session at the reset position of the default design,
    nothing playing: (page, session); no console error by the end of the test."""
    page, session, errors = open_session
    state = session.state
    state.stop_demo()
    state.pause()
    if state.design != DEFAULT:
        state.set_design(DEFAULT)
    state.reset_position()
    yield page, session
    assert errors == []


@pytest.fixture
def ui(page_at_rest):
    """The shared page at rest (see ``page_at_rest``), in the Explore mode."""
    from browser import open_tab

    open_tab(page_at_rest[0], "Explore", "Pose")
    return page_at_rest


@pytest.fixture(scope="package")
def browser(tmp_path_factory):
    """A headless Chromium (Debian's) driven by Playwright, shared as :func:`app` is."""
    from browser import CHROMIUM, CHROMIUM_ARGS, SCENE_OUT_OF_SIGHT, VIEWPORT
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=CHROMIUM,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport=VIEWPORT,
            accept_downloads=True,
        )
        context.add_init_script(SCENE_OUT_OF_SIGHT)
        yield context
        context.close()
