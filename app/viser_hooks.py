"""Where the app reaches into viser (1.1) for what viser has no option for.

viser serves its page and its websocket from one ``websockets`` server whose request hook
has no access control, and it buffers every part of an upload before the app sees it.
This module, the one place that touches viser's internals, adds:

- :class:`RequestGuard`, wrapped around viser's HTTP and websocket request hook: the Host
  header must name the server (no DNS rebinding), a websocket's Origin must be the page's own
  (or an allowed one: no cross-site websocket hijacking), and with a token every request must
  carry it (``?token=`` once, then an HttpOnly, SameSite=Strict cookie).  Every HTTP answer
  carries a Content-Security-Policy that allows only viser's own inline bootstrap script
  and the app's client script (by their hashes) and forbids framing; the page also gets the
  app's client script (:data:`CLIENT_SCRIPT`).
- :class:`UploadGuard`: an upload is refused by its declared size before any part is
  buffered, and the bytes in flight are bounded per client and in total.
- :func:`svg_from_icon`, an icon cache: viser re-opens its icon archive (about 90,000
  entries) for every icon past the 32 it caches, and again for every tab of a tab group each
  time a tab is added; one session of this app uses more icons than that, so building a tab's
  GUI took over a second.  The archive is now read once per process and each icon once.
- :func:`prop_hints`, the type hints of a handle's properties, built once per class of
  properties: viser builds them for every handle it makes (some 170 per session), about a
  third of the time a tab's session took to build its GUI (250 ms, 180 ms without).
- :func:`cast_assigned`, viser's cast of a value assigned to a handle's property, with the
  same results: viser's own builds its four array type hints anew on every assignment, most
  of the cost of an assignment, and a pose change makes dozens.
- :func:`set_pose_vector`, viser's write of a scene node's position or orientation, with
  the same results: viser's own compares with ``np.allclose``, which costs more than the
  rest of the write, and the platform moves on every pose change.
- :func:`assign`: several array properties of one scene node set as one update message
  (viser sends one message per assigned property, and each costs as much again).
- :func:`send_value`: a GUI value sent to the browser again without being set (see
  :meth:`app.binding.Binder.resend`).
- :func:`quiet_closed_connections`: viser's warning about an update queued on a closed
  connection is silenced (from when a server starts): it is an
  update of a tab's session that was on its way (a demonstration frame, a job's result)
  when the tab closed, between viser dropping the connection and the app closing the
  session (:meth:`app.server.HybridApp._disconnect`); nothing is lost, and a server's
  console would otherwise print it whenever a moving tab is closed.

The two guards are installed per server: :func:`serving` hands them to the next viser server
that starts listening.

Over 400 lines on purpose: every reach into viser's internals is here, so that a new viser
is checked against this one module (and tests/app/test_viser_hooks.py).
"""

from __future__ import annotations

import base64
import contextlib
import functools
import gzip
import hashlib
import hmac
import http
import math
import re
import threading
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import get_type_hints
from urllib.parse import parse_qs, urlsplit

import numpy as np
import numpy.typing as npt
import viser
import viser._assignable_props_api as _props
import viser._gui_api as _gui_api
import viser._gui_handles as _gui_handles
import viser._icons as _icons
import viser._messages as _messages
import viser._scene_api as _scene_api
import viser._scene_handles as _scene_handles
import websockets.asyncio.server as _ws_server
from websockets.datastructures import Headers
from websockets.http11 import Response

from .defaults import LOOPBACK_HOSTS

#: The app's own script, added to the page (keyboard shortcuts and page helpers).
CLIENT_SCRIPT = (Path(__file__).parent / "client.js").read_text(encoding="utf-8")
#: The browser tab's title (viser's page says "Viser").
PAGE_TITLE = "hybridpm"
#: Name of the cookie that carries the token after the first request.
TOKEN_COOKIE = "hybridpm_token"


def _hash(script: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(script.encode()).digest()).decode() + "'"


def _page() -> tuple[bytes, list[str]]:
    """viser's page with the app's title and script added, and the hashes of its inline
    scripts."""
    root = Path(viser.__file__).parent / "client" / "build" / "index.html"
    html = root.read_text(encoding="utf-8")
    scripts = [m.group(1) for m in re.finditer(r"<script[^>]*>(.*?)</script>", html, re.S)]
    html = re.sub(r"<title>.*?</title>", f"<title>{PAGE_TITLE}</title>", html, count=1, flags=re.S)
    html = html.replace("</head>", f"<script>{CLIENT_SCRIPT}</script></head>", 1)
    return html.encode("utf-8"), [_hash(s) for s in [*scripts, CLIENT_SCRIPT]]


