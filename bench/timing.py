"""Timing helpers shared by the benchmark modules."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeat: int = 5) -> float:
    """Median wall time (s) of fn() over `repeat` calls (fn must block until its work is done)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def first_call_time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0
