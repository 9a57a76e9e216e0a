"""A shared server under load: how long one user's pose change takes to show.

Run by hand from the checkout: ``python benchmarks/bench_load.py [--changes N]``.  The app
runs in its own process (``python -m app`` on a free port, 127.0.0.1); raw websocket clients
(``tests/rawclient.py``, no browser) move the ``x`` slider and time the change until their
``Pistons`` readout shows it, as a person would see it.  Three cases:

1. one client alone (the baseline of this run);
2. 20 clients changing their poses at once;
3. one client while 19 others run the demonstration, whose frame rates are printed too.

The issue's target for case 3 is at most 150 ms at the 95th percentile on this 2-core
machine, the demonstrations slowing down (fewer frames) rather than the user.
"""

from __future__ import annotations

import argparse
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from rawclient import AppClient  # noqa: E402

TARGET_P95 = 0.150
READY = ("Slider", "x")
READOUT = ("Text", "Pistons")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int) -> subprocess.Popen:
    server = subprocess.Popen(
        [sys.executable, "-m", "app", "--port", str(port), "--max-sessions", "24"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return server
        except OSError:
            time.sleep(0.2)
    server.kill()
    raise SystemExit("the app did not start")


def connect(port: int, n: int) -> list[AppClient]:
    clients = [AppClient(port) for _ in range(n)]
    for c in clients:
        if not c.wait(lambda c: c.value(*READOUT) not in (None, "") and READY in c.uuids, 120):
            raise SystemExit("a client got no session")
    return clients


def pose_changes(client: AppClient, count: int, rng: np.random.Generator) -> list[float]:
    """Seconds from each ``x`` change sent until the Pistons readout changed."""
    latencies = []
    for _ in range(count):
        before = client.value(*READOUT)
        client.set(*READY, float(np.round(rng.uniform(-400, 400), 1)))
        t0 = time.perf_counter()
        if not client.wait(lambda c, before=before: c.value(*READOUT) != before, 10):
            latencies.append(float("inf"))
            continue
        latencies.append(time.perf_counter() - t0)
        time.sleep(rng.uniform(0.05, 0.15))  # a person's pace between two changes
    return latencies


def together(clients: list[AppClient], count: int) -> list[float]:
    results: list[list[float]] = [[] for _ in clients]

    def run(k: int) -> None:
        results[k] = pose_changes(clients[k], count, np.random.default_rng(k))

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(clients))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return [x for r in results for x in r]


def summary(name: str, latencies: list[float], baseline: float | None = None) -> float:
    ms = np.array(latencies) * 1e3
    p50, p95 = np.percentile(ms, 50), np.percentile(ms, 95)
    lost = int(np.sum(~np.isfinite(ms)))
    ratio = f"  p50 {p50 / baseline:5.1f}x the lone client" if baseline else ""
    print(f"{name:38s} p50 {p50:7.1f} ms  p95 {p95:7.1f} ms  lost {lost}{ratio}")
    return float(p50)


def demo_rates(clients: list[AppClient], seconds: float) -> list[float]:
    """Readout updates per second each demonstrating client receives."""
    start = [c.windows for c in clients]
    time.sleep(seconds)
    return [(c.windows - s) / seconds for c, s in zip(clients, start, strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--changes", type=int, default=40, help="pose changes per client")
    args = parser.parse_args()
    port = free_port()
    server = start_server(port)
    try:
        lone = connect(port, 1)[0]
        base = summary("1 client", pose_changes(lone, args.changes, np.random.default_rng(0)))
        crowd = [lone, *connect(port, 19)]
        summary("20 clients at once", together(crowd, max(args.changes // 4, 5)), base)
        for c in crowd[1:]:
            c.set("Checkbox", "Demonstration", True)
        time.sleep(3.0)
        rates = demo_rates(crowd[1:], 3.0)
        latencies = pose_changes(lone, args.changes, np.random.default_rng(1))
        p95 = float(np.percentile(latencies, 95))
        summary("1 client, 19 demonstrations running", latencies, base)
        after = demo_rates(crowd[1:], 3.0)
        print(
            f"{'demonstration updates per second':38s} median {statistics.median(rates):5.1f}"
            f" (min {min(rates):.1f}) before, {statistics.median(after):5.1f} while measured"
        )
        verdict = "meets" if p95 <= TARGET_P95 else "misses"
        print(f"target: p95 <= {TARGET_P95 * 1e3:.0f} ms with 19 demonstrations: {verdict} it")
        for c in crowd:
            c.close()
    finally:
        server.terminate()
        server.wait(10)


if __name__ == "__main__":
    main()
