"""Timing helpers for benchmarks: medians over repetitions, never a timed test."""
from __future__ import annotations

import statistics
import time


def measure(fn, reps: int = 20, warmup: int = 2) -> dict:
    """Call ``fn()`` ``warmup`` times, then time ``reps`` calls; seconds per call.

    Returns ``{"median", "mean", "sd", "min", "reps", "samples"}``.

    >>> stats = measure(lambda: sum(range(100)), reps=5, warmup=1)
    >>> stats["reps"], stats["median"] > 0
    (5, True)
    """
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return {
        "median": statistics.median(samples),
        "mean": statistics.fmean(samples),
        "sd": statistics.stdev(samples) if len(samples) > 1 else 0.0,
        "min": min(samples),
        "reps": reps,
        "samples": samples,
    }


def row(name: str, seconds: float, reps: int, unit: str = "ms", **extra) -> dict:
    """A benchmark row with ``seconds`` shown in ``unit`` (s, ms or us)."""
    scale = {"s": 1.0, "ms": 1e3, "us": 1e6}[unit]
    return {"name": name, "median": seconds * scale, "unit": unit, "reps": reps, **extra}


def ratio_row(name: str, numerator: float, denominator: float, reps: int, **extra) -> dict:
    """A side-by-side comparison row: ``numerator / denominator`` measured in one run."""
    return {"name": name, "median": numerator / denominator, "unit": "x", "reps": reps, **extra}
