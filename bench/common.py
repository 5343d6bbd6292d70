"""Timing helpers shared by the benchmarks: medians and percentiles of repeated calls."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def time_calls(fn: Callable[[], object], repeats: int, warmup: int = 20) -> np.ndarray:
    """Wall time of each of ``repeats`` calls (s), after ``warmup`` untimed calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out


def summary_us(times_s: np.ndarray) -> str:
    return f"median {np.median(times_s) * 1e6:8.1f} us   p99 {np.percentile(times_s, 99) * 1e6:8.1f} us"
