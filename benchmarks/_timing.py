"""Timing shared by the benchmarks: the best of several wall-clock runs (the least disturbed by
the rest of the machine, which is what a ratio against a baseline in the same run should compare)."""

from __future__ import annotations

import time


def best_seconds(f, *, repeat: int) -> float:
    """min over ``repeat`` calls of f() of its wall-clock time (s)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best
