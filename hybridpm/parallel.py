"""Run a batch computation over chunks on all cores.

numpy releases the GIL inside its array loops, so threads over cache-sized chunks use every
core without the copies of a process pool.  BLAS is held to one thread meanwhile: its own
threads would otherwise spin on the cores the chunks need.  A process that shares the
machine with other workers (a worker of :mod:`hybridpm.engine`) caps the threads with
:func:`set_max_threads`.  :func:`retain_freed_memory` keeps the memory of freed arrays for
the next ones, for computations that free and allocate the same temporaries chunk after
chunk.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from threadpoolctl import ThreadpoolController

_POOL: ThreadPoolExecutor | None = None
_BLAS: ThreadpoolController | None = None
_MAX_THREADS: int | None = None
_RETAINED = False
_BLAS_HELD = None  # the limiter that holds BLAS to one thread in this process
#: glibc's mallopt parameters and the values of :func:`retain_freed_memory` (bytes).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_TRIM_BYTES, _MMAP_BYTES = 1 << 30, 1 << 26


def set_max_threads(count: int | None) -> None:
    """Use at most ``count`` threads for the chunks from now on (None: one per core)."""
    global _MAX_THREADS, _POOL
    if count is not None and (isinstance(count, bool) or not isinstance(count, int) or count < 1):
        raise ValueError(f"count must be an integer >= 1 or None, got {count!r}")
    if count != _MAX_THREADS and _POOL is not None:
        _POOL.shutdown(wait=False)
        _POOL = None
    _MAX_THREADS = count


def one_thread_per_process() -> None:
    """Chunk threads and BLAS held to one thread in this process, from now on: for a
    worker process of a cluster whose workers already fill the cores (dask's nanny sets
    the BLAS environment variables for the workers it starts; a worker started without one
    does not)."""
    global _BLAS_HELD
    set_max_threads(1)
    if _BLAS_HELD is None:
        _BLAS_HELD = _controller().limit(limits=1, user_api="blas")


def _threads() -> int:
    cores = os.cpu_count() or 1
    return cores if _MAX_THREADS is None else min(cores, _MAX_THREADS)


def _forget_pool() -> None:
    # A forked child inherits the pool object but not its threads: start afresh there.
    global _POOL, _BLAS
    _POOL = _BLAS = None


os.register_at_fork(after_in_child=_forget_pool)


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=_threads(), thread_name_prefix="hybridpm")
    return _POOL


def _controller() -> ThreadpoolController:
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    return _BLAS


@contextmanager
def serial_blas() -> Iterator[None]:
    """BLAS on one thread inside the block.

    For many small dense products and factorisations (a few hundred rows): BLAS's own
    threads cost more there than they gain, many times more on a busy machine.
    """
    with _controller().limit(limits=1, user_api="blas"):
        yield


def for_chunks(work: Callable[[slice], None], n: int, chunk: int) -> None:
    """Call ``work(slice)`` for consecutive slices of ``range(n)`` of at most ``chunk`` items.

    Several slices run at once on threads when there is more than one; ``work`` must
    write only into its own slice of its outputs.
    """
    slices = [slice(start, min(start + chunk, n)) for start in range(0, n, chunk)]
    if len(slices) <= 1 or _threads() == 1:
        for s in slices:
            work(s)
        return
    with _controller().limit(limits=1, user_api="blas"):
        for future in [_pool().submit(work, s) for s in slices]:
            future.result()


def retain_freed_memory() -> bool:
    """Keep freed memory in this process for reuse instead of returning it to the system.

    glibc hands arrays above 128 KB out as fresh pages and returns freed ones (dask's
    workers even trim at 64 KB), so a chunked numpy computation that frees and allocates
    the same temporaries chunk after chunk takes a page fault for every 4 KB it touches:
    about a third of the time of the design evaluation measured on this project's machine.
    Here arrays up to 64 MB come from the heap and up to 1 GB of freed heap is kept, so
    the process holds on to its peak working set.  Once per process; False where the C
    library is not glibc (the setting is then the system's).
    """
    global _RETAINED
    if _RETAINED:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    _RETAINED = bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_BYTES)) and bool(
        mallopt(_M_TRIM_THRESHOLD, _TRIM_BYTES)
    )
    return _RETAINED
