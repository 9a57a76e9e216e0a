"""The viser server: one :class:`~app.session.Session` per browser tab."""

from __future__ import annotations

import threading

import viser

from hybridpm import Design

from .jobs import Scheduler
from .session import DEFAULT_DESIGN, Session
from .shared import Shared
from .surface import Surface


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
    shared : Shared, optional
        What the sessions share (the optimisation engine, started by the first run); by
        default a local dask cluster sized to the machine.  Closed by :meth:`stop`.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        design: Design = DEFAULT_DESIGN,
        shared: Shared | None = None,
    ):
        self.design = design
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()
        self.scheduler = Scheduler()
        self.shared = Shared() if shared is None else shared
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
        return f"http://{self.host}:{self.port}"

    def _connect(self, client: viser.ClientHandle) -> None:
        session = Session(
            Surface.of_client(client), self.scheduler, self.design, shared=self.shared
        )
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def stop(self) -> None:
        """Close every session, stop the shared engine and the server."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for session in sessions:
            session.close()
        self.shared.close()
        self.scheduler.stop()
        self.server.stop()
