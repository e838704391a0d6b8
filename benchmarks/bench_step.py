"""Speed of streaming ``step`` (one scan a call) for both models, in one run.

Run: ``.venv/bin/python benchmarks/bench_step.py`` (from any folder). Times, in shuffled,
interleaved rounds, a loop of single-scan calls of:

* ``NoveltyFilter.step`` (10x10 map, 16 inputs, learning) and ``GrowingNoveltyFilter.step``
  (16 inputs, 100 nodes grown full first, learning), each on uniform random scans;
* the same compiled kernels called directly with the arguments ``step`` passes them (what a
  call costs without the Python around it: the floor of ``step``'s overhead);
* a compiled function of one array that returns its first entry (the cost of a numba call
  alone: a fixed reference, whatever the kernels' arguments).

Prints the load average, Markdown tables of calls/s (median and range over rounds), the
per-round ratios of each ``step`` to its kernel and to the fixed reference, and whether the
targets are met: ``NoveltyFilter.step`` >= 500,000 calls/s, ``GrowingNoveltyFilter.step``
>= 250,000 calls/s. Absolute rates on a shared machine lie; run it alone.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from any folder
from benchmarks._timing import Case, add_clock_option, paired_ratio, samples
from habsom import NoveltyFilter
from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter

SOM = "NoveltyFilter.step"
SOM_K = "SOM kernel, called directly"
GWR = "GrowingNoveltyFilter.step"
GWR_K = "GWR kernel, called directly"
NOP = "numba call of one array (reference)"
TARGETS = {SOM: 500_000.0, GWR: 250_000.0}


@njit(nogil=True)
def _first(a: NDArray[np.float64]) -> float:
    """The cheapest compiled call of one array: its first entry."""
    return float(a[0])


def _loop(
    fn: Callable[[NDArray[np.float64]], object], rows: list[NDArray[np.float64]]
) -> Callable[[], None]:
    """A call of ``fn`` on each of ``rows`` in turn."""

    def run() -> None:
        for x in rows:
            fn(x)

    return run


def cases(n: int) -> list[Case]:
    """Every case on its own model and ``n`` scans, in the order of the report."""
    rng = np.random.default_rng(0)
    rows = list(rng.random((n, 16)))
    w0 = rng.random((10, 10, 16))
    som, som_k = NoveltyFilter.from_weights(w0), NoveltyFilter.from_weights(w0)
    grown = GrowingNoveltyFilter(16, seed=0, max_nodes=100, firing_threshold=0.3)
    grown.process(rng.random((5000, 16)))
    gwr, gwr_k = grown.copy(), grown.copy()
    out: list[tuple[str, Callable[[NDArray[np.float64]], object]]] = [
        (SOM, som.step),
        (SOM_K, som_kernel(som_k)),
        (GWR, gwr.step),
        (GWR_K, gwr_kernel(gwr_k)),
        (NOP, _first),
    ]
    return [(name, _loop(fn, rows), n) for name, fn in out]


def som_kernel(f: NoveltyFilter) -> Callable[[NDArray[np.float64]], object]:
    """``f``'s step kernel, called as :meth:`NoveltyFilter.step` calls it, learning."""
    kernel, fbuf, ibuf = f._kl.step, f._fbuf, f._ibuf
    return lambda x: kernel(fbuf, ibuf, x, True, True)


def gwr_kernel(g: GrowingNoveltyFilter) -> Callable[[NDArray[np.float64]], object]:
    """``g``'s step kernel, called as :meth:`GrowingNoveltyFilter.step` calls it, learning."""
    from habsom.models.gwr import _kernels as K

    kernel, fbuf, ibuf, alive = K.step, g._fbuf, g._ibuf, g._alive
    return lambda x: kernel(fbuf, ibuf, alive, x, True, True)


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"{one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def report(n: int, rounds: int, clock: str) -> str:
    """The Markdown report of one run."""
    load_before = _load()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)  # the GWR is full: a warning, once
        s = samples(cases(n), rounds=rounds, clock=clock)
    load_after = _load()
    med = {k: statistics.median(v) for k, v in s.items()}
    out = [
        f"{rounds} interleaved rounds of {n:,} calls per case, timed by the {clock} clock; "
        f"load average {load_before} before, {load_after} after.\n",
        "| case | calls/s (median) | range over rounds |",
        "|---|---:|---:|",
    ]
    out += [f"| {k} | {med[k]:,.0f} | {min(v):,.0f}-{max(v):,.0f} |" for k, v in s.items()]
    out += [
        "\nRatios taken within each round (median, lowest-highest):\n",
        "| step | / its kernel called directly | / numba call of one array | calls/s | target | met |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for name, kernel in ((SOM, SOM_K), (GWR, GWR_K)):
        k = paired_ratio(s[name], s[kernel])
        r = paired_ratio(s[name], s[NOP])
        ok = med[name] >= TARGETS[name]
        out.append(
            f"| {name} | {k[0]:.2f} ({k[1]:.2f}-{k[2]:.2f}) | {r[0]:.3f} ({r[1]:.3f}-{r[2]:.3f}) "
            f"| {med[name]:,.0f} | {TARGETS[name]:,.0f} | {ok} |"
        )
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000, help="calls per case and round")
    ap.add_argument("--rounds", type=int, default=15)
    add_clock_option(ap)
    args = ap.parse_args()
    print(report(args.n, args.rounds, args.clock))


if __name__ == "__main__":
    main()