def content_security_policy(script_hashes: list[str]) -> str:
    """The policy of every page: scripts only by hash (and what they load, for viser's
    bootstrap inserts its bundle), styles inline (the GUI toolkit sets them), connections to
    this server, no plugins, no framing."""
    return "; ".join(
        [
            "default-src 'self'",
            # MDX (viser's markdown) compiles with new Function; WebAssembly decodes the bundle.
            "script-src "
            + " ".join(script_hashes)
            + " 'strict-dynamic' 'unsafe-eval' 'wasm-unsafe-eval'",
            "style-src 'self' 'unsafe-inline'",
            "img-src 'self' data: blob:",
            "font-src 'self' data:",
            "connect-src 'self' data:",  # the bootstrap fetches its decoder from a data: URL
            "worker-src 'self' blob:",
            "object-src 'none'",
            "base-uri 'none'",
            "frame-ancestors 'none'",
            "form-action 'self'",
        ]
    )


@dataclass
class RequestGuard:
    """Who may open the page and the websocket of one server.

    Parameters
    ----------
    host : str
        The interface the server listens on; on a loopback one, the Host header must be a
        loopback name.
    token : str or None
        The secret every request must carry; None for none (loopback only, see
        :func:`app.main.serve`).
    allowed_origins : set of str
        Origins (``scheme://host:port``) allowed besides the page's own.
    """

    host: str
    token: str | None = None
    allowed_origins: frozenset = frozenset()
    _page: bytes = field(init=False, repr=False)
    _page_gzip: bytes = field(init=False, repr=False)
    _policy: str = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._page, hashes = _page()
        self._page_gzip = gzip.compress(self._page)
        self._policy = content_security_policy(hashes)
        self.allowed_origins = frozenset(o.rstrip("/").lower() for o in self.allowed_origins)

    # ------------------------------------------------------------------ checks
    def refusal(self, request) -> str | None:
        """Why ``request`` is refused, None when it may go on."""
        headers = request.headers
        host = headers.get("Host", "")
        if self.host in LOOPBACK_HOSTS and _hostname(host) not in LOOPBACK_HOSTS:
            return f"this server answers only to its own address, not {host!r}"
        if headers.get("Upgrade", "").lower() == "websocket":
            origin = headers.get("Origin")
            if origin is not None and not self._same_origin(origin, host):
                return f"connections from {origin!r} are not allowed"
        if self.token is not None and not self._has_token(request):
            return "a valid token is required: open the address printed when the server started"
        return None

    def _same_origin(self, origin: str, host: str) -> bool:
        origin = origin.rstrip("/").lower()
        return origin in self.allowed_origins or origin in (
            f"http://{host}".lower(),
            f"https://{host}".lower(),
        )

    def _has_token(self, request) -> bool:
        given = parse_qs(urlsplit(request.path).query).get("token", [None])[0]
        if given is None:
            given = _cookie(request.headers.get("Cookie", ""), TOKEN_COOKIE)
        return given is not None and hmac.compare_digest(given.encode(), self.token.encode())

    # ------------------------------------------------------------------ answers
    def wrap(self, process_request: Callable) -> Callable:
        """viser's request hook with the checks and the headers of this guard."""

        def process(connection, request):
            why = self.refusal(request)
            if why is not None:
                return self._answer(
                    http.HTTPStatus.FORBIDDEN, why.encode(), "text/plain; charset=utf-8"
                )
            if request.headers.get("Upgrade", "").lower() == "websocket":
                return None
            path = urlsplit(request.path).path
            if path in ("/", "/index.html"):
                gz = "gzip" in request.headers.get("Accept-Encoding", "")
                response = self._answer(
                    http.HTTPStatus.OK,
                    self._page_gzip if gz else self._page,
                    "text/html; charset=utf-8",
                    {"Content-Encoding": "gzip" if gz else "identity", "Cache-Control": "no-store"},
                )
            else:
                response = process_request(connection, request)
                if response is None:
                    return None
                self._secure(response.headers)
            if self.token is not None and "token=" in request.path:
                response.headers["Set-Cookie"] = (
                    f"{TOKEN_COOKIE}={self.token}; HttpOnly; SameSite=Strict; Path=/"
                )
            return response

        return process

    def _answer(self, status, body: bytes, mime: str, extra: dict | None = None) -> Response:
        headers = Headers({"Content-Type": mime, "Content-Length": str(len(body)), **(extra or {})})
        self._secure(headers)
        return Response(status.value, status.phrase, headers, body)

    def _secure(self, headers: Headers) -> None:
        headers["Content-Security-Policy"] = self._policy
        headers["X-Frame-Options"] = "DENY"
        headers["X-Content-Type-Options"] = "nosniff"
        headers["Referrer-Policy"] = "no-referrer"


