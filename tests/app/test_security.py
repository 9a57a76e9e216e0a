"""What the server lets in: the Host and Origin checks, the token, the security headers of
every answer, the session cap and the upload bounds (raw HTTP and websocket clients)."""

from __future__ import annotations

import base64
import hashlib
import http.client
import re
import time
from types import SimpleNamespace

import pytest
from browser import wait_for
from rawclient import open_client
from websockets.exceptions import InvalidStatus

from app.server import HybridApp
from app.viser_hooks import CLIENT_SCRIPT, TOKEN_COOKIE, UploadGuard


def get(app, path="/", headers=None):
    conn = http.client.HTTPConnection("127.0.0.1", app.port, timeout=10)
    conn.request("GET", path, headers=headers or {})
    response = conn.getresponse()
    return response, response.read()


def websocket(app, origin="same", headers=None):
    """Open viser's websocket as a raw client would; raises InvalidStatus when refused."""
    return open_client(app.port, origin=origin, headers=headers)


@pytest.fixture(scope="module")
def open_app():
    server = HybridApp(port=0, max_sessions=2)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def token_app():
    server = HybridApp(port=0, token="s3cret-token")
    yield server
    server.stop()


def test_every_answer_carries_the_security_headers_and_the_policy_allows_only_the_pages_scripts(
    open_app,
):
    response, body = get(open_app)
    assert response.status == 200
    policy = response.getheader("Content-Security-Policy")
    assert response.getheader("X-Frame-Options") == "DENY"
    assert "frame-ancestors 'none'" in policy and "object-src 'none'" in policy
    assert "'unsafe-inline'" not in policy.split("script-src", 1)[1].split(";")[0]
    html = body.decode()
    scripts = re.findall(r"<script[^>]*>(.*?)</script>", html, re.S)
    assert CLIENT_SCRIPT in scripts
    for script in scripts:  # every inline script of the page is allowed by its hash
        digest = base64.b64encode(hashlib.sha256(script.encode()).digest()).decode()
        assert f"'sha256-{digest}'" in policy
    other, _ = get(open_app, "/no-such-file.js")
    assert other.status == 404 and other.getheader("X-Frame-Options") == "DENY"


def test_a_host_name_other_than_the_servers_is_refused(open_app):
    response, body = get(open_app, headers={"Host": f"evil.example:{open_app.port}"})
    assert response.status == 403 and b"answers only to its own address" in body
    assert get(open_app, headers={"Host": f"localhost:{open_app.port}"})[0].status == 200


def test_a_websocket_from_another_origin_is_refused_and_the_pages_own_is_accepted(open_app):
    with pytest.raises(InvalidStatus) as refused:
        websocket(open_app, origin="http://evil.example")
    assert refused.value.response.status_code == 403
    before = len(open_app.sessions)
    with websocket(open_app, origin=f"http://127.0.0.1:{open_app.port}") as ws:
        wait_for(lambda: len(open_app.sessions) > before, what="the new session")
        ws.close()
    wait_for(lambda: len(open_app.sessions) == before, what="the session to go")


def test_with_a_token_nothing_opens_without_it(token_app):
    assert get(token_app)[0].status == 403
    assert get(token_app, "/?token=wrong")[0].status == 403
    response, _ = get(token_app, "/?token=s3cret-token")
    assert response.status == 200
    cookie = response.getheader("Set-Cookie")
    assert cookie.startswith(f"{TOKEN_COOKIE}=s3cret-token") and "HttpOnly" in cookie
    assert "SameSite=Strict" in cookie
    assert token_app.url.endswith("/?token=s3cret-token")
    with pytest.raises(InvalidStatus):
        websocket(token_app, origin=f"http://127.0.0.1:{token_app.port}")
    with websocket(
        token_app,
        origin=f"http://127.0.0.1:{token_app.port}",
        headers={"Cookie": f"{TOKEN_COOKIE}=s3cret-token"},
    ):
        wait_for(lambda: token_app.sessions, what="the session with the token")


def test_beyond_the_session_cap_a_tab_gets_a_page_saying_so(open_app):
    sockets = [websocket(open_app, origin=f"http://127.0.0.1:{open_app.port}") for _ in range(3)]
    try:
        wait_for(lambda: open_app.refused >= 1, what="the third tab refused")
        wait_for(lambda: len(open_app.sessions) == 2, what="the two sessions admitted")
        time.sleep(0.2)
        assert len(open_app.sessions) == 2 and open_app.refused == 1
    finally:
        for ws in sockets:
            ws.close()
    wait_for(lambda: not open_app.sessions, what="the sessions to go")


def _start(size: int, name: str = "big.ikd"):
    return SimpleNamespace(size_bytes=size, filename=name)


def test_uploads_are_refused_by_their_declared_size_and_bounded_in_flight():
    guard = UploadGuard(max_bytes=100, max_per_client=150, max_total=250)
    api = SimpleNamespace(_current_file_upload_states={})
    assert guard.admit(api, 1, _start(100)) is None
    assert "more than the 0 MB accepted" in guard.admit(api, 1, _start(101))
    api._current_file_upload_states["a"] = {"client_id": 1, "total_bytes": 100}
    assert "still under way" in guard.admit(api, 1, _start(60))
    assert guard.admit(api, 1, _start(50)) is None


def test_a_refused_upload_is_told_to_its_session(open_app):
    with websocket(open_app, origin=f"http://127.0.0.1:{open_app.port}"):
        wait_for(lambda: open_app.sessions, what="a session")
        (client_id, session), *_ = open_app.sessions.items()
        open_app._upload_refused(
            client_id, "huge.ikd", "huge.ikd has 200.0 MB, more than the 50 MB accepted"
        )
        assert "File not opened: huge.ikd has 200.0 MB" in session.state.log[-1]
        time.sleep(0.05)
