"""The app's background work: the scheduler's timed calls, coalesced and settled calls,
latest-only jobs with progress and cancellation, and the player's pacing."""

from __future__ import annotations

import contextlib
import threading
import time

import pytest
from browser import FakeClock, wait_for
from hypothesis import given, settings
from hypothesis import strategies as st

from app import jobs
from app.jobs import (
    Cancelled,
    Coalescer,
    Debouncer,
    Job,
    Owner,
    Player,
    Scheduler,
    Turn,
)


@pytest.fixture
def scheduler():
    s = Scheduler()
    yield s
    s.stop()


def owner(closed=lambda: False) -> Owner:
    return Owner(threading.RLock(), closed)


def test_an_owners_call_runs_holding_its_lock_inside_one_batch_unless_it_is_closed():
    lock, closed, log = threading.RLock(), [False], []

    @contextlib.contextmanager
    def batch():
        log.append("begin")
        try:
            yield
        finally:
            log.append("end")

    o = Owner(lock, lambda: closed[0], batch)
    o.run(lambda: log.append(("call", lock._is_owned())))
    assert log == ["begin", ("call", True), "end"]
    closed[0] = True
    o.run(lambda: log.append("after closing"))
    assert log == ["begin", ("call", True), "end"]  # no call, no batch
    with pytest.raises(ZeroDivisionError):
        Owner(lock, lambda: False, batch).run(lambda: 1 / 0)
    assert log[-1] == "end" and not lock._is_owned()  # ended and released all the same


@settings(max_examples=20, deadline=None)
@given(delays=st.lists(st.floats(0.0, 0.05), min_size=1, max_size=12))
def test_timed_calls_run_in_the_order_of_their_times(delays):
    s = Scheduler()
    try:
        done, finished = [], threading.Event()
        start = s.clock()
        for i, d in enumerate(delays):
            s.call_at(start + d, lambda i=i: done.append(i))
        s.call_at(start + 0.06, finished.set)
        assert finished.wait(5)
        expected = sorted(range(len(delays)), key=lambda i: (start + delays[i], i))
        assert done == expected
    finally:
        s.stop()


def test_a_cancelled_or_failing_call_does_not_stop_the_others(scheduler):
    done = threading.Event()
    timer = scheduler.call_later(0.01, lambda: pytest.fail("cancelled call ran"))
    timer.cancel()
    scheduler.call_later(0.0, lambda: 1 / 0)
    scheduler.call_later(0.02, done.set)
    assert done.wait(5)


def test_a_coalescer_calls_at_a_modest_rate_and_ends_on_the_last_request():
    calls, seen, state = [], [], {"value": 0}
    lock = threading.RLock()
    # The spacing is checked on the coalescer's own clock: the reading it takes on the timer
    # thread just before each call.  A time taken inside the call can come later by however
    # long the thread waits for the GIL or a core in between (more than 2 ms under load).
    read = threading.local()

    def clock() -> float:
        read.last = time.monotonic()
        return read.last

    scheduler = Scheduler(clock)

    def update():
        assert lock._is_owned()  # runs holding the owner's lock
        calls.append(read.last)
        seen.append(state["value"])

    coalescer = Coalescer(scheduler, Owner(lock, lambda: False), update, 0.05)
    start = time.monotonic()
    for i in range(200):
        state["value"] = i
        coalescer.request()
        time.sleep(0.001)
    elapsed = time.monotonic() - start
    wait_for(lambda: seen and seen[-1] == 199, timeout=5.0, what="the trailing update")
    scheduler.stop()
    assert len(calls) <= 2 + elapsed / 0.05
    assert all(b >= a + 0.05 for a, b in zip(calls, calls[1:], strict=False))
    with pytest.raises(ValueError, match="interval must be positive"):
        Coalescer(scheduler, owner(), update, 0.0)


