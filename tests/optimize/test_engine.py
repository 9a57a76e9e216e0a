"""The engine (hybridpm.engine) and the same fronts serially, on a local cluster and on an
external one (a dask scheduler and two dask workers on 127.0.0.1, started here)."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hybridpm.engine import TASKS_PER_WORKER, Cancelled, Engine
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
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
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


@pytest.mark.parametrize("where", ["serial", "local"])
def test_map_keeps_the_order_reports_progress_and_cancels(where, local):
    engine = Engine(workers=1) if where == "serial" else local
    calls = []
    batches = [[1] * 200_000, [2], [3] * 5]
    assert engine.map(sum, batches, progress=lambda d, t: calls.append((d, t))) == [200_000, 2, 15]
    assert calls[-1] == (3, 3) and len(calls) == 3
    assert engine.map(pow, [2, 3], 2) == [4, 9]  # a shared argument
    stop = threading.Event()
    stop.set()
    with pytest.raises(Cancelled):
        engine.map(time.sleep, [0.5] * 4, cancel=stop)


def test_shared_arguments_are_sent_once_and_never_stale(local):
    first, second = np.arange(3.0), np.arange(3.0) + 10
    for _ in range(2):  # the second map reuses what the first sent
        assert [list(r) for r in local.map(np.add, [1.0, 2.0], first)] == [[1, 2, 3], [2, 3, 4]]
    assert [list(r) for r in local.map(np.add, [1.0], second)] == [[11, 12, 13]]
    for k in range(8):  # more shared arguments than the workers keep
        assert list(local.map(np.add, [0.0], np.full(2, float(k)))[0]) == [k, k]


def test_many_batches_go_as_a_few_tasks_per_worker_in_order(local):
    calls = []
    squares = local.map(pow, list(range(40)), 2, progress=lambda d, t: calls.append((d, t)))
    assert squares == [k * k for k in range(40)]
    # One report per task: at most TASKS_PER_WORKER per worker, counting batches.
    assert len(calls) <= TASKS_PER_WORKER * local.workers and calls[-1] == (40, 40)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert local.map(pow, [], 2) == []


def _scheduled(dask_scheduler) -> tuple[int, int]:
    """Tasks waiting on the scheduler, and tasks handed to workers."""
    handed = sum(len(ws.processing) for ws in dask_scheduler.workers.values())
    return len(dask_scheduler.queued), handed


def test_a_local_cluster_hands_every_task_to_a_worker_at_once(local):
    # Handed one at a time, a worker would wait a round trip for each next task.
    tasks = TASKS_PER_WORKER * local.workers  # one batch each
    running = threading.Thread(target=local.map, args=(time.sleep, [0.4] * tasks))
    running.start()
    try:
        seen = []
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and (not seen or seen[-1][1] < tasks):
            seen.append(local._client.run_on_scheduler(_scheduled))
            time.sleep(0.02)
        assert seen[-1] == (0, tasks)
    finally:
        running.join()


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