def _hostname(host_header: str) -> str:
    """The host name of a Host header (without the port; IPv6 in brackets kept)."""
    if host_header.startswith("["):
        return host_header.split("]")[0] + "]"
    return host_header.rsplit(":", 1)[0].lower()


def _cookie(header: str, name: str) -> str | None:
    for part in header.split(";"):
        key, _, value = part.strip().partition("=")
        if key == name:
            return value
    return None


# ---------------------------------------------------------------------- uploads


@dataclass
class UploadGuard:
    """Bounds on uploads: a file's declared size, and the bytes in flight per client and
    in total.  ``refused(client_id, filename, reason)`` is told of every refusal."""

    max_bytes: int
    max_per_client: int
    max_total: int
    refused: Callable[[int, str, str], None] = lambda client_id, name, why: None
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def in_flight(self, states: dict, client_id: int | None = None) -> int:
        """Declared bytes of the transfers under way (of one client, or of all)."""
        return sum(
            s["total_bytes"]
            for s in states.values()
            if client_id is None or s["client_id"] == client_id
        )

    def admit(self, gui_api, client_id: int, message) -> str | None:
        """Why the upload ``message`` announces is refused (None when it may start)."""
        size = int(message.size_bytes)
        mb = 2**20
        if size > self.max_bytes:
            return (
                f"{message.filename} has {size / mb:.1f} MB, more than the "
                f"{self.max_bytes // mb} MB accepted; nothing was opened"
            )
        with self._lock:
            if self.in_flight(gui_api._current_file_upload_states) + size > self.max_per_client:
                return "another upload of this page is still under way; wait for it to finish"
            if self.in_flight(_all_transfers(self)) + size > self.max_total:
                return "the server is busy with other uploads; try again in a moment"
        return None


def _all_transfers(guard: UploadGuard) -> dict:
    """The transfers under way on every client that ``guard`` watches."""
    out = {}
    for api, g in list(_UPLOADS.values()):
        if g is guard:
            out.update(api._current_file_upload_states)
    return out


# ---------------------------------------------------------------------- installation

_lock = threading.Lock()
_next: tuple[RequestGuard, UploadGuard] | None = None
_serve = _ws_server.serve
_start = _gui_api.GuiApi._handle_file_transfer_start
#: The GUI API of each guarded client and its upload guard, by id of the API.
_UPLOADS: dict[int, tuple[object, UploadGuard]] = {}


def _guarded_serve(handler, host, port, *args, process_request=None, **kwargs):
    guards = _next
    if guards is not None and process_request is not None:
        process_request = guards[0].wrap(process_request)
    return _serve(handler, host, port, *args, process_request=process_request, **kwargs)


def _guarded_start(self, client_id, message):
    entry = _UPLOADS.get(id(self))
    if entry is not None:
        guard = entry[1]
        why = guard.admit(self, client_id, message)
        if why is not None:
            guard.refused(client_id, message.filename, why)
            return None
    return _start(self, client_id, message)


@functools.cache
def _icon_archive() -> zipfile.ZipFile:
    return zipfile.ZipFile(_icons.ICONS_DIR / "tabler-icons.zip")


_icon_lock = threading.Lock()


@functools.cache
def svg_from_icon(icon_name: str) -> str:
    """The SVG text of one of viser's icons (read once per process)."""
    with _icon_lock:  # one archive handle: its reads must not interleave
        return _icon_archive().read(f"{icon_name}.svg").decode("utf-8")


@functools.cache
def _hints_of(props_type: type) -> dict:
    return get_type_hints(props_type)


def prop_hints(self) -> dict:
    """viser's ``_prop_hints`` of a handle (its properties' type hints, which viser only
    reads), shared by every handle of the same class of properties."""
    return _hints_of(type(self._impl.props))


_cached_hints = functools.cached_property(prop_hints)
_cached_hints.__set_name__(_props.AssignablePropsBase, "_prop_hints")

