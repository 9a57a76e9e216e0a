"""A shared server under a bounded load (127.0.0.1, raw websocket clients): every change
shows, to its own client only, while other sessions run their demonstrations."""

from __future__ import annotations

import threading
import warnings

import pytest
from browser import wait_for
from rawclient import AppClient

from app.server import HybridApp
from app.views.readouts import ReadoutsView, values_text
from hybridpm import inverse_kinematics
from hybridpm.model.units import pose_from_display

CLIENTS = 4
CHANGES = 6
DEMOS = 2


@pytest.fixture(scope="module")
def crowd():
    app = HybridApp(port=0)
    clients = [AppClient(app.port) for _ in range(CLIENTS + DEMOS)]
    for c in clients:
        assert c.wait(lambda c: c.value("Text", "Pistons") and ("Slider", "x") in c.uuids, 60)
    # A page shows its readouts while its session is still being built; the app lists the
    # session only once the build is done.
    wait_for(lambda: len(app.sessions) == len(clients), what="every session to be listed")
    yield app, clients
    for c in clients:
        c.close()
    app.stop()


def pistons(x: float, design) -> str:
    """The Pistons readout of the pose at the reset height moved to ``x`` mm."""
    pose = design.reset_pose + pose_from_display([x, 0, 0, 0, 0, 0])
    return values_text(inverse_kinematics(design, pose)[3:], "mm")


def test_every_change_shows_on_its_own_client_while_demonstrations_run(crowd):
    app, clients = crowd
    users, demos = clients[:CLIENTS], clients[CLIENTS:]
    for c in demos:
        c.set("Checkbox", "Demonstration", True)
    design = next(iter(app.sessions.values())).state.design
    wait_for(
        lambda: sum(s.state.demo_running for s in app.sessions.values()) == DEMOS,
        what="the demonstrations to start",
    )
    failures: list[str] = []

    def user(k: int, client: AppClient) -> None:
        # Each user's own x values, so a readout meant for another would be seen.
        for i in range(CHANGES):
            x = float(-300 + 97 * k + 7 * i)
            expected = pistons(x, design)
            client.set("Slider", "x", x)
            if not client.wait(lambda c, e=expected: c.value("Text", "Pistons") == e, 20):
                failures.append(f"client {k}: change {i} to x = {x} never showed")
                return

    threads = [threading.Thread(target=user, args=(k, c)) for k, c in enumerate(users)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert failures == []
    # The demonstrations kept running, each in its own session.
    running = [s for s in app.sessions.values() if s.state.demo_running]
    assert len(running) == DEMOS
    final = sorted(round(float(s.state.pose[0]), 6) for s in app.sessions.values())
    for k in range(CLIENTS):
        assert float(-300 + 97 * k + 7 * (CHANGES - 1)) in final
    rows = [c.value("Text", "Pistons") for c in users]
    assert len(set(rows)) == CLIENTS  # no readout leaked from one session to another


def test_an_update_of_a_closed_tab_is_dropped_without_a_warning():
    # A demonstration frame or a job's result can be on its way when the tab closes:
    # viser has dropped the connection before the app closes the session.
    app = HybridApp(port=0)
    try:
        client = AppClient(app.port)
        assert client.wait(lambda c: c.value("Text", "Pistons"), 60)
        wait_for(lambda: app.sessions, what="the session to be listed")
        (session,) = app.sessions.values()
        readouts = session.view(ReadoutsView)
        client.close()
        wait_for(lambda: session.closed, what="the session to close")
        with warnings.catch_warnings(record=True) as caught:  # the filters as they are
            readouts.status.content = "an update on its way"
        assert [str(w.message) for w in caught] == []
    finally:
        app.stop()
