"""The distributed engine: a function mapped over batches on a ``dask.distributed`` cluster.

One interface, three places to run (:class:`Engine`):

- ``Engine(workers=1)``: serially in this process, no cluster (the reference run);
- ``Engine()`` or ``Engine(workers=N)``: a ``LocalCluster`` started from this process with
  N worker processes (default: one per core), one thread each, no dashboard, quiet logs;
- ``Engine(scheduler="tcp://HOST:PORT")``: an existing cluster, a ``dask scheduler`` and
  ``dask worker`` processes on any machines whose Python imports the same hybridpm.

Results come back in the order of the batches, whatever order the workers finish them in,
so a function that gives the same answer for the same batch gives the same results on
every engine.  :meth:`Engine.map` reports progress (batches done of total) and stops when a
cancellation token is set, so a long-running server can run it in a background thread and
cancel it from another.

On a cluster every worker holds one :class:`_Runner`, a dask *actor*: the engine calls it
directly, without the scheduler in between, and it keeps the shared arguments of the
latest maps.  A map is then one call per worker thread, each a run of consecutive batches:
two messages per call instead of the eight of a task through the scheduler; on 2 cores the
local cluster evaluated 2,000 designs/s as tasks and 2,850 through the runners (the same
blocks, in turns).  A call whose worker is lost is sent again to another worker.

Over 400 lines: the engine and its runner are the two ends of one protocol (the runner's
answers, a function's exception told apart from a lost worker's, progress and cancellation
of the runs), easier to check side by side.

Worker processes are *spawned*: they import the module of the mapped function afresh.  A
script that starts an engine other than the serial one must therefore keep its top-level
work under ``if __name__ == "__main__":`` (otherwise every worker would run the script
again; dask then reports "Nanny failed to start"), and the mapped function must live in an
importable module, not in ``__main__`` or a notebook cell.  Inside a worker the chunk
threads of :mod:`hybridpm.parallel` and BLAS are held to one thread, since the workers
already fill the cores.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import os
import queue
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from .parallel import one_thread_per_process

#: Most worker processes of a local cluster.
MAX_LOCAL_WORKERS = 256
#: Seconds between two looks at the cancellation token while batches run.
POLL_SECONDS = 0.05
#: Shared arguments kept on the workers for later maps (the most recent ones).
SHARED_KEPT = 4
#: Seconds between two questions to the workers how far their runs are, for a map's
#: progress (only while a map with a progress callback runs longer than that).
PROGRESS_SECONDS = 0.5
#: Seconds a list of the cluster's workers is used before it is asked for again (a round
#: trip to the scheduler, about 2 ms, where a generation's map takes some 10 ms more): a
#: worker that joins takes part from the next map after that.
WORKERS_SECONDS = 1.0
#: Times a run of batches is sent again after its worker was lost, at most.
RESENDS = 3
#: Cancelled maps a runner remembers (it skips their batches not yet begun).
CANCELLED_KEPT = 64


class Cancelled(Exception):
    """The work was cancelled before every batch was done."""


class CancelToken(Protocol):
    """Anything with ``is_set()``, e.g. a :class:`threading.Event`."""

    def is_set(self) -> bool: ...


#: A progress callback: called with (batches done, batches in all).
Progress = Callable[[int, int], None]


class _Raised:
    """An exception of the mapped function, told apart from a lost worker's."""

    def __init__(self, error: BaseException):
        self.error = error


#: What a runner answers when it lacks a shared argument (a worker started afresh).
_FORGOTTEN = "forgotten"


