"""The one home of the app's background work: timed calls, background jobs and players.

Everything that does not run in a GUI callback goes through a :class:`Scheduler`, one per
server:

- its **timer thread** runs short timed calls one at a time: a :class:`Coalescer` (an
  update at most every interval, always ending on the latest state), a :class:`Debouncer`
  (a typed value applied once the typing pauses) and the frames of a :class:`Player`
  (the demonstration, a replay, a simulation played back);
- a :class:`Job` runs one long computation on a thread of its own, with progress and
  cancellation, and publishes only the latest request's result;
- a :class:`Turn` lets one job at a time use what cannot be shared (MuJoCo's process-wide
  warning handler), the others waiting cancellably for their turn.

Timed calls and job results run holding the session lock of their owner and are skipped
once the owner is closed, so a view never sees a half-made change.  Frames run late when
the machine is busy: a player then samples its motion at the time it actually runs, so the
motion keeps its speed and shape at a lower frame rate.  A user's change comes first: while
one runs (:meth:`Scheduler.interactive`), frames wait (up to :data:`YIELD_LIMIT` s), so a
server with many motions playing slows the motions, not the people.  Nothing here imports
viser.

Over 400 lines: the scheduler, its timed calls, jobs and players share one timer thread and
one priority rule; apart, each would need the others' internals.
"""

from __future__ import annotations

import contextlib
import heapq
import itertools
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

log = logging.getLogger(__name__)


class Cancelled(Exception):
    """Raised by a job's progress callback once the job has been cancelled."""


#: Longest time (s) a frame waits for users' changes to finish before it runs anyway.
YIELD_LIMIT = 0.05


@dataclass(order=True)
class _Entry:
    due: float
    seq: int
    fn: Callable[[], None] = field(compare=False)
    cancelled: bool = field(default=False, compare=False)
    background: bool = field(default=False, compare=False)


class Timer:
    """A pending timed call of a :class:`Scheduler`; :meth:`cancel` drops it."""

    __slots__ = ("_entry",)

    def __init__(self, entry: _Entry):
        self._entry = entry

    def cancel(self) -> None:
        self._entry.cancelled = True

    @property
    def due(self) -> float:
        return self._entry.due


