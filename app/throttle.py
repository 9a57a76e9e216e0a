"""Run an update at a modest rate however often it is asked for, always ending on the latest."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable


class Throttle:
    """Call ``update`` at most once every ``interval`` seconds.

    A request inside the interval schedules one trailing call at its end, so the last state
    asked for is always shown.  ``update`` runs holding ``lock`` (the session lock), either
    in the requesting thread or in a timer thread; it is skipped once ``closed()`` is true.

    Parameters
    ----------
    update : callable
        The update, without arguments.
    interval : float
        Shortest time between two calls (s).
    lock : threading.RLock
    closed : callable
        Returns True when the owner is gone.
    """

    def __init__(
        self,
        update: Callable[[], None],
        interval: float,
        lock: threading.RLock,
        closed: Callable[[], bool],
    ):
        if not interval > 0:
            raise ValueError(f"interval must be positive, got {interval!r}")
        self._update = update
        self.interval = float(interval)
        self._lock = lock
        self._closed = closed
        self._last = -float("inf")
        self._timer: threading.Timer | None = None

    def request(self) -> None:
        """Ask for an update: now, or at the end of the current interval."""
        with self._lock:
            wait = self._last + self.interval - time.monotonic()
            if wait <= 0:
                self._run()
            elif self._timer is None:
                self._timer = threading.Timer(wait, self._trailing)
                self._timer.daemon = True
                self._timer.start()

    def flush(self) -> None:
        """Run a pending update at once (no-op when none is pending)."""
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._run()

    def _trailing(self) -> None:
        with self._lock:
            if self._timer is not None:
                self._run()

    def _run(self) -> None:
        self._timer = None
        self._last = time.monotonic()
        if not self._closed():
            self._update()
