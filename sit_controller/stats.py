"""Latency statistics with the machine noise visible: percentiles per round, then median and spread."""
from __future__ import annotations

import math

import numpy as np


def percentile_summary(samples_us: np.ndarray, rounds: int = 5) -> dict:
    """p50/p90/p99/max of all samples, and the spread of p50 and p99 over `rounds` equal slices.

    The spread (min-max of the per-round percentile) shows how much of a figure is machine noise.
    """
    samples_us = np.asarray(samples_us, dtype=float)
    slices = [s for s in np.array_split(samples_us, rounds) if s.size]
    p50_rounds = [float(np.percentile(s, 50)) for s in slices]
    p99_rounds = [float(np.percentile(s, 99)) for s in slices]
    return {
        'n': int(samples_us.size),
        'p50': float(np.percentile(samples_us, 50)),
        'p90': float(np.percentile(samples_us, 90)),
        'p99': float(np.percentile(samples_us, 99)),
        'max': float(samples_us.max()),
        'p50_spread': [min(p50_rounds), max(p50_rounds)],
        'p99_spread': [min(p99_rounds), max(p99_rounds)],
    }


def figure_at(results: dict | None, *path) -> float:
    """results[path[0]][path[1]]... of a benchmark's nested results; NaN where any step is missing."""
    for key in path:
        if not isinstance(results, dict) or results.get(key) is None:
            return math.nan
        results = results[key]
    return results
