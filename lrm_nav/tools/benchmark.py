"""Timing for the scripts/bench_* benchmarks (never for tests: performance claims live in benchmarks)."""

from __future__ import annotations

import statistics
import time


def median_ms(fn, repeats: int, warmup: bool = True) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls, in milliseconds (after one warm-up call)."""
    if warmup:
        fn()  # caches, allocator, lazy imports
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3
