"""Shared timing helpers for the benchmarks: interleaved rounds, medians, ratios."""

from __future__ import annotations

import argparse
import random
import statistics
import time
from collections.abc import Callable

Case = tuple[str, Callable[[], object], int]  # name, function, items processed per call


#: Clocks a benchmark may time with: wall time, or the CPU time of the whole process (all
#: its threads), which on a machine shared with other work counts the work done, not the
#: time spent waiting for a core.
CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.process_time}


def add_clock_option(ap: argparse.ArgumentParser) -> None:
    """The ``--clock`` option of a benchmark's command line (one of :data:`CLOCKS`)."""
    ap.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="cpu",
        help="time by the process's CPU time (default: a shared machine's load does not count)"
        " or by the wall clock",
    )


def samples(
    cases: list[Case], rounds: int = 7, seed: int = 0, clock: str = "wall"
) -> dict[str, list[float]]:
    """Items/s of each case in each of ``rounds`` shuffled, interleaved rounds (round order)."""
    now = CLOCKS[clock]
    rng = random.Random(seed)
    for _, fn, _ in cases:  # warm up (compilation, caches)
        fn()
    rates: dict[str, list[float]] = {name: [] for name, _, _ in cases}
    for _ in range(rounds):
        order = list(cases)
        rng.shuffle(order)
        for name, fn, items in order:
            t0 = now()
            fn()
            rates[name].append(items / (now() - t0))
    return rates


def measure(
    cases: list[Case], rounds: int = 7, seed: int = 0, clock: str = "wall"
) -> dict[str, float]:
    """Median items/s of each case over ``rounds`` shuffled, interleaved rounds."""
    return {name: statistics.median(r) for name, r in samples(cases, rounds, seed, clock).items()}


def paired_ratio(a: list[float], b: list[float]) -> tuple[float, float, float]:
    """Median, lowest and highest of the per-round ratios ``a / b`` (same rounds)."""
    r = [x / y for x, y in zip(a, b, strict=True)]
    return statistics.median(r), min(r), max(r)


def table(rates: dict[str, float], baseline: str, unit: str = "scans/s") -> str:
    """A Markdown table of rates and their ratio to ``baseline``."""
    lines = [f"| case | {unit} | vs {baseline} |", "|---|---:|---:|"]
    for name, r in rates.items():
        lines.append(f"| {name} | {r:,.0f} | {r / rates[baseline]:.1f}x |")
    return "\n".join(lines)
