"""The binding helper: every GUI callback runs under the session lock and inside one batch
of updates, never after the session closed, never for the echo of the app's own writes,
and a typed box applies only its settled value."""

from __future__ import annotations

import contextlib
import threading

import pytest
from browser import FakeClock, wait_for
from hypothesis import given, settings
from hypothesis import strategies as st

from app.binding import Binder
from app.jobs import Owner, Scheduler


class FakeHandle:
    """A GUI input as viser has it: setting ``value`` from Python runs its callbacks at
    once, in the setting thread; setting an equal value does nothing."""

    def __init__(self, value=0.0):
        self._value = value
        self._callbacks = []

    @property
    def value(self):
        return self._value

    @value.setter
    def value(self, new):
        if new == self._value:
            return
        self._value = new
        for fn in self._callbacks:
            fn(None)

    def on_update(self, fn):
        self._callbacks.append(fn)

    on_click = on_upload = on_update


#: How deep the fakes' batch of updates is (viser's atomic update) in this thread.
_batched = threading.local()


@contextlib.contextmanager
def batch():
    _batched.depth = in_batch() + 1
    try:
        yield
    finally:
        _batched.depth -= 1


def in_batch() -> int:
    return getattr(_batched, "depth", 0)


def send_value(handle) -> None:
    """What :func:`app.viser_hooks.send_value` does to a viser handle, for the fakes (the
    value sent, and whether inside a batch)."""
    handle.sent.append(handle._value)
    handle.sent_batched.append(in_batch() > 0)


class Harness:
    def __init__(self, scheduler):
        self.closed = False
        self.lock = threading.RLock()
        owner = Owner(self.lock, lambda: self.closed, batch)
        self.binder = Binder(owner, scheduler, send_value)
        self.handle = FakeHandle()
        self.calls: list[tuple[float, bool, bool]] = []
        self.binder.on_change(self.handle, self._callback)

    def _callback(self):
        self.calls.append((self.handle.value, self.lock._is_owned(), in_batch() > 0))


_OPS = st.lists(
    st.tuples(st.sampled_from(["user", "quiet", "close"]), st.integers(0, 1000)),
    max_size=30,
)


@settings(max_examples=100, deadline=None)
@given(ops=_OPS)
def test_callbacks_run_for_user_changes_only_and_with_the_lock(ops):
    s = Scheduler()
    try:
        h = Harness(s)
        expected = []
        for op, value in ops:
            before = h.handle.value
            if op == "close":
                h.closed = True
            elif op == "quiet":
                h.binder.write(h.handle, float(value))
            else:
                h.handle.value = float(value)
                if not h.closed and float(value) != before:
                    expected.append((float(value), True, True))
        assert h.calls == expected
    finally:
        s.stop()


def test_a_user_change_during_a_quiet_write_in_another_thread_is_not_dropped():
    s = Scheduler()
    try:
        h = Harness(s)
        entered, release = threading.Event(), threading.Event()

        def background():
            with h.binder.quietly():
                entered.set()
                release.wait(5)

        worker = threading.Thread(target=background)
        worker.start()
        entered.wait(5)
        user = threading.Thread(target=lambda: setattr(h.handle, "value", 321.0))
        user.start()
        user.join(0.3)
        assert user.is_alive()  # waiting for the lock, not taken for an echo
        release.set()
        worker.join(5)
        user.join(5)
        assert h.calls == [(321.0, True, True)]
    finally:
        s.stop()


def test_buttons_and_uploads_follow_the_same_rules():
    s = Scheduler()
    try:
        h = Harness(s)
        button, upload = FakeHandle(False), FakeHandle(None)
        pressed = []
        h.binder.on_click(button, lambda: pressed.append("click"))
        h.binder.on_upload(upload, lambda: pressed.append("upload"))
        button.value = True
        upload.value = b"file"
        h.closed = True
        button.value = False
        assert pressed == ["click", "upload"]
    finally:
        s.stop()


def run_due(s: Scheduler) -> None:
    """Wake the timer thread of ``s`` and wait until it has run every call due by now."""
    ran = threading.Event()
    s.call_later(0.0, ran.set)
    assert ran.wait(5), "the timer thread did not run"


@settings(max_examples=10, deadline=None)
@given(text=st.text("0123456789", min_size=1, max_size=6))
def test_a_typed_box_applies_only_the_value_left_when_typing_pauses(text):
    # The clock moves only when the test moves it: a loaded machine cannot stretch the
    # pauses between keystrokes past the settle time.
    clock = FakeClock()
    s = Scheduler(clock=clock)
    try:
        closed = False
        lock = threading.RLock()
        binder = Binder(Owner(lock, lambda: closed), s)
        box = FakeHandle(1500.0)
        applied = []
        binder.on_change(box, lambda: applied.append(box.value), settle=0.15)
        # Typed at a human pace (faster than the settle time): each keystroke sends a value.
        for i in range(1, len(text) + 1):
            box.value = float(text[:i])
            clock.now += 0.02
            run_due(s)
        assert applied == []  # nothing applied, refused or reset while typing
        assert binder.pending(box)
        clock.now += 0.15
        run_due(s)
        wait_for(lambda: applied, timeout=5, what="the settled value")
        clock.now += 0.2
        run_due(s)
        assert applied == [float(text)] and not binder.pending(box)
        # settle() applies a pending value at once.
        box.value = 7.5 if float(text) != 7.5 else 8.5
        binder.settle(box)
        assert applied[-1] == box.value and len(applied) == 2
    finally:
        s.stop()


