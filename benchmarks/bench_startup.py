"""Start-up: ``hybridpm ik`` of one pose, ``python -m app`` until it prints its URL, and a
refused start (a taken port) until its error; no target set.

Run by hand: ``python benchmarks/bench_startup.py``.  Each program runs as a new process
(as a shell starts it), several times in turns with the baseline, a Python that only
imports numpy; the ratios to that baseline are what a slower or faster host leaves alone.
"""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STARTS = 5
IK = "-m hybridpm.cli ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 2000 0 0 10"


def run_to_exit(args: list[str], code: int = 0) -> float:
    """Wall time (s) of a program from its start to its exit, which must be ``code``."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if proc.returncode != code:
        raise RuntimeError(f"{' '.join(args)} exited with {proc.returncode}: {proc.stderr}")
    return seconds


def app_to_url() -> float:
    """Wall time (s) of ``python -m app`` from its start until it prints its URL."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--port", "0"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        for line in proc.stdout:
            if re.search(r"running at http://", line):
                return time.perf_counter() - t0
        raise RuntimeError("the app stopped before it printed its URL")
    finally:
        proc.terminate()
        proc.wait(30)


def main() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = str(taken.getsockname()[1])
        cases = {
            "baseline: python -c 'import numpy'": lambda: run_to_exit(["-c", "import numpy"]),
            "hybridpm ik of one pose": lambda: run_to_exit(IK.split()),
            "python -m app until its URL": app_to_url,
            "a refused start (taken port)": lambda: run_to_exit(["-m", "app", "--port", port], 2),
        }
        times = {name: [] for name in cases}
        for _ in range(STARTS):  # in turns, so that the host's changes reach every case
            for name, start in cases.items():
                times[name].append(start())
    base = np.median(next(iter(times.values())))
    for name, values in times.items():
        median = np.median(values)
        print(f"{name:38s} median {median:5.2f} s  (best {min(values):5.2f} s)  x{median / base:4.1f}")


if __name__ == "__main__":
    main()