def test_background_calls_wait_for_a_users_change_and_others_do_not(scheduler, monkeypatch):
    # The limit leaves 0.7 s for this thread to be late on a busy host after its 0.3 s.
    monkeypatch.setattr(jobs, "YIELD_LIMIT", 1.0)
    ran: dict[str, float] = {}

    def mark(name):
        return lambda: ran.setdefault(name, time.monotonic() - start)

    with scheduler.interactive():
        start = time.monotonic()
        scheduler.call_later(0.0, mark("timer"))
        scheduler.call_at(scheduler.clock(), mark("frame"), background=True)
        time.sleep(0.3)
        assert "timer" in ran and "frame" not in ran  # the frame is held while it runs
    wait_for(lambda: "frame" in ran, what="the frame once the change is done")
    assert 0.3 <= ran["frame"] < 1.0
    # A change that does not end holds a frame back only so long.
    with scheduler.interactive():
        start = time.monotonic()
        scheduler.call_at(scheduler.clock(), mark("late"), background=True)
        wait_for(lambda: "late" in ran, timeout=5, what="the frame anyway")
    assert ran["late"] >= 0.95


def test_a_users_request_comes_sooner_than_a_pending_motions(scheduler):
    calls = []
    c = Coalescer(scheduler, owner(), lambda: calls.append(time.monotonic()), 0.05)
    c.request()
    wait_for(lambda: calls, what="the first update")
    c.request(5.0, background=True)  # a motion's: not before 5 s from the last
    time.sleep(0.1)
    assert len(calls) == 1
    c.request()  # the user's: at the usual interval
    wait_for(lambda: len(calls) == 2, timeout=2, what="the user's update")
    time.sleep(0.1)
    assert len(calls) == 2  # the motion's was merged into it


def test_flushing_runs_a_pending_update_in_the_calling_thread(scheduler):
    threads = []
    coalescer = Coalescer(scheduler, owner(), lambda: threads.append(threading.get_ident()), 10.0)
    coalescer.request()  # the first runs at once on the timer thread
    wait_for(lambda: threads, what="the first update")
    coalescer.request()  # the next is due in 10 s
    coalescer.flush()
    assert threads[-1] == threading.get_ident() and len(threads) == 2
    coalescer.flush()  # nothing pending: nothing runs
    assert len(threads) == 2


def test_a_debouncer_applies_once_after_the_pokes_stop(scheduler):
    applied = []
    debouncer = Debouncer(scheduler, owner(), lambda: applied.append(time.monotonic()), 0.1)
    start = time.monotonic()
    for _ in range(6):
        last_poke = time.monotonic()
        debouncer.poke()
        assert debouncer.pending
        time.sleep(0.03)
    wait_for(lambda: applied, timeout=5, what="the settled call")
    time.sleep(0.15)
    assert len(applied) == 1 and applied[0] >= last_poke + 0.1 - 5e-3 and applied[0] > start
    assert not debouncer.pending


def test_nothing_runs_for_a_closed_owner(scheduler):
    closed = threading.Event()
    ran = []
    coalescer = Coalescer(scheduler, owner(closed.is_set), lambda: ran.append(1), 0.01)
    closed.set()
    coalescer.request()
    time.sleep(0.1)
    assert ran == []


def test_a_job_publishes_only_the_latest_request(scheduler):
    release = {1: threading.Event(), 2: threading.Event()}
    published, failures = [], []

    def compute(i, progress):
        release[i].wait(5)
        progress(1, 2)  # the superseded job stops here
        return i * 10

    job = Job(
        scheduler, owner(), compute, lambda args, r: published.append((args, r)),
        lambda args, exc: failures.append(exc),
    )  # fmt: skip
    job.start(1)
    assert job.busy
    job.start(2)
    release[2].set()
    wait_for(lambda: published, what="the second result")
    release[1].set()
    time.sleep(0.1)
    assert published == [((2,), 20)] and failures == [] and not job.busy


def test_a_job_reports_progress_and_can_be_cancelled(scheduler):
    fractions, published = [], []
    steps = threading.Event()

    def compute(progress):
        for i in range(1, 11):
            progress(i, 10)
            if i == 5:
                steps.wait(5)
            time.sleep(0.01)
        return "done"

    job = Job(
        scheduler, owner(), compute, lambda args, r: published.append(r), lambda args, e: None,
        on_progress=fractions.append, progress_interval=0.01,
    )  # fmt: skip
    job.start()
    wait_for(lambda: fractions and fractions[-1] >= 0.5, what="half way")
    job.cancel()
    steps.set()
    time.sleep(0.2)
    assert published == [] and not job.busy
    assert fractions == sorted(fractions) and max(fractions) <= 0.6
    job.start()
    steps.set()
    wait_for(lambda: published == ["done"], what="the finished job")
    assert fractions[-1] == 1.0


