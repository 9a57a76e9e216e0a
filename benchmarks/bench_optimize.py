"""Design optimisation: evaluations per second, the speed-up from 1 to 2 workers, and the
wall time of the worked example.

Run by hand: ``python benchmarks/bench_optimize.py [--against REV] [--quick]``.  Targets: at
least 2,000 design evaluations per second for a 1,000-pose task with efforts (on two
cores), the worked example (``assets/tasks/circle_tilt.json``) in at most 60 s.  The
baseline, measured in the same run, is the re-check of one design with the ordinary core
functions (:class:`hybridpm.optimize.DesignCheck`), design by design.  The first
evaluation in a process compiles the numba kernels or loads them from numba's on-disk
cache; both are measured in fresh processes (the compilation with an empty cache
directory).  The serial engine and the local cluster of 2 workers take turns, pass by
pass, and a map of two trivial batches gives the engine's own cost per map.

``--against REV`` also measures the batch evaluation of the code of revision REV (``git
archive`` into a temporary directory; its kernels compile there once): two processes,
one per version, evaluate the same designs in turns, so that the other work on the
machine weighs on both alike; the best of the rounds of each and their ratio are printed.
``--quick`` leaves out the first-evaluation timings, the engine and the worked example.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import best_of

from hybridpm.engine import Engine
from hybridpm.optimize import DesignCheck, load_task, optimize
from hybridpm.optimize.batch import prepare
from hybridpm.optimize.search import BLOCK, evaluate_block

TARGET_RATE = 2000
TARGET_EXAMPLE = 60.0
EXAMPLE = Path(__file__).resolve().parents[1] / "assets" / "tasks" / "circle_tilt.json"
#: A 1,000-pose task with efforts: a circle of 1,000 samples, the reachability and
#: conditioning requirements and three objectives.
TASK = {
    "trajectory": "circle:300:2",
    "samples": 1000,
    "load": {"mass": 100, "payload": 20},
    "requirements": {"min_conditioning": 0.05},
    "variables": {"inner_radius": [800, 1200], "outer_radius": [1400, 2000]},
    "objectives": ["footprint", "peak_torque", "peak_force"],
}
DESIGNS = 256
#: Passes over the designs of which the shortest counts: the other work sharing the two
#: cores only ever slows a pass down, by 30% and more in the passes it hits.
PASSES = 10
#: The first evaluation of a fresh process, timed (printed in seconds).
_FIRST_CALL = f"""
import sys, time
sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})
import numpy as np
from bench_optimize import TASK
from hybridpm.optimize import load_task
from hybridpm.optimize.batch import prepare
from hybridpm.optimize.search import evaluate_block
task = load_task(TASK)
prepared = prepare(task, ["footprint", "peak_torque", "peak_force"])
block = np.random.default_rng(1).uniform(*task.bounds, (8, 2))
start = time.perf_counter()
evaluate_block(block, prepared)
first = time.perf_counter() - start
start = time.perf_counter()
evaluate_block(block, prepared)
print(first - (time.perf_counter() - start))
"""


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min), {fifteen:.2f} (15 min)"


def _first_call(cache_dir: str | None = None) -> float:
    """Seconds the first evaluation of a fresh process takes beyond the second one."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run(
        [sys.executable, "-c", _FIRST_CALL], env=env, check=True, capture_output=True, text=True
    )
    return float(out.stdout.split()[-1])


def _blocks():
    """The benchmark task prepared and its DESIGNS designs in blocks of BLOCK."""
    task = load_task(TASK)
    prepared = prepare(task, ["footprint", "peak_torque", "peak_force"])
    X = np.random.default_rng(1).uniform(*task.bounds, (DESIGNS, 2))
    blocks = [X[s : s + BLOCK] for s in range(0, DESIGNS, BLOCK)]
    evaluate_block(blocks[0], prepared)  # warm-up
    return task, prepared, X, blocks


def _serve() -> None:
    """One pass over the blocks per line read, printing its designs per second."""
    _, prepared, _, blocks = _blocks()
    print("ready", flush=True)
    for _ in sys.stdin:
        seconds = best_of(lambda: [evaluate_block(b, prepared) for b in blocks], repeat=1)
        print(DESIGNS / seconds, flush=True)