class _Runner:
    """The worker side of a cluster engine, one dask actor per worker: the shared
    arguments of the latest maps, and runs of batches in the worker's threads.

    Its methods are coroutines, so they run on the worker's event loop at once (a
    cancellation does not queue behind the runs) and the runs go to the worker's own
    thread pool, as many at a time as the worker has threads.
    """

    def __init__(self) -> None:
        self._kept: dict[str, Any] = {}
        self._cancelled: set[int] = set()
        self._done: dict[tuple[int, int], int] = {}  # (map, run) -> batches done, while running

    async def keep(self, key: str, value: Any, keys: list[str]) -> None:
        """Keep ``value`` under ``key``; forget what is not in ``keys``."""
        self._kept = {k: v for k, v in self._kept.items() if k in keys}
        self._kept[key] = value

    async def cancel(self, map_id: int) -> None:
        """Skip the batches of map ``map_id`` that have not begun."""
        self._cancelled.add(map_id)
        if len(self._cancelled) > CANCELLED_KEPT:
            self._cancelled.discard(min(self._cancelled))

    async def done(self, map_id: int) -> dict[int, int]:
        """Batches done so far by each run of map ``map_id`` still running here."""
        # A copy first: the runs' threads add and remove entries meanwhile.
        return {run: count for (m, run), count in list(self._done.items()) if m == map_id}

    async def run(self, map_id: int, run: int, fn: Callable, batches: Sequence, keys: list[str]):
        """``[fn(batch, *shared) ...]``, a :class:`_Raised` or :data:`_FORGOTTEN`."""
        from distributed import get_worker

        if any(k not in self._kept for k in keys):
            return _FORGOTTEN
        shared = [self._kept[k] for k in keys]
        pool = get_worker().executors["default"]
        args = ((map_id, run), fn, batches, shared)
        return await asyncio.get_running_loop().run_in_executor(pool, self._run, *args)

    def _run(self, key: tuple[int, int], fn: Callable, batches: Sequence, shared: list):
        one_thread_per_process()
        results: list = []
        self._done[key] = 0
        try:
            for batch in batches:
                if key[0] in self._cancelled:
                    break
                try:
                    results.append(fn(batch, *shared))
                except Exception as exc:
                    # The traceback stays here; its text goes along as a note.
                    exc.add_note(f"raised on a dask worker:\n{traceback.format_exc()}")
                    return _Raised(exc)
                self._done[key] = len(results)
        finally:
            del self._done[key]
        return results


class _Worker:
    """A worker as the engine sees it: its runner, the future that keeps the runner
    alive, its threads and the keys of the shared arguments it holds."""

    def __init__(self, address: str, future, runner, threads: int):
        self.address, self.future, self.runner, self.threads = address, future, runner, threads
        self.holds: set[str] = set()


def _workers_arg(workers) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if workers > MAX_LOCAL_WORKERS:
        raise ValueError(f"workers must be at most {MAX_LOCAL_WORKERS}, got {workers}")
    return workers


