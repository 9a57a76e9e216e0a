"""The engine (hybridpm.engine) and the same fronts serially, on a local cluster and on an
external one (a dask scheduler and two dask workers on 127.0.0.1, started here)."""

from __future__ import annotations

import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hybridpm.engine import Cancelled, Engine
from hybridpm.optimize import load_task, optimize

ROOT = Path(__file__).resolve().parents[2]
TASK = {
    "poses": [[0, 0, 2000, 0, 0, 0], [300, -200, 1800, 10, -5, 20]],
    "requirements": {"min_conditioning": 0.05},
    "variables": {"inner_radius": [500, 1500], "outer_radius": [800, 2500]},
    "objectives": ["footprint", "conditioning"],
    "search": {"population": 12, "generations": 3, "seed": 7},
}


@pytest.fixture
def local(local_engine):
    return local_engine


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def external():
    """A scheduler and two single-threaded workers on loopback, stopped at the end."""
    dask = shutil.which("dask") or pytest.fail("the dask command is not installed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {
        **os.environ,
        # This file's batch functions (_nap) too.
        "PYTHONPATH": os.pathsep.join(
            [str(ROOT), str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]
        ),
    }
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    procs = [
        subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            **quiet,
        )
    ]
    for _ in range(2):
        procs.append(
            subprocess.Popen(
                [
                    dask,
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                **quiet,
            )
        )
    try:
        deadline = time.monotonic() + 30
        engine = None
        while engine is None:
            try:
                engine = Engine(scheduler=address, timeout=2)
            except ValueError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        engine.wait_for_workers(2, timeout=30)
        yield engine
        engine.close()
    finally:
        # A dask worker that is terminated tries to reach its scheduler for seconds before
        # it exits; nothing of the cluster's own shutdown is under test.
        for p in procs:
            p.kill()
            p.wait()


def _nap(seconds: float) -> int:
    """Sleep, then say which process did: a batch for the workers."""
    time.sleep(seconds)
    return os.getpid()


def _touch(path: str, seconds: float = 0.2) -> None:
    """A batch that leaves a trace, then takes a while."""
    Path(path).touch()
    time.sleep(seconds)


@pytest.mark.parametrize("where", ["serial", "local"])
def test_map_keeps_the_order_reports_progress_and_cancels(where, local):
    engine = Engine(workers=1) if where == "serial" else local
    calls = []
    batches = [[1] * 200_000, [2], [3] * 5]
    assert engine.map(sum, batches, progress=lambda d, t: calls.append((d, t))) == [200_000, 2, 15]
    # A report per batch serially, per run of batches on a cluster (one per worker thread).
    assert calls[-1] == (3, 3) and len(calls) == (3 if where == "serial" else 2)
    assert [d for d, _ in calls] == sorted(set(d for d, _ in calls))
    assert engine.map(pow, [2, 3], 2) == [4, 9]  # a shared argument
    stop = threading.Event()
    stop.set()
    with pytest.raises(Cancelled):
        engine.map(time.sleep, [0.5] * 4, cancel=stop)


def test_the_functions_own_errors_come_back_as_raised(local):
    with pytest.raises(ValueError, match="math domain error") as raised:
        local.map(math.sqrt, [4.0, -1.0])
    assert "raised on a dask worker" in "".join(raised.value.__notes__)
    # An OSError of the function is its own, not a lost worker's: not sent again.
    with pytest.raises(FileNotFoundError):
        local.map(os.stat, ["/no/such/path"])
    assert local.map(math.sqrt, [4.0, 9.0]) == [2.0, 3.0]


def test_a_cancelled_map_skips_the_batches_not_begun(local, tmp_path):
    paths = [str(tmp_path / str(k)) for k in range(20)]
    stop = threading.Event()

    def cancel_once_begun(*_):
        while not any(Path(p).exists() for p in paths):
            time.sleep(0.01)
        stop.set()

    threading.Thread(target=cancel_once_begun, daemon=True).start()
    with pytest.raises(Cancelled):
        local.map(_touch, paths, cancel=stop)
    local.map(_nap, [0.0] * local.workers)  # queued behind the cancelled runs: they are over
    begun = sum(Path(p).exists() for p in paths)
    # Each worker thread had 10 batches: one or two begun before the cancellation came.
    assert 1 <= begun <= 2 * local.workers


def test_a_long_map_reports_the_batches_done_while_its_runs_go_on(local):
    calls = []
    naps = local.map(_nap, [0.25] * 12, progress=lambda d, t: calls.append((d, t)))
    assert len(naps) == 12 and calls[-1] == (12, 12)
    done = [d for d, _ in calls]
    # Two runs of 1.5 s each, asked every PROGRESS_SECONDS: batches done within the runs.
    assert done == sorted(set(done)) and any(d % 6 for d in done)


def test_shared_arguments_are_sent_once_and_never_stale(local):
    first, second = np.arange(3.0), np.arange(3.0) + 10
    for _ in range(2):  # the second map reuses what the first sent
        assert [list(r) for r in local.map(np.add, [1.0, 2.0], first)] == [[1, 2, 3], [2, 3, 4]]
    assert [list(r) for r in local.map(np.add, [1.0], second)] == [[11, 12, 13]]
    for k in range(8):  # more shared arguments than the workers keep
        assert list(local.map(np.add, [0.0], np.full(2, float(k)))[0]) == [k, k]


def test_many_batches_go_as_one_run_per_worker_thread_in_order(local):
    calls = []
    squares = local.map(pow, list(range(40)), 2, progress=lambda d, t: calls.append((d, t)))
    assert squares == [k * k for k in range(40)]
    assert len(calls) == local.workers and calls[-1] == (40, 40)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert local.map(pow, [], 2) == []


def _tasks(dask_scheduler) -> int:
    return len(dask_scheduler.tasks)


def test_every_map_uses_every_worker_without_tasks_on_the_scheduler(local):
    # Tasks of one kind were handed to one worker in runs: after a few maps, every one.
    client = local._client
    local.map(_nap, [0.0])
    tasks = client.run_on_scheduler(_tasks)  # the runners
    for _ in range(10):
        assert len(set(local.map(_nap, [0.01] * 8))) == local.workers == 2
    assert client.run_on_scheduler(_tasks) == tasks == local.workers


def _http_addresses(dask_scheduler) -> list:
    return [sock.getsockname()[:2] for sock in dask_scheduler.http_server._sockets.values()]


def test_a_local_clusters_http_routes_listen_on_loopback_at_a_free_port(local):
    addresses = local._client.run_on_scheduler(_http_addresses)
    assert addresses and all(host == "127.0.0.1" and port != 8787 for host, port in addresses)


def test_engine_arguments_are_checked():
    with pytest.raises(ValueError, match="either scheduler or workers"):
        Engine(workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        Engine(workers=0)
    assert Engine(workers=1).serial and Engine(workers=1).workers == 1


def _front(result) -> np.ndarray:
    rows = [
        [f.design.inner_radius, f.design.outer_radius, *f.objectives.values()] for f in result.front
    ]
    return np.array(rows)


def test_the_same_seed_gives_the_same_front_serially_locally_and_on_an_external_cluster(
    local, external
):
    task = load_task(TASK)
    serial = optimize(task, workers=1)
    on_local = optimize(task, engine=local)
    on_external = optimize(task, engine=external)
    assert len(serial.front) >= 3
    assert on_local.workers == 2 and on_external.workers == 2
    np.testing.assert_array_equal(_front(serial), _front(on_local))
    np.testing.assert_array_equal(_front(serial), _front(on_external))
    assert serial.evaluations == on_local.evaluations == on_external.evaluations
    assert sys.modules["hybridpm"].__file__.startswith(str(ROOT))


def test_a_run_whose_worker_is_lost_goes_to_another_worker(external):
    # Last of the file: the external cluster's workers are killed for good.
    first = external.map(_nap, [0.0] * external.workers)  # a pid per worker, in the runs' order
    done = []
    running = threading.Thread(target=lambda: done.append(external.map(_nap, [0.3] * 8)))
    running.start()
    time.sleep(0.5)  # both runs begun
    os.kill(first[0], signal.SIGKILL)
    running.join(timeout=60)
    # The killed worker's run was done again by the other; its own run was not disturbed.
    assert done and done[0] == [first[1]] * 8
    assert external.map(_nap, [0.0] * 4) == [first[1]] * 4 and external.workers == 1
    # Then the other, between two maps: the next map, which has a new shared argument to
    # send it first, ends with an error, not a wait for ever.
    os.kill(first[1], signal.SIGKILL)
    with pytest.raises(ConnectionError, match="was lost|has had no workers"):
        external.map(np.add, [1.0, 2.0], np.arange(2.0))
