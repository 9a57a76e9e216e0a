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

Worker processes are *spawned*: they import the module of the mapped function afresh.  A
script that starts an engine other than the serial one must therefore keep its top-level
work under ``if __name__ == "__main__":`` (otherwise every worker would run the script
again; dask then reports "Nanny failed to start"), and the mapped function must live in an
importable module, not in ``__main__`` or a notebook cell.  Inside a worker the chunk
threads of :mod:`hybridpm.parallel` and BLAS are held to one thread, since the workers
already fill the cores.
"""

from __future__ import annotations

import logging
import math
import os
import queue
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from .parallel import one_thread_per_process

#: Most worker processes of a local cluster.
MAX_LOCAL_WORKERS = 256
#: Seconds between two looks at the cancellation token while batches run.
POLL_SECONDS = 0.05
#: Shared arguments kept on the workers for later maps (the most recent ones).
SHARED_KEPT = 4
#: Tasks per worker that a map's batches are grouped into at most.  Every task costs
#: messages between the processes and a pause on its worker (measured on 2 cores with 11
#: blocks of designs: 1,500 designs/s as one task per block, 2,100 as 2 tasks per worker,
#: 2,500 as one); two per worker still let a worker that is done early take on more, report
#: progress twice as often and leave half as much work running past a cancellation.
TASKS_PER_WORKER = 2


class Cancelled(Exception):
    """The work was cancelled before every batch was done."""


class CancelToken(Protocol):
    """Anything with ``is_set()``, e.g. a :class:`threading.Event`."""

    def is_set(self) -> bool: ...


#: A progress callback: called with (batches done, batches in all).
Progress = Callable[[int, int], None]


def _run_in_worker(fn: Callable, batches: Sequence, *shared: Any) -> list:
    one_thread_per_process()
    return [fn(batch, *shared) for batch in batches]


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
        Seconds to wait for the cluster to start or the scheduler to answer.

    Use it as a context manager, or call :meth:`close`: a local cluster stops with it,
    an external one is only disconnected.
    """

    def __init__(
        self, workers: int | None = None, scheduler: str | None = None, *, timeout: float = 30.0
    ):
        if scheduler is not None and workers is not None:
            raise ValueError("give either scheduler or workers, not both")
        self._client = self._cluster = None
        self._sent: dict = {}  # id -> (object, its future on the workers), newest last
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
            # With its queue on (a finite worker-saturation), the scheduler hands a worker
            # its next task only when it reports one done: a round trip of about 10 ms
            # between tasks; without it every task is queued on a worker at once (2,500
            # designs/s against 2,200 with one task per worker on 2 cores).
            settings = {
                "distributed.worker.profile.enabled": False,
                "distributed.scheduler.worker-saturation": math.inf,
            }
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
            self._client = Client(scheduler, timeout=timeout, set_as_default=False)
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
        info = self._client.scheduler_info(n_workers=-1)["workers"]
        return sum(w.get("nthreads", 1) for w in info.values())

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
            are sent as at most :data:`TASKS_PER_WORKER` tasks per worker of consecutive
            batches.
        *shared : objects
            Arguments common to every batch, sent to each worker once and kept there
            for the next maps with the same object (a search's prepared task, sent once
            for all its generations): they must not change between maps.
        progress : callable(done, total), optional
            Called after each finished batch (from the calling thread).
        cancel : object with ``is_set()``, optional
            Checked while batches run; when set, the batches not yet done are cancelled
            and :class:`Cancelled` is raised.

        Returns
        -------
        list
            The results in the order of ``batches``.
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
        client = self._client
        if not batches:
            return []
        sent = [self._scattered(s) for s in shared]
        size = -(-len(batches) // (TASKS_PER_WORKER * max(self.workers, 1)))
        groups = [batches[s : s + size] for s in range(0, len(batches), size)]
        futures = [client.submit(_run_in_worker, fn, g, *sent, pure=False) for g in groups]
        finished: queue.SimpleQueue = queue.SimpleQueue()
        for i, future in enumerate(futures):
            future.add_done_callback(lambda _, i=i: finished.put(i))
        results: list = [None] * len(futures)
        done = 0
        try:
            while done < len(batches):
                if cancel is not None and cancel.is_set():
                    raise Cancelled(f"cancelled after {done} of {len(batches)} batches")
                try:
                    i = finished.get(timeout=POLL_SECONDS)
                except queue.Empty:
                    continue
                results[i] = futures[i].result()
                done += len(groups[i])
                if progress:
                    progress(done, len(batches))
        except BaseException:
            client.cancel(futures)
            raise
        return [result for part in results for result in part]

    def _scattered(self, value: Any):
        """The future of ``value`` on every worker, scattered on its first use."""
        key = id(value)
        kept = self._sent.pop(key, None)
        if kept is None or kept[0] is not value:
            kept = (value, self._client.scatter(value, broadcast=True, hash=False))
        self._sent[key] = kept
        while len(self._sent) > SHARED_KEPT:
            del self._sent[next(iter(self._sent))]
        return kept[1]

    def close(self) -> None:
        """Disconnect; a local cluster stops."""
        self._sent.clear()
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
