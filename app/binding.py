"""The one way a GUI handle is bound to a session: :class:`Binder`.

viser runs the callbacks of changes made in the browser on a pool of threads, so they can
overlap and arrive out of order; and setting a handle's value from Python runs its callbacks
at once, in the same thread.  Every callback bound here therefore

- runs holding the session lock, reading the handle's current value;
- is skipped once the session is closed;
- is skipped when it is the echo of a value the app itself wrote with :meth:`Binder.write`
  (or inside :meth:`Binder.quietly`).  Only the writing thread is quiet: a user's change
  that arrives meanwhile from another thread is not an echo, and waits for the lock;
- for boxes that people type into, is applied only once the typing pauses
  (``settle`` seconds, see :class:`~app.jobs.Debouncer`), so a half-typed value is never
  applied, refused or reset.

A view that follows the state (sliders following a motion) writes with
:meth:`Binder.follow`, which leaves alone a handle whose user's change has arrived and waits
for the lock: viser stores the value before the callback runs, and writing the handle
meanwhile would make the callback apply the view's value instead of the user's.

Handles are duck-typed (``value``, ``on_update``/``on_click``/``on_upload``): nothing here
imports viser.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable

from .jobs import Debouncer, Owner, Scheduler

#: Seconds a typed box must stay unchanged before its value is applied.  The page script
#: (``app/client.js``) already holds a box's keystrokes until Enter, leaving the box or a
#: pause, so this only merges what a client sends in a burst.
SETTLE = 0.3
#: Seconds after the last keystroke before a typed value that would be refused is refused
#: (and the box reset): a slow typist's partial value is left alone meanwhile.
PATIENCE = 3.0


class Binder:
    """Binds GUI handles to a session's lock and life.

    Parameters
    ----------
    owner : Owner
        The session's lock and its ``closed()`` test.
    scheduler : Scheduler
        Runs the settled applications of typed boxes.
    send_value : callable, optional
        ``send_value(handle)`` sends the value the handle holds to the browser again, even
        unchanged, without setting it (:func:`app.viser_hooks.send_value`); needed for
        ``on_change(confirm=True)``.
    """

    def __init__(
        self,
        owner: Owner,
        scheduler: Scheduler,
        send_value: Callable[[object], None] | None = None,
    ):
        self.owner = owner
        self._scheduler = scheduler
        self._send_value = send_value
        self._quiet_owner: int | None = None
        self._settling: dict[int, Debouncer] = {}
        # Handles (by id) with a user's change waiting for the lock, and how many.
        self._arrived: dict[int, int] = {}
        self._arrivals = threading.Lock()

    @property
    def lock(self) -> threading.RLock:
        return self.owner.lock

    @property
    def quiet(self) -> bool:
        """True in the thread that is writing handles quietly."""
        return self._quiet_owner == threading.get_ident()

    @contextlib.contextmanager
    def quietly(self):
        """Write handles without running the app's own callbacks for them (this thread only)."""
        with self.owner.lock:
            previous, self._quiet_owner = self._quiet_owner, threading.get_ident()
            try:
                yield
            finally:
                self._quiet_owner = previous

    def write(self, handle, value) -> None:
        """Set ``handle.value`` quietly (unchanged values are not sent again by viser)."""
        with self.quietly():
            handle.value = value

    def follow(self, handle, value) -> None:
        """:meth:`write`, unless a user's change of ``handle`` waits for the lock (it is
        applied next, and the views follow it then)."""
        if id(handle) not in self._arrived:
            self.write(handle, value)

    def guarded(self, fn: Callable[[], None]) -> Callable[..., None]:
        """``fn`` wrapped with the echo, closed and lock rules (its arguments are dropped)."""

        def call(*_args) -> None:
            if self.quiet or self.owner.closed():
                return
            with self._scheduler.interactive():
                self.owner.run(fn)

        return call

    def on_change(
        self,
        handle,
        fn: Callable[[], None],
        *,
        settle: float | None = None,
        valid: Callable[[object], object] | None = None,
        confirm: bool = False,
    ) -> None:
        """Run ``fn()`` when the user changes ``handle``; after ``settle`` s of quiet if given.

        ``valid(value)`` (raising ValueError for a value that would be refused) makes a
        refused value wait :data:`PATIENCE` s after the last change before ``fn`` runs.
        ``confirm`` sends the handle's value back after ``fn`` even when it is unchanged
        (see :meth:`resend`): for sliders that the app also moves.
        """
        if confirm and self._send_value is None:
            raise ValueError("confirm=True needs a binder made with send_value")
        if settle is None:
            apply = (lambda: (fn(), self.resend(handle))) if confirm else fn
            handle.on_update(self._arriving(handle, apply))
            return

        def ready() -> bool:
            try:
                valid(handle.value)
            except (ValueError, TypeError):
                return False
            return True

        debouncer = Debouncer(
            self._scheduler,
            self.owner,
            fn,
            settle,
            ready=None if valid is None else ready,
            patience=PATIENCE,
        )
        self._settling[id(handle)] = debouncer

        def poke(*_args) -> None:
            if not (self.quiet or self.owner.closed()):
                debouncer.poke()

        handle.on_update(poke)

    def _arriving(self, handle, fn: Callable[[], None]) -> Callable[..., None]:
        """:meth:`guarded` ``fn``, with ``handle`` marked as changed by the user from the
        callback's start until ``fn`` holds the lock (see :meth:`follow`)."""
        key = id(handle)

        def call(*_args) -> None:
            if self.quiet or self.owner.closed():
                return
            self._arrive(key, 1)
            left = False

            def held() -> None:
                nonlocal left
                left = True
                self._arrive(key, -1)
                fn()

            try:
                self.guarded(held)()
            finally:
                if not left:  # not run: the session closed meanwhile
                    self._arrive(key, -1)

        return call

    def _arrive(self, key: int, step: int) -> None:
        with self._arrivals:
            count = self._arrived.get(key, 0) + step
            if count:
                self._arrived[key] = count
            else:
                del self._arrived[key]

    def resend(self, handle) -> None:
        """Send the value of ``handle`` to the browser again, even unchanged.

        The browser shows the last value it received or set itself: a value the app wrote
        while the user's own changes were on their way can arrive after them, and viser
        does not send a value the handle already holds (the user's last one).  The value is
        sent, not set: a newer value from the browser can land in the handle at any moment
        (viser stores it before its callback waits for the lock), and setting the handle
        would overwrite it with an older one, losing the user's last change.
        """
        self._send_value(handle)

    def on_click(self, handle, fn: Callable[[], None]) -> None:
        """Run ``fn()`` when the button ``handle`` is pressed."""
        handle.on_click(self.guarded(fn))

    def on_upload(self, handle, fn: Callable[[], None]) -> None:
        """Run ``fn()`` when a file has been uploaded through ``handle``."""
        handle.on_upload(self.guarded(fn))

    def settle(self, handle=None) -> None:
        """Apply the pending typed value of ``handle`` (of every box when None) now."""
        targets = self._settling.values() if handle is None else [self._settling[id(handle)]]
        for debouncer in list(targets):
            debouncer.flush()

    def pending(self, handle) -> bool:
        """True while a typed value of ``handle`` waits to be applied."""
        debouncer = self._settling.get(id(handle))
        return debouncer is not None and debouncer.pending