def test_a_failing_job_reports_its_exception(scheduler):
    failures = []

    def compute(progress):
        raise ValueError("no good")

    job = Job(scheduler, owner(), compute, lambda a, r: None, lambda a, e: failures.append(e))
    job.start()
    wait_for(lambda: failures, what="the failure")
    assert isinstance(failures[0], ValueError) and str(failures[0]) == "no good"
    with pytest.raises(Cancelled):
        raise Cancelled


def test_a_player_keeps_its_speed_when_its_frames_run_late():
    clock = FakeClock()
    s = Scheduler(clock=clock)
    try:
        times, busy = [], {"cost": 0.0}

        def frame(t: float) -> bool:
            times.append(t)
            clock.now += busy["cost"]  # a frame that takes this long
            return len(times) < 8

        player = Player(s, owner(), frame, rate=10.0)
        player.start(offset=2.0)
        wait_for(lambda: times, what="the first frame, at once")
        # The clock moves only when the test moves it: one period, one frame.
        for n in (2, 3):
            clock.now += 0.1
            s.call_later(0.0, lambda: None)  # wakes the timer thread
            wait_for(lambda n=n: len(times) == n, what=f"frame {n}")
        assert times[:3] == pytest.approx([2.0, 2.1, 2.2])
        busy["cost"] = 0.35  # each frame now takes three and a half periods
        while player.running:
            clock.now += 0.1
            s.call_later(0.0, lambda: None)
            time.sleep(0.01)
        # Motion time always equals the time elapsed: late frames skip ahead, never slow down.
        assert times == sorted(times) and len(times) == 8
        gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
        assert all(g >= 0.1 - 1e-9 for g in gaps)
        assert max(gaps) >= 0.35 - 1e-9
    finally:
        s.stop()


def test_a_stopped_player_shows_no_more_frames(scheduler):
    frames, o = [], owner()
    player = Player(scheduler, o, lambda t: frames.append(t) or True, rate=100.0)
    player.start()
    wait_for(lambda: len(frames) > 3, what="some frames")
    with o.lock:  # as the app stops one: a frame under way ends first
        player.stop()
    n = len(frames)
    time.sleep(0.1)
    assert len(frames) == n and not player.running


def test_a_turn_is_held_by_one_at_a_time_and_a_waiter_can_give_up():
    turn, inside, most = Turn(poll=0.005), [0], [0]
    guard = threading.Lock()

    def worker() -> None:
        with turn.hold():
            with guard:
                inside[0] += 1
                most[0] = max(most[0], inside[0])
            time.sleep(0.005)
            with guard:
                inside[0] -= 1

    threads = [threading.Thread(target=worker) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(5)
    assert most[0] == 1 and not turn.busy
    # A waiter is called back while it waits, and gives up by raising.
    calls = []

    def waiting() -> None:
        calls.append(1)
        if len(calls) == 3:
            raise Cancelled

    with turn.hold():
        assert turn.busy
        with pytest.raises(Cancelled):
            with turn.hold(waiting):
                pytest.fail("the turn was taken twice")
    assert len(calls) == 3 and not turn.busy


def test_a_player_is_seen_running_until_its_end_handling_is_done(scheduler):
    # A reader in another thread (a view, a test) must not see the motion stopped while the
    # end of the motion is still being handled (its last pose and message not yet there).
    ended, seen = threading.Event(), []

    def on_end():
        time.sleep(0.2)
        ended.set()

    player = Player(scheduler, owner(), lambda t: t < 0.05, rate=100.0, on_end=on_end)
    player.start()
    wait_for(lambda: not player.running or seen.append(ended.is_set()), what="the end")
    assert ended.is_set()
    assert seen and not any(seen)