class Scheduler:
    """A timer thread that runs short calls at given times, in order.

    Parameters
    ----------
    clock : callable
        Monotonic seconds (``time.monotonic``).
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic):
        self.clock = clock
        self._heap: list[_Entry] = []
        self._seq = itertools.count()
        self._wake = threading.Condition()
        self._calm = threading.Condition()
        self._interactive = 0
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name="hybridpm-timer", daemon=True)
        self._thread.start()

    def call_at(self, due: float, fn: Callable[[], None], *, background: bool = False) -> Timer:
        """Run ``fn()`` on the timer thread at monotonic time ``due`` (or as soon after);
        a ``background`` call (a motion's frame) also waits for users' changes to finish."""
        entry = _Entry(due, next(self._seq), fn, background=background)
        with self._wake:
            heapq.heappush(self._heap, entry)
            if self._heap[0] is entry:
                self._wake.notify()
        return Timer(entry)

    def call_later(self, delay: float, fn: Callable[[], None]) -> Timer:
        """Run ``fn()`` on the timer thread ``delay`` seconds from now."""
        return self.call_at(self.clock() + delay, fn)

    @contextlib.contextmanager
    def interactive(self):
        """Mark a user's change running: background calls wait until none is."""
        with self._calm:
            self._interactive += 1
        try:
            yield
        finally:
            with self._calm:
                self._interactive -= 1
                if not self._interactive:
                    self._calm.notify_all()

    def stop(self) -> None:
        """Drop every pending call and end the timer thread."""
        with self._wake:
            self._stopped = True
            self._heap.clear()
            self._wake.notify()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        while True:
            with self._wake:
                while not self._stopped and (not self._heap or self._heap[0].due > self.clock()):
                    timeout = self._heap[0].due - self.clock() if self._heap else None
                    self._wake.wait(timeout)
                if self._stopped:
                    return
                entry = heapq.heappop(self._heap)
            if entry.cancelled:
                continue
            if entry.background:
                with self._calm:
                    self._calm.wait_for(lambda: not self._interactive, YIELD_LIMIT)
            try:
                entry.fn()
            except Exception:  # a failing call must not stop every other session's timers
                log.exception("timed call failed")


class Owner:
    """What timed calls, jobs and GUI callbacks need of their owner: its lock, whether it
    is closed, and ``batch()``, a context that groups the updates made inside into one
    (a viser atomic update: one message window, one wake-up of its event loop)."""

    def __init__(
        self,
        lock: threading.RLock,
        closed: Callable[[], bool],
        batch: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext,
    ):
        self.lock = lock
        self.closed = closed
        self.batch = batch

    def run(self, fn: Callable[[], None]) -> None:
        """``fn()`` holding the lock inside one batch, unless the owner is closed."""
        if self.closed():
            return
        with self.lock:
            if not self.closed():
                with self.batch():
                    fn()


class Coalescer:
    """Calls ``update`` at most once every ``interval`` seconds, always ending on the latest.

    :meth:`request` schedules one call on the timer thread (at once, or at the end of the
    current interval); requests before it runs are merged into it.  Calls and flushes run
    holding the owner's lock, so a flush never races a call on its way.
    """

    def __init__(
        self, scheduler: Scheduler, owner: Owner, update: Callable[[], None], interval: float
    ):
        if not interval > 0:
            raise ValueError(f"interval must be positive, got {interval!r}")
        self._scheduler, self._owner, self._update = scheduler, owner, update
        self.interval = float(interval)
        self._last = -float("inf")
        self._pending: Timer | None = None
        self._generation = 0
        self._guard = threading.Lock()

    def request(self, interval: float | None = None, *, background: bool = False) -> None:
        """Ask for an update, ``interval`` s after the last one at the soonest (default
        :attr:`interval`); a ``background`` one waits for users' changes like a frame."""
        with self._guard:
            gap = self.interval if interval is None else interval
            due = max(self._scheduler.clock(), self._last + gap)
            if self._pending is not None:
                if self._pending.due <= due:
                    return
                self._pending.cancel()  # a user's request, sooner than a motion's
            self._generation += 1
            generation = self._generation
            self._pending = self._scheduler.call_at(
                due, lambda: self._fire(generation), background=background
            )

    def flush(self) -> None:
        """Run a pending update now, in this thread (nothing when none is pending)."""
        self._owner.run(lambda: self._fire(None))

    def _fire(self, generation: int | None) -> None:
        def run() -> None:
            with self._guard:
                pending = self._pending
                if pending is None or generation not in (None, self._generation):
                    return  # flushed already
                self._pending = None
            pending.cancel()
            self._last = self._scheduler.clock()
            self._update()

        self._owner.run(run)


class Debouncer:
    """Calls ``apply`` once ``delay`` seconds have passed without a new :meth:`poke`.

    With ``ready`` (a test of the value waiting), a value that is not ready yet (a typed
    number that would be refused, say) waits until ``patience`` seconds after the last poke
    before it is applied: a slow typist is not interrupted half-way.
    """

    def __init__(
        self,
        scheduler: Scheduler,
        owner: Owner,
        apply: Callable[[], None],
        delay: float,
        *,
        ready: Callable[[], bool] | None = None,
        patience: float = 0.0,
    ):
        self._scheduler, self._owner, self._apply = scheduler, owner, apply
        self.delay = float(delay)
        self._ready, self._patience = ready, float(patience)
        self._timer: Timer | None = None
        self._poked = 0.0
        self._generation = 0
        self._guard = threading.Lock()

    @property
    def pending(self) -> bool:
        """True between a poke and its apply."""
        return self._timer is not None

    def poke(self) -> None:
        """(Re)start the wait."""
        with self._guard:
            self._poked = self._scheduler.clock()
            self._schedule(self._poked + self.delay)

    def _schedule(self, due: float) -> None:
        if self._timer is not None:
            self._timer.cancel()
        self._generation += 1
        generation = self._generation
        self._timer = self._scheduler.call_at(due, lambda: self._fire(generation))

    def flush(self) -> None:
        """Apply a pending value now, in this thread."""
        self._owner.run(lambda: self._fire(None))

    def _fire(self, generation: int | None) -> None:
        def run() -> None:
            with self._guard:
                pending = self._timer
                if pending is None or generation not in (None, self._generation):
                    return  # flushed already, or poked again since
                late = self._poked + self._patience
                if (
                    generation is not None
                    and self._ready is not None
                    and late > self._scheduler.clock()
                ):
                    if not self._ready():
                        self._schedule(late)
                        return
                self._timer = None
            pending.cancel()
            self._apply()

        self._owner.run(run)


class Job:
    """One long computation at a time, on a thread of its own, latest request only.

    ``compute(*args, progress=...)`` runs without the owner's lock; it may call
    ``progress(done, total)``, which raises :class:`Cancelled` once the job is cancelled or
    superseded by a newer :meth:`start`.  Its result goes to ``done(args, result)`` (or its
    exception to ``failed(args, exc)``) holding the owner's lock, unless it was superseded,
    cancelled or the owner closed.  Progress reaches ``on_progress(fraction)`` (under the
    lock, at most every ``progress_interval`` seconds, the last value always).
    """

    def __init__(
        self,
        scheduler: Scheduler,
        owner: Owner,
        compute: Callable,
        done: Callable,
        failed: Callable,
        *,
        on_progress: Callable[[float], None] | None = None,
        progress_interval: float = 0.1,
        name: str = "job",
    ):
        self._owner, self._compute, self._done, self._failed = owner, compute, done, failed
        self._on_progress = on_progress
        self._name = name
        self._guard = threading.Lock()
        self._generation = 0
        self._running = 0
        self._fraction = 0.0
        self._progress = (
            Coalescer(scheduler, owner, self._show_progress, progress_interval)
            if on_progress
            else None
        )

    @property
    def busy(self) -> bool:
        """True while a computation runs whose result is still wanted."""
        with self._guard:
            return self._running == self._generation and self._running > 0

    def start(self, *args) -> None:
        """Start ``compute(*args)``; a computation still running is cancelled."""
        with self._guard:
            self._generation += 1
            generation = self._running = self._generation
            self._fraction = 0.0
        threading.Thread(
            target=self._run, args=(generation, args), name=f"hybridpm-{self._name}", daemon=True
        ).start()

    def cancel(self) -> None:
        """Cancel the running computation (its result is dropped)."""
        with self._guard:
            self._generation += 1

    def _current(self, generation: int) -> bool:
        return generation == self._generation and not self._owner.closed()

    def _run(self, generation: int, args: tuple) -> None:
        def progress(done: float, total: float) -> None:
            shown = self._progress is not None and total
            # Checked and written in one step: a start() in between resets the fraction,
            # which a superseded computation must not raise again.
            with self._guard:
                if not self._current(generation):
                    raise Cancelled
                if shown:
                    self._fraction = min(max(done / total, 0.0), 1.0)
            if shown:
                self._progress.request()

        try:
            result = self._compute(*args, progress=progress)
        except Cancelled:
            return
        except Exception as exc:  # shown to the user; the thread ends cleanly
            error = exc  # the name "exc" is unbound after the except block
            self._finish(generation, lambda: self._failed(args, error))
            return
        self._finish(generation, lambda: self._done(args, result))

    def _finish(self, generation: int, publish: Callable[[], None]) -> None:
        def final() -> None:
            if generation != self._generation:
                return
            try:
                if self._progress is not None:
                    self._progress.flush()
                publish()
            finally:
                with self._guard:  # busy until published; publish may have started a new one
                    if self._running == generation:
                        self._running = 0

        self._owner.run(final)

    def _show_progress(self) -> None:
        if self._on_progress is not None:
            self._on_progress(self._fraction)


class Turn:
    """One holder at a time, across every session and thread of the process.

    :meth:`hold` waits for the turn calling ``waiting()`` every ``poll`` seconds meanwhile:
    a job passes a call of its progress callback, so it can say that it waits and still be
    cancelled (``waiting`` raising :class:`Cancelled` gives up the wait).
    """

    def __init__(self, poll: float = 0.05):
        self.poll = float(poll)
        self._lock = threading.Lock()

    @property
    def busy(self) -> bool:
        """True while someone holds the turn."""
        return self._lock.locked()

    @contextlib.contextmanager
    def hold(self, waiting: Callable[[], None] = lambda: None):
        """Hold the turn for the block, waiting for it first if need be."""
        while not self._lock.acquire(timeout=self.poll):
            waiting()
        try:
            yield
        finally:
            self._lock.release()


class Player:
    """Plays a motion frame by frame on the timer thread.

    ``frame(t)`` gets the seconds since :meth:`start` (plus ``offset``) and returns False
    when the motion is over.  Frames are due every 1 / ``rate`` s; a late frame runs at once
    with the time it runs at, and the next one is due a period later, so a busy machine
    lowers the frame rate, never the speed.

    Parameters
    ----------
    scheduler, owner : Scheduler, Owner
    frame : callable(float) -> bool
        Runs holding the owner's lock.
    rate : float
        Frames per second.
    on_end : callable, optional
        Called (holding the lock) when ``frame`` returns False, not after :meth:`stop`.
    """

    def __init__(
        self,
        scheduler: Scheduler,
        owner: Owner,
        frame: Callable[[float], bool],
        rate: float,
        on_end: Callable[[], None] | None = None,
    ):
        self._scheduler, self._owner, self._frame = scheduler, owner, frame
        self.period = 1.0 / rate
        self._on_end = on_end
        self._timer: Timer | None = None
        self._origin = 0.0
        self._generation = 0
        #: Frames shown since the last start.
        self.frames = 0

    @property
    def running(self) -> bool:
        """True while the motion plays.  Read under the owner's lock: the last frame and the
        end handling that follows it are one change to a reader in another thread."""
        with self._owner.lock:
            return self._timer is not None

    def start(self, offset: float = 0.0) -> None:
        """Start (or restart) at motion time ``offset`` (s); the first frame runs at once."""
        self.stop()
        self._generation += 1
        self.frames = 0
        self._origin = self._scheduler.clock() - offset
        self._schedule(self._scheduler.clock(), self._generation)

    def stop(self) -> None:
        """Stop; no frame runs after this returns (when called holding the owner's lock)."""
        self._generation += 1
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    @property
    def time(self) -> float:
        """The motion time now (s)."""
        return self._scheduler.clock() - self._origin

    def _schedule(self, due: float, generation: int) -> None:
        self._timer = self._scheduler.call_at(
            due, lambda: self._owner.run(lambda: self._tick(due, generation)), background=True
        )

    def _tick(self, due: float, generation: int) -> None:
        if generation != self._generation:
            return
        now = self._scheduler.clock()
        self.frames += 1
        if not self._frame(now - self._origin):
            self._timer = None
            if generation == self._generation and self._on_end is not None:
                self._on_end()
            return
        if generation != self._generation:  # the frame stopped or restarted the player
            return
        self._schedule(max(due + self.period, self._scheduler.clock()), generation)