def _against(rev: str, rounds: int = 7) -> None:
    """The batch evaluation of this checkout and of revision ``rev``, in turns."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(root), "archive", rev, "hybridpm"], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        procs = {
            label: subprocess.Popen(
                [sys.executable, __file__, "--serve"],
                env={**os.environ, "PYTHONPATH": tree},
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            for label, tree in (("now", str(root)), (rev, tmp))
        }
        try:
            for proc in procs.values():  # imports, compilation or cache load, warm-up
                assert proc.stdout.readline().strip() == "ready"
            rates = {label: [] for label in procs}
            for _ in range(rounds):
                for label, proc in procs.items():
                    proc.stdin.write("go\n")
                    proc.stdin.flush()
                    rates[label].append(float(proc.stdout.readline()))
        finally:
            for proc in procs.values():
                proc.stdin.close()
                proc.wait()
    best = {label: max(r) for label, r in rates.items()}
    for label, rate in best.items():
        per_pair = 1e9 / rate / TASK["samples"]
        print(f"batch evaluation at {label}: {rate:,.0f} designs/s ({per_pair:.0f} ns per pair)")
    print(f"ratio now / {rev}: x{best['now'] / best[rev]:.2f} (best of {rounds} rounds in turns)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--against", metavar="REV", help="revision to compare the batch with")
    parser.add_argument("--quick", action="store_true", help="the batch evaluation only")
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        _serve()
        return
    print(f"machine: {os.cpu_count()} cores, {_load()} (other work shares the cores)")
    if not args.quick:
        with tempfile.TemporaryDirectory() as empty:
            compiled = _first_call(empty)
        cached = _first_call()
        print(
            f"first evaluation in a process: {compiled:.1f} s compiling the numba kernels "
            f"(empty cache), {cached:.2f} s loading them from the cache (once per process "
            "and worker)"
        )
    task, prepared, X, blocks = _blocks()
    cpu = time.process_time()
    seconds = best_of(lambda: [evaluate_block(b, prepared) for b in blocks], repeat=PASSES)
    cpu = (time.process_time() - cpu) / PASSES
    serial = DESIGNS / seconds
    loop = best_of(lambda: [DesignCheck(task.design(x), task).violations() for x in X[:8]], 1)
    baseline = 8 / loop
    print(f"task: {len(task.poses)} poses with efforts, {DESIGNS} designs in blocks of {BLOCK}")
    print(f"baseline, core functions design by design: {baseline:,.0f} designs/s")
    print(
        f"batch evaluation, 1 process: {serial:,.0f} designs/s (x{serial / baseline:.1f}); "
        f"{DESIGNS / cpu:,.0f} designs per CPU second ({cpu / DESIGNS / len(task.poses) * 1e9:.0f}"
        " ns per design and pose)"
    )
    if args.against:
        _against(args.against)
    if args.quick:
        print(f"machine at the end: {_load()}")
        return
    # The two engines take turns, pass by pass, so that the other work on the machine
    # weighs on both alike.
    with Engine(workers=1) as serial, Engine(workers=2) as cluster:
        cluster.map(evaluate_block, blocks[:2], prepared)  # start the workers' imports
        best = {1: np.inf, 2: np.inf}
        for _ in range(PASSES):
            for workers, engine in ((1, serial), (2, cluster)):
                t = best_of(lambda e=engine: e.map(evaluate_block, blocks, prepared), 1)
                best[workers] = min(best[workers], t)
        # What a map costs beyond its batches: two trivial ones, one per worker.
        trivial = sorted(best_of(lambda: cluster.map(pow, [1, 2], 2), 1) for _ in range(50))
    rates = {workers: DESIGNS / t for workers, t in best.items()}
    for workers, rate in rates.items():
        kind = "serial" if workers == 1 else "local cluster"
        verdict = "meets" if rate >= TARGET_RATE else "MISSES"
        print(
            f"engine, {workers} worker{'s' if workers > 1 else ''} ({kind}): "
            f"{rate:,.0f} designs/s ({verdict} {TARGET_RATE:,})"
        )
    print(f"speed-up from 1 to 2 workers: x{rates[2] / rates[1]:.2f}")
    print(
        f"a map's own cost on the local cluster (two trivial batches): median "
        f"{trivial[25] * 1e3:.1f} ms, best {trivial[0] * 1e3:.1f} ms"
    )
    example = load_task(EXAMPLE)
    start = time.perf_counter()
    result = optimize(example)
    wall = time.perf_counter() - start
    verdict = "meets" if wall <= TARGET_EXAMPLE else "MISSES"
    print(
        f"worked example: {result.evaluations} designs x {len(example.poses)} poses on "
        f"{result.workers} workers in {wall:.1f} s, cluster start included ({verdict} "
        f"{TARGET_EXAMPLE:.0f} s); front of {len(result.front)} designs"
    )
    print(f"machine at the end: {_load()}")


if __name__ == "__main__":
    main()
