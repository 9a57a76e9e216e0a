"""What the sessions of one server share: :class:`Shared`, handed to every view in its
:class:`~app.views.base.Context`.

Today that is the optimisation engine (:class:`SharedEngine`).  A ``hybridpm.engine.Engine``
other than the serial one starts a dask cluster of worker processes, some seconds of work,
so a server keeps one: started by the first optimisation (in that run's background thread,
off every session lock), kept for the server's life and closed when it stops.  One run
uses it at a time; the others wait in line, first come first served, and can leave the
line.

Why the server owns it rather than a module-level engine: its life is then the server's
(``HybridApp.stop`` closes it, nothing has to be closed at interpreter exit), two servers
in one process (the test suite) do not share or leak a cluster, and a test hands a session
a serial engine without patching a global.  Nothing here imports viser.
"""

from __future__ import annotations

import contextlib
import threading
from collections import deque
from collections.abc import Callable, Iterator

from hybridpm.engine import Cancelled, Engine

#: Seconds between two looks at the line (and at the caller's cancellation) while waiting.
POLL_SECONDS = 0.1
#: Seconds :meth:`SharedEngine.close` waits for the run in progress to leave.
CLOSE_WAIT = 5.0


class SharedEngine:
    """One engine, started on first use, lent to one run at a time.

    Parameters
    ----------
    factory : callable() -> Engine
        Makes the engine (``Engine``: a local cluster sized to the machine).
    """

    def __init__(self, factory: Callable[[], Engine] = Engine):
        self._factory = factory
        self._engine: Engine | None = None
        self._line: deque[object] = deque()
        self._changed = threading.Condition()
        self._closed = False

    @property
    def started(self) -> bool:
        """True once the engine runs (the next run does not wait for it to start)."""
        return self._engine is not None

    @property
    def waiting(self) -> int:
        """Runs in line, the one holding the engine included."""
        with self._changed:
            return len(self._line)

    @contextlib.contextmanager
    def turn(
        self,
        cancelled: Callable[[], bool],
        waiting: Callable[[int], None] | None = None,
        starting: Callable[[], None] | None = None,
    ) -> Iterator[Engine]:
        """Wait for the engine and hold it for the body: ``with shared.turn(...) as engine``.

        Parameters
        ----------
        cancelled : callable() -> bool
            Looked at while waiting; True leaves the line with ``hybridpm.engine.Cancelled``.
        waiting : callable(int), optional
            Called every :data:`POLL_SECONDS` while waiting, with the runs ahead; whatever
            it raises leaves the line too.
        starting : callable(), optional
            Called before the engine is started (only the first run starts it).

        Raises ``RuntimeError`` once the server is stopping, and whatever the factory
        raises (the next run tries again).
        """
        ticket = object()
        with self._changed:
            self._line.append(ticket)
        try:
            while True:
                with self._changed:
                    if self._closed:
                        raise RuntimeError("the server is stopping")
                    ahead = self._line.index(ticket)
                    if ahead == 0:
                        break
                if cancelled():
                    raise Cancelled("left the line before the engine was free")
                if waiting is not None:
                    waiting(ahead)
                with self._changed:
                    self._changed.wait(POLL_SECONDS)
            yield self._started(starting)
        finally:
            with self._changed:
                self._line.remove(ticket)
                self._changed.notify_all()

    def _started(self, starting: Callable[[], None] | None) -> Engine:
        # Only the holder of the turn gets here, so the engine starts once.
        if self._engine is None:
            if starting is not None:
                starting()
            engine = self._factory()
            with self._changed:
                if not self._closed:
                    self._engine = engine
            if self._engine is not engine:
                engine.close()
                raise RuntimeError("the server is stopping")
        return self._engine

    def close(self) -> None:
        """Refuse new runs, let the run in progress leave (at most :data:`CLOSE_WAIT` s:
        its session is closed first, which cancels it) and stop the engine."""
        with self._changed:
            self._closed = True
            self._changed.notify_all()
            self._changed.wait_for(lambda: not self._line, timeout=CLOSE_WAIT)
            engine, self._engine = self._engine, None
        if engine is not None:
            engine.close()


class Shared:
    """The resources the sessions of one server share; :meth:`close` frees them.

    Parameters
    ----------
    engine : callable() -> Engine
        Makes the optimisation engine on first use (``Engine(workers=1)`` in tests: no
        cluster).
    """

    def __init__(self, engine: Callable[[], Engine] = Engine):
        self.engine = SharedEngine(engine)

    def close(self) -> None:
        self.engine.close()