def test_a_typed_value_that_would_be_refused_waits_longer_before_it_is(monkeypatch):
    import app.binding as binding

    monkeypatch.setattr(binding, "PATIENCE", 0.4)
    clock = FakeClock()  # moved by hand, as in the test above
    s = Scheduler(clock=clock)
    try:
        binder = Binder(Owner(threading.RLock(), lambda: False), s)
        box = FakeHandle(1500.0)
        applied = []

        def valid(v):
            if v < 1000:
                raise ValueError("too small")

        binder.on_change(box, lambda: applied.append(box.value), settle=0.1, valid=valid)
        start = clock.now
        box.value = 1.0  # the first key of "1200": it would be refused
        clock.now += 0.25
        run_due(s)
        assert applied == []  # past the settle time, but a refusal would interrupt the typing
        clock.now = start + 0.39
        run_due(s)
        assert applied == []  # not before the patience is over
        clock.now = start + 0.4
        run_due(s)
        wait_for(lambda: applied, timeout=5, what="the refusal at last")
        assert applied == [1.0]
        box.value = 1200.0  # a valid value goes after the settle time
        clock.now += 0.25
        run_due(s)
        wait_for(lambda: len(applied) == 2, timeout=5, what="the valid value")
        assert applied == [1.0, 1200.0]
    finally:
        s.stop()


class SendingHandle(FakeHandle):
    """Also records what a viser handle would send to the browser: every changed value
    set from Python, and a value sent again (:func:`send_value`); the user's own changes
    come from the browser and are not sent."""

    def __init__(self, value=0.0):
        super().__init__(value)
        self.sent: list[float] = []
        self.sent_batched: list[bool] = []

    @FakeHandle.value.setter
    def value(self, new):
        if new != self._value:
            self.sent.append(new)
        FakeHandle.value.fset(self, new)

    def browser_sets(self, new) -> None:
        """As viser takes a browser's change: stored, then the callbacks run."""
        self._value = new
        for fn in self._callbacks:
            fn(None)


def test_a_confirmed_handle_gets_its_value_sent_back_even_when_unchanged(scheduler):
    h = Harness(scheduler)
    slider = SendingHandle(10.0)
    runs = []
    h.binder.on_change(slider, lambda: runs.append(slider.value), confirm=True)
    plain = SendingHandle(10.0)
    h.binder.on_change(plain, lambda: None)
    # The app held 10 and wrote a motion frame of 12 the browser had not yet shown when
    # the user's 30 arrived: the browser may show 12, so 30 must be sent again.
    slider.browser_sets(30.0)
    plain.browser_sets(30.0)
    assert runs == [30.0]  # the re-sending is quiet: no second run
    assert slider.sent[-1] == 30.0 and slider.value == 30.0
    assert slider.sent_batched == [True]  # with the change's own updates, in one batch
    assert plain.sent == []


def test_a_newer_value_from_the_browser_is_not_overwritten_by_the_confirmation(scheduler):
    # viser stores a browser's value before its callback waits for the lock: the
    # confirmation of the previous change must send, not set, or the newer value is lost.
    h = Harness(scheduler)
    slider = SendingHandle(10.0)
    runs: list[float] = []
    pending: list[float] = []

    def apply() -> None:
        runs.append(slider.value)
        if slider.value == 30.0:
            slider._value = 40.0  # the user's next value lands meanwhile
            pending.append(40.0)

    h.binder.on_change(slider, apply, confirm=True)
    slider.browser_sets(30.0)
    assert slider.value == 40.0 and pending == [40.0]
    slider.browser_sets(pending.pop())  # its callback, once the lock is free
    assert runs == [30.0, 40.0] and slider.value == 40.0
    # Each confirmation sent the value held, and never set the handle (a set, between
    # reading the value and writing it, could overwrite a value landing meanwhile).
    assert slider.sent == [40.0, 40.0]


def test_a_view_following_the_state_leaves_a_value_whose_change_waits_for_the_lock(scheduler):
    # A motion's frame holds the lock and its view follows it (binder.follow) while a
    # user's value, stored by viser, waits for the lock: it must be the one applied.
    h = Harness(scheduler)
    slider = SendingHandle(10.0)
    runs: list[float] = []
    h.binder.on_change(slider, lambda: runs.append(slider.value), confirm=True)
    with h.lock:  # the frame
        user = threading.Thread(target=slider.browser_sets, args=(30.0,))
        user.start()
        wait_for(lambda: id(slider) in h.binder._arrived, what="the change to wait")
        h.binder.follow(slider, 12.0)
        assert slider.value == 30.0
    user.join(5)
    assert runs == [30.0] and not h.binder._arrived
    # Nothing waiting: the view's value is written, quietly.
    h.binder.follow(slider, 12.0)
    assert slider.value == 12.0 and runs == [30.0]
    # Inside the change itself (a refused value put back), the view writes as before.
    h.binder.on_change(plain := SendingHandle(0.0), lambda: h.binder.follow(plain, 5.0))
    plain.browser_sets(7.0)
    assert plain.value == 5.0
    # A change skipped because the session closed leaves no mark behind.
    h.closed = True
    slider.browser_sets(50.0)
    assert not h.binder._arrived


def test_confirming_needs_a_way_to_send(scheduler):
    binder = Binder(Owner(threading.RLock(), lambda: False), scheduler)
    with pytest.raises(ValueError, match="send_value"):
        binder.on_change(SendingHandle(1.0), lambda: None, confirm=True)
