"""Opening a 49 MB ``.ikd`` file from bytes (an upload): target a few seconds (<= 5 s),
peak memory at most a small multiple (<= 2x) of the file's size.

Run by hand: ``python benchmarks/bench_ikd.py``.  The file holds 210,000 samples of 13
random numbers in the shortest repr form, as the app writes them.  The baseline, measured
in the same run, is the reader before it parsed a block at a time, on its route for a valid
file: the whole upload decoded to one string, its line ends replaced, split into lines, the
body joined again, searched for a character outside the number syntax and read by
``numpy.loadtxt`` from one ``StringIO``.  Peak memory is what
``tracemalloc`` counts above the bytes already held (numpy reports its arrays to it).
"""

from __future__ import annotations

import io
import re
import time
import tracemalloc

import numpy as np

from hybridpm import Design
from hybridpm.io.ikd import format_ikd, read_ikd

ROWS, TARGET_S, TARGET_MEMORY = 210_000, 5.0, 2.0


def whole_text_reader(data: bytes) -> np.ndarray:
    """The samples as the former reader got them: copies of the whole text."""
    text = data.decode("utf-8").removeprefix("\ufeff").replace("\r\n", "\n")
    lines = text.split("\n")
    body = next(i for i, line in enumerate(lines) if line and not line.startswith("#"))
    body = "\n".join(lines[body:])
    assert re.search(r"[^0-9eE+\-. \t\n]", body) is None
    return np.loadtxt(io.StringIO(body), comments=None, ndmin=2)


def measured(fn, data: bytes) -> tuple[float, float, object]:
    """Wall time (s) of one ``fn(data)``, its peak traced memory (bytes, in a second call:
    tracing slows it down) and its result."""
    t0 = time.perf_counter()
    result = fn(data)
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    fn(data)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return seconds, peak, result


def main() -> None:
    rng = np.random.default_rng(0)
    samples = rng.normal(0.0, 1000.0, (ROWS, 13))
    samples[:, 0] = np.arange(ROWS) / 100.0
    data = format_ikd(Design(1000.0, 1500.0, 2000.0), samples).encode()
    size = len(data)
    print(f"{size / 1e6:.1f} MB, {ROWS:,} samples")
    seconds, peak, result = measured(read_ikd, data)
    base_s, base_peak, base = measured(whole_text_reader, data)
    assert np.array_equal(result.samples, samples) and np.array_equal(base, samples)
    verdict_s = "meets" if seconds <= TARGET_S else "MISSES"
    verdict_m = "meets" if peak <= TARGET_MEMORY * size else "MISSES"
    print(
        f"read_ikd (blocks of lines): {seconds:5.2f} s ({verdict_s} {TARGET_S:g} s), "
        f"peak {peak / 1e6:6.1f} MB = {peak / size:.2f} x the file ({verdict_m} "
        f"{TARGET_MEMORY:g} x)"
    )
    print(
        f"baseline (whole text):      {base_s:5.2f} s (x{base_s / seconds:.1f}), "
        f"peak {base_peak / 1e6:6.1f} MB = {base_peak / size:.2f} x the file "
        f"(x{base_peak / peak:.1f})"
    )


if __name__ == "__main__":
    main()
