"""The viser server: one :class:`~app.session.Session` per browser tab, behind the guards of
:mod:`app.viser_hooks`."""

from __future__ import annotations

import threading
import warnings

import numpy as np
import viser

from hybridpm import Design

from . import viser_hooks
from .defaults import DEFAULT_DESIGN, MAX_SESSIONS
from .jobs import Scheduler
from .session import Session
from .shared import Shared
from .surface import Surface
from .text import plain
from .views.replay import MAX_BYTES

# A frame of a tab that has just closed, sent before its session closes: nothing is lost.
warnings.filterwarnings("ignore", message="Queued a .* on a closed connection")

#: Bytes of uploads in flight per tab and across the server (a file is at most MAX_BYTES).
MAX_UPLOADS_PER_CLIENT = MAX_BYTES
MAX_UPLOADS_TOTAL = 4 * MAX_BYTES
FULL = (
    "### hybridpm\n\nThis server already serves its {n} sessions, the most it holds. Close "
    "another tab of it, or try again later."
)


class HybridApp:
    """A running hybridpm server.

    Parameters
    ----------
    host : str
        Interface to listen on; 127.0.0.1 unless asked otherwise.
    port : int
        Port; 0 lets the system pick a free one (see :attr:`port`).
    design : Design
        Construction every new tab starts with.
    pose : array_like (6,), optional
        Pose every new tab starts at (design unit, radians; within the design's pose
        ranges); by default the reset pose.
    token : str or None
        A secret every page and websocket must carry (see :attr:`url`); None for none.
    allowed_origins : iterable of str
        Web origins allowed to open the websocket besides the page's own.
    max_sessions : int
        Tabs served at once; another tab gets a page saying the server is full.
    shared : Shared, optional
        What the sessions share (the optimisation engine, started by the first run); by
        default a local dask cluster sized to the machine.  Closed by :meth:`stop`.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        design: Design = DEFAULT_DESIGN,
        *,
        pose=None,
        token: str | None = None,
        allowed_origins=(),
        max_sessions: int = MAX_SESSIONS,
        shared: Shared | None = None,
    ):
        self.design = design
        self.pose = None if pose is None else np.array(pose, dtype=float)
        self.token = token
        self.max_sessions = int(max_sessions)
        self.sessions: dict[int, Session] = {}
        self.refused = 0
        self._admitted: set[int] = set()
        self._lock = threading.Lock()
        self.scheduler = Scheduler()
        self.shared = Shared() if shared is None else shared
        self.requests = viser_hooks.RequestGuard(host, token, frozenset(allowed_origins))
        self.uploads = viser_hooks.UploadGuard(
            MAX_BYTES, MAX_UPLOADS_PER_CLIENT, MAX_UPLOADS_TOTAL, self._upload_refused
        )
        viser_hooks.quiet_closed_connections()
        with viser_hooks.serving(self.requests, self.uploads):
            self.server = viser.ViserServer(host=host, port=port, label="hybridpm", verbose=False)
        self.server.gui.set_panel_label("hybridpm")
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    @property
    def host(self) -> str:
        return self.server.get_host()

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        """The address to open, with the token when there is one."""
        base = f"http://{self.host}:{self.port}/"
        return base if self.token is None else f"{base}?token={self.token}"

    def _connect(self, client: viser.ClientHandle) -> None:
        # A place is taken before the session is built: tabs connect in parallel.
        with self._lock:
            full = len(self._admitted) >= self.max_sessions
            if full:
                self.refused += 1
            else:
                self._admitted.add(client.client_id)
        if full:
            client.gui.add_markdown(FULL.format(n=self.max_sessions))
            return
        viser_hooks.guard_uploads(client, self.uploads)
        session = Session(
            Surface.of_client(client),
            self.scheduler,
            self.design,
            shared=self.shared,
            pose=self.pose,
        )
        with self._lock:
            if client.client_id in self._admitted:
                self.sessions[client.client_id] = session
                return
        session.close()  # the tab closed while its session was being built

    def _disconnect(self, client: viser.ClientHandle) -> None:
        viser_hooks.forget_client(client)
        with self._lock:
            self._admitted.discard(client.client_id)
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def _upload_refused(self, client_id: int, name: str, why: str) -> None:
        session = self.sessions.get(client_id)
        if session is not None:
            session.state.warn("File not opened", why)
            return
        client = self.server.get_clients().get(client_id)
        if client is not None:  # the page of a refused session
            client.add_notification("File not opened", plain(why))

    def stop(self) -> None:
        """Close every session, stop the shared engine and the server."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
            self._admitted.clear()
        for session in sessions:
            session.close()
        self.shared.close()
        self.scheduler.stop()
        self.server.stop()