class Engine:
    """Where batches are computed: this process, a local cluster or an existing one.

    Parameters
    ----------
    workers : int, optional
        1 runs serially in this process; N > 1 starts a local cluster of N single-threaded
        worker processes; default (None): one per core (serial on a one-core machine).
    scheduler : str, optional
        Address of an existing scheduler (``tcp://host:port``) to connect to instead;
        not together with ``workers``.
    timeout : float
        Seconds to wait for the cluster to start, the scheduler to answer, or a map on a
        cluster without workers for one to join.

    Use it as a context manager, or call :meth:`close`: a local cluster stops with it,
    an external one is only disconnected.  One map at a time: threads that share an
    engine take turns (as :mod:`app.shared` lends the server's).
    """

    def __init__(
        self, workers: int | None = None, scheduler: str | None = None, *, timeout: float = 30.0
    ):
        if scheduler is not None and workers is not None:
            raise ValueError("give either scheduler or workers, not both")
        self._client = self._cluster = None
        self._shared: dict = {}  # id -> (object, its key on the workers), newest last
        self._workers: dict[str, _Worker] = {}
        self._lost: set[str] = set()  # workers lost that the scheduler still lists
        self._listed = -float("inf")  # when the scheduler last listed the workers
        self._ids = itertools.count()
        self._timeout = timeout
        self.address: str | None = None
        if scheduler is None:
            count = (os.cpu_count() or 1) if workers is None else _workers_arg(workers)
            if count == 1:
                return
        # dask.distributed takes about 1.5 s to import: only engines that use it pay that.
        import dask
        from distributed import Client, LocalCluster

        if scheduler is None:
            # The workers' stack sampler (every 10 ms) costs the batches several percent.
            settings = {"distributed.worker.profile.enabled": False}
            with dask.config.set(settings):
                self._cluster = LocalCluster(
                    n_workers=count,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    # No dashboard, but the scheduler's health routes still listen: at a
                    # free port, not at 8787, where a second cluster on the machine (a
                    # second test worker) warns and moves.
                    scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                    silence_logs=logging.ERROR,
                )
            scheduler = self._cluster.scheduler_address
        if not isinstance(scheduler, str) or not scheduler:
            raise ValueError(
                f"scheduler must be an address such as tcp://host:8786, got {scheduler!r}"
            )
        try:
            # The runners' calls go straight to a local cluster's workers (a third less time
            # per map than through the scheduler); to an external cluster's through its
            # scheduler, as dask does by default (the workers may be out of reach).
            self._client = Client(
                scheduler,
                timeout=timeout,
                set_as_default=False,
                direct_to_workers=True if self._cluster is not None else None,
            )
        except (OSError, TimeoutError) as exc:
            self.close()
            raise ValueError(f"cannot connect to the scheduler {scheduler}: {exc}") from None
        self.address = scheduler

    @property
    def serial(self) -> bool:
        """True when batches run in this process."""
        return self._client is None

    @property
    def workers(self) -> int:
        """Worker threads that compute batches (1 when serial)."""
        if self._client is None:
            return 1
        return sum(self._client.nthreads().values())

    def wait_for_workers(self, count: int, timeout: float = 30.0) -> None:
        """Block until the cluster has at least ``count`` workers (external clusters)."""
        if self._client is not None:
            self._client.wait_for_workers(count, timeout=timeout)

    def map(
        self,
        fn: Callable,
        batches: Sequence,
        *shared: Any,
        progress: Progress | None = None,
        cancel: CancelToken | None = None,
    ) -> list:
        """``[fn(batch, *shared) for batch in batches]``, computed on the engine.

        Parameters
        ----------
        fn : callable
            A function of an importable module (workers import it by name).
        batches : sequence
            The work, in pieces worth more than a round trip between processes
            (milliseconds), e.g. a block of designs rather than one; on a cluster they
            go as one run of consecutive batches per worker thread.
        *shared : objects
            Arguments common to every batch, sent to each worker once and kept there
            for the next maps with the same object (a search's prepared task, sent once
            for all its generations): they must not change between maps.
        progress : callable(done, total), optional
            Called from the calling thread after each finished batch (serially) or run
            of batches (on a cluster).
        cancel : object with ``is_set()``, optional
            Checked while batches run; when set, the batches not yet begun are skipped
            and :class:`Cancelled` is raised.

        Returns
        -------
        list
            The results in the order of ``batches``.

        Raises
        ------
        Cancelled
            When ``cancel`` was set.
        ConnectionError
            When the cluster has no workers (for ``timeout`` seconds) or loses them all.
        """
        batches = list(batches)
        total = len(batches)
        if self._client is None:
            results = []
            for batch in batches:
                if cancel is not None and cancel.is_set():
                    raise Cancelled(f"cancelled after {len(results)} of {total} batches")
                results.append(fn(batch, *shared))
                if progress:
                    progress(len(results), total)
            return results
        return self._distributed(fn, batches, shared, progress, cancel)

    def _distributed(self, fn, batches, shared, progress, cancel) -> list:
        if not batches:
            return []
        keys = [self._key(value) for value in shared]
        workers = self._ready(keys)
        threads = [w for w in workers for _ in range(w.threads)]
        size = -(-len(batches) // len(threads))
        runs = [batches[s : s + size] for s in range(0, len(batches), size)]
        map_id = next(self._ids)
        finished: queue.SimpleQueue = queue.SimpleQueue()
        placed: dict[int, _Worker] = {}
        tries = [0] * len(runs)

        def send(i: int, worker: _Worker) -> None:
            placed[i] = worker
            self._watch(worker.runner.run(map_id, i, fn, runs[i], keys), i, finished)

        for i in range(len(runs)):
            send(i, threads[i % len(threads)])
        results: list = [None] * len(runs)
        left, done, told = len(runs), 0, 0
        asked = time.monotonic()
        try:
            while left:
                if cancel is not None and cancel.is_set():
                    raise Cancelled(f"cancelled after {done} of {len(batches)} batches")
                if progress and time.monotonic() - asked > PROGRESS_SECONDS:
                    asked = time.monotonic()
                    running = {placed[i] for i, r in enumerate(results) if r is None}
                    now = done + self._running_done(running, map_id)
                    if now > told:
                        told = now
                        progress(told, len(batches))
                try:
                    i, value, error = finished.get(timeout=POLL_SECONDS)
                except queue.Empty:
                    continue
                if error is not None or isinstance(value, str):  # lost, or _FORGOTTEN
                    # The run goes to a worker that holds the shared arguments now.
                    tries[i] += 1
                    if tries[i] > RESENDS:
                        raise ConnectionError(
                            f"a run of batches failed {tries[i]} times on the cluster at "
                            f"{self.address}: {error or 'its workers started afresh'}"
                        ) from error
                    self._forget(placed[i], lost=error is not None)
                    workers = self._ready(keys, fresh=True)
                    send(i, workers[i % len(workers)])
                    continue
                if isinstance(value, _Raised):
                    raise value.error
                results[i] = value
                left -= 1
                done += len(runs[i])
                if progress and done > told:
                    told = done
                    progress(told, len(batches))
        finally:
            if left:
                for worker in self._workers.values():
                    worker.runner.cancel(map_id)
        return [result for run in results for result in run]

    def _running_done(self, workers: set[_Worker], map_id: int) -> int:
        """Batches done so far by the runs of map ``map_id`` still running on ``workers``."""
        calls = [w.runner.done(map_id) for w in workers]
        total = 0
        for call in calls:
            try:
                total += sum(call.result(timeout=POLL_SECONDS).values())
            except Exception:  # a lost worker: its run is sent again when that shows
                pass
        return total

    def _watch(self, call, i: int, finished: queue.SimpleQueue) -> None:
        """Put (i, result, None) or (i, None, error) on ``finished`` when ``call`` ends."""

        async def wait() -> None:
            try:
                finished.put((i, await call, None))
            except Exception as exc:  # a lost worker's, not the function's (_Raised)
                finished.put((i, None, exc))

        self._client.loop.add_callback(wait)

    def _ready(self, keys: list[str], fresh: bool = False) -> list[_Worker]:
        """The cluster's workers, each with a runner that holds the shared ``keys``; the
        list of workers is asked of the scheduler again when ``fresh`` or older than
        :data:`WORKERS_SECONDS`."""
        if fresh or not self._workers or time.monotonic() - self._listed > WORKERS_SECONDS:
            self._list_workers()
        kept = [key for _, key in self._shared.values()]
        calls = [
            (worker, key, worker.runner.keep(key, self._shared_value(key), kept))
            for worker in self._workers.values()
            for key in keys
            if key not in worker.holds
        ]
        for worker, key, call in calls:
            try:
                call.result()
            except Exception:  # lost since it was listed: ask for the list again
                self._forget(worker, lost=True)
                return self._ready(keys, fresh=True)
            worker.holds.add(key)
        return sorted(self._workers.values(), key=lambda w: w.address)

    def _list_workers(self) -> None:
        """Runners for the workers that joined, none for those that left."""
        client = self._client
        threads = client.nthreads()
        if not threads:
            try:
                client.wait_for_workers(1, timeout=self._timeout)
            except TimeoutError:
                raise ConnectionError(
                    f"the cluster at {self.address} has had no workers for {self._timeout:g} s"
                ) from None
            threads = client.nthreads()
        for address in set(self._workers) - set(threads):
            self._forget(self._workers[address], lost=True)
        # A runner asked of a worker about to be dropped would never start.
        self._lost &= set(threads)
        new = [a for a in sorted(threads) if a not in self._workers and a not in self._lost]
        if not new and not self._workers:
            raise ConnectionError(f"every worker of the cluster at {self.address} was lost")
        if new:
            futures = [
                client.submit(_Runner, workers=a, allow_other_workers=False, actor=True, pure=False)
                for a in new
            ]
            with client.as_current():  # the runners' handles bind to this client
                runners = client.gather(futures)
            for address, future, runner in zip(new, futures, runners, strict=True):
                self._workers[address] = _Worker(address, future, runner, threads[address])
        self._listed = time.monotonic()

    def _forget(self, worker: _Worker, lost: bool) -> None:
        """Start ``worker`` afresh: without its runner if it was lost, else empty."""
        if lost:
            self._workers.pop(worker.address, None)
            self._lost.add(worker.address)
        worker.holds.clear()

    def _key(self, value: Any) -> str:
        """The key of a shared argument on the workers, new on its first use."""
        kept = self._shared.pop(id(value), None)
        if kept is None or kept[0] is not value:
            kept = (value, f"shared-{next(self._ids)}")
        self._shared[id(value)] = kept
        while len(self._shared) > SHARED_KEPT:
            del self._shared[next(iter(self._shared))]
        return kept[1]

    def _shared_value(self, key: str) -> Any:
        return next(value for value, k in self._shared.values() if k == key)

    def close(self) -> None:
        """Disconnect; a local cluster stops."""
        self._shared.clear()
        self._workers.clear()
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        where = "serial" if self.serial else ("local" if self._cluster else self.address)
        return f"Engine({where})"
