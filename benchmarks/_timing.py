"""Shared timing helpers for the benchmarks: interleaved rounds, medians, ratios."""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Callable

Case = tuple[str, Callable[[], object], int]  # name, function, items processed per call


def measure(cases: list[Case], rounds: int = 7, seed: int = 0) -> dict[str, float]:
    """Median items/s of each case over ``rounds`` shuffled, interleaved rounds."""
    rng = random.Random(seed)
    for _, fn, _ in cases:  # warm up (compilation, caches)
        fn()
    rates: dict[str, list[float]] = {name: [] for name, _, _ in cases}
    for _ in range(rounds):
        order = list(cases)
        rng.shuffle(order)
        for name, fn, items in order:
            t0 = time.perf_counter()
            fn()
            rates[name].append(items / (time.perf_counter() - t0))
    return {name: statistics.median(r) for name, r in rates.items()}


def table(rates: dict[str, float], baseline: str, unit: str = "scans/s") -> str:
    """A Markdown table of rates and their ratio to ``baseline``."""
    lines = [f"| case | {unit} | vs {baseline} |", "|---|---:|---:|"]
    for name, r in rates.items():
        lines.append(f"| {name} | {r:,.0f} | {r / rates[baseline]:.1f}x |")
    return "\n".join(lines)