_cast = _props.AssignablePropsBase._cast_value_recursive
_ARRAY_HINTS = {npt.NDArray[t]: t for t in (np.float16, np.float32, np.float64)}
_COLOR_HINT = npt.NDArray[np.uint8]


def cast_assigned(self, hint, value, prop_name: str):
    """What viser's ``_cast_value_recursive`` makes of ``value`` assigned to ``prop_name``
    (type hint ``hint``), with the hints built once."""
    try:
        dtype = _ARRAY_HINTS.get(hint)
    except TypeError:  # an unhashable hint: viser's own path
        return _cast(self, hint, value, prop_name)
    if dtype is not None:
        return np.asarray(value).astype(dtype)
    if hint == _COLOR_HINT and "color" in prop_name:
        return _props.colors_to_uint8(value)
    if isinstance(value, tuple):  # viser's own path, which casts each element
        return _cast(self, hint, value, prop_name)
    return value


_set_pose = _scene_handles._set_pose_vector
#: ``np.allclose``'s default tolerances, which viser's pose writes use.
_RTOL, _ATOL = 1e-5, 1e-8


def set_pose_vector(current, value, length: int, queue, make_message) -> None:
    """What viser's ``_set_pose_vector`` does with a node's new position or orientation
    ``value``: cast, skipped when ``np.allclose`` to ``current``, else written into
    ``current`` and queued; the comparison done on the few floats directly."""
    cast = _scene_api.cast_vector(value, length)
    if all(
        a == b or (math.isfinite(b) and abs(a - b) <= _ATOL + _RTOL * abs(b))
        for a, b in zip(cast, current.tolist(), strict=True)
    ):
        return
    current[:] = cast
    queue(make_message(cast))


def assign(handle, **values) -> None:
    """Set array properties of the scene node ``handle`` (``name=array``, arrays only) as
    viser's own assignment does (cast, unchanged values skipped, stored in place), sending
    those that changed in one update message."""
    impl = handle._impl
    if impl.removed:
        raise RuntimeError(f"Cannot assign to a removed {type(handle).__name__}.")
    hints = handle._prop_hints
    updates = {}
    for name, value in values.items():
        current = getattr(impl.props, name)
        value = cast_assigned(handle, hints[name], value, name)
        if not isinstance(value, np.ndarray):
            raise TypeError(f"{name} must be given as an array")
        if isinstance(current, np.ndarray):
            value = value.astype(current.dtype, copy=False)
            if np.array_equal(current, value):
                continue
        if isinstance(current, np.ndarray) and value.shape == current.shape:
            current[:] = value
        else:
            setattr(impl.props, name, value.copy())
        updates[name] = value.copy()  # the wire's own snapshot, as viser queues
    if updates:
        impl.api._queue_scene_message(_messages.SceneNodeUpdateMessage(impl.name, updates))
        for name in updates:
            handle._on_prop_assigned(name)


_ws_server.serve = _guarded_serve
_props.AssignablePropsBase._cast_value_recursive = cast_assigned
_props.AssignablePropsBase._prop_hints = _cached_hints
_scene_handles._set_pose_vector = set_pose_vector
_gui_api.GuiApi._handle_file_transfer_start = _guarded_start
_gui_api.svg_from_icon = _gui_handles.svg_from_icon = svg_from_icon


def send_value(handle) -> None:
    """Send the value a GUI input ``handle`` holds to its browser again, even unchanged,
    without setting it (viser's setter sends only a changed value)."""
    impl = handle._impl
    impl.gui_api._websock_interface.queue_message(
        _messages.GuiUpdateMessage(impl.uuid, {"value": impl.value})
    )


def quiet_closed_connections() -> None:
    """Silence viser's warning about updates queued on a closed connection (see above)."""
    warnings.filterwarnings(
        "ignore", message=r"Queued a \w+ on a closed connection", category=UserWarning
    )


@contextlib.contextmanager
def serving(requests: RequestGuard, uploads: UploadGuard):
    """Guard the viser server started inside this context (one at a time)."""
    global _next
    with _lock:
        _next = (requests, uploads)
        try:
            yield
        finally:
            _next = None


def guard_uploads(client, uploads: UploadGuard) -> None:
    """Apply ``uploads`` to the uploads of one client (a viser ClientHandle)."""
    _UPLOADS[id(client.gui)] = (client.gui, uploads)


def forget_client(client) -> None:
    """Drop a disconnected client from the upload bookkeeping."""
    _UPLOADS.pop(id(client.gui), None)
