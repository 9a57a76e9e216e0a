"""Run an update at a modest rate however often it is asked for, always ending on the latest."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable


class Throttle:
    """Call ``update`` at most once every ``interval`` seconds.

    A request inside the interval schedules one trailing call at its end, so the last state
    asked for is always shown.  ``update`` runs holding ``lock`` (the session lock), either
    in the requesting thread or in the throttle's own worker thread; it is skipped once
    ``closed()`` is true.  The worker is started once and kept: starting a thread per
    trailing call would cost milliseconds on every slider move.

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
        # The worker never holds _wake while it takes the session lock: no lock-order cycle.
        self._wake = threading.Condition()
        self._due: float | None = None
        self._worker: threading.Thread | None = None

    def request(self) -> None:
        """Ask for an update: now, or at the end of the current interval."""
        with self._lock:
            due = self._last + self.interval
            if due <= time.monotonic():
                self._run()
                return
            with self._wake:
                if self._due is None:
                    self._due = due
                    if self._worker is None:
                        self._worker = threading.Thread(
                            target=self._serve, daemon=True, name="hybridpm-throttle"
                        )
                        self._worker.start()
                    self._wake.notify()

    def flush(self) -> None:
        """Run a pending update at once (no-op when none is pending)."""
        with self._lock:
            with self._wake:
                pending, self._due = self._due is not None, None
            if pending:
                self._run()

    def _serve(self) -> None:
        while not self._closed():
            with self._wake:
                if self._due is None:
                    self._wake.wait(timeout=1.0)
                    continue
                delay = self._due - time.monotonic()
                if delay > 0:
                    self._wake.wait(timeout=delay)
                    continue
                self._due = None
            with self._lock:
                self._run()

    def _run(self) -> None:
        self._last = time.monotonic()
        if not self._closed():
            self._update()
