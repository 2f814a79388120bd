"""Timing helpers shared by the benchmark scripts (wall clock, results forced to completion)."""

from __future__ import annotations

import time

import jax


def best_of(fn, repeat=5, number=1):
    """Best mean seconds per call of ``fn()`` over ``repeat`` runs of ``number`` calls each."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            jax.block_until_ready(fn())
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def timed_first(fn):
    """Seconds of one call of ``fn()`` (compilation included, on a first call) and its result."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn())
    return time.perf_counter() - t0, out
