"""Speed of habsom's filter against its peers, measured side by side in one run.

Run: ``.venv/bin/python benchmarks/bench_filter.py`` (or ``make bench``). Prints Markdown
tables of medians over interleaved rounds and the ratios set as targets:

* learning ``process`` >= 40x the obvious NumPy step and >= 50x MiniSom;
* streaming ``step`` >= 5x MiniSom;
* non-learning ``process`` >= 100x the obvious NumPy step;
* a 100x100 map with 4096 inputs, learning, against the machine's memory bandwidth.

Absolute times on a shared machine lie; only the ratios, taken in the same run, count.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from numba import njit
from numpy.typing import NDArray

from benchmarks._timing import Case, measure, table
from habsom import NoveltyFilter

P = {"eta": 0.25, "alpha": 1.05, "y0": 1.0, "tw": 3.33, "tn": 14.33, "tr": 100.0, "radius": 1}


class NumpyFilter:
    """The obvious per-step NumPy version of the same model (the baseline)."""

    def __init__(self, w: NDArray[np.float64]) -> None:
        self.W = w.copy()
        rows, cols, _ = w.shape
        self.y = np.ones((rows, cols))
        self.R, self.C = np.indices((rows, cols))

    def step(self, v: NDArray[np.float64], learn: bool = True) -> float:
        d = ((self.W - v) ** 2).sum(axis=2)
        c = np.unravel_index(np.argmin(d), d.shape)
        novelty = float(self.y[c])
        if learn:
            nb = (np.abs(self.R - c[0]) <= P["radius"]) & (np.abs(self.C - c[1]) <= P["radius"])
            self.W[nb] += P["eta"] * (v - self.W[nb])
            tau = np.where(nb, P["tn"], P["tr"])
            tau[c] = P["tw"]
            self.y += (P["alpha"] * (P["y0"] - self.y) - nb) / tau
        return novelty


def small_map_cases(n: int) -> list[Case]:
    rng = np.random.default_rng(0)
    X = rng.random((n, 16))
    w0 = rng.random((10, 10, 16))
    cases: list[Case] = []

    f_proc = NoveltyFilter.from_weights(w0)
    cases.append(("habsom process (learning)", lambda: f_proc.process(X), n))
    f_step = NoveltyFilter.from_weights(w0)
    cases.append(("habsom step (streaming)", lambda: [f_step.step(x) for x in X], n))
    f_ro = NoveltyFilter.from_weights(w0)
    Xbig = rng.random((20 * n, 16))
    cases.append(("habsom process (learn=False)", lambda: f_ro.process(Xbig, learn=False), 20 * n))
    nf = NumpyFilter(w0)
    m = max(n // 10, 100)
    cases.append(("obvious NumPy step", lambda: [nf.step(x) for x in X[:m]], m))
    cases.append(
        ("obvious NumPy step (learn=False)", lambda: [nf.step(x, False) for x in X[:m]], m)
    )
    try:
        from minisom import MiniSom

        som = MiniSom(10, 10, 16, sigma=1.0, learning_rate=0.25, random_seed=0)

        def minisom_loop() -> None:
            for x in X[:m]:
                som.update(x, som.winner(x), 0, 1)

        cases.append(("MiniSom winner + update", minisom_loop, m))
    except ImportError:
        print("(minisom not installed: pip install 'habsom[bench]')", file=sys.stderr)
    try:
        from river.anomaly import HalfSpaceTrees

        hst = HalfSpaceTrees(seed=0)
        dicts = [dict(enumerate(x.tolist())) for x in X[:m]]

        def river_loop() -> None:
            for d in dicts:
                hst.score_one(d)  # type: ignore[no-untyped-call]
                hst.learn_one(d)  # type: ignore[no-untyped-call]

        cases.append(("River HalfSpaceTrees score_one + learn_one", river_loop, m))
    except ImportError:
        print("(river not installed: pip install 'habsom[bench]')", file=sys.stderr)
    return cases


@njit(fastmath=True, nogil=True)
def _stream_read(a: NDArray[np.float64]) -> float:
    """Sum an array in one pass (vectorised, reassociated): the memory read-bandwidth probe."""
    s = 0.0
    for k in range(a.shape[0]):
        s += a[k]
    return s


def big_map(steps: int) -> tuple[dict[str, float], float]:
    """100x100 units x 4096 inputs, learning: steps/s and the memory read bandwidth (B/s)."""
    rng = np.random.default_rng(1)
    f = NoveltyFilter(4096, 100, 100, seed=1)
    X = rng.random((steps, 4096))
    nbytes = 100 * 100 * 4096 * 8
    big = rng.random(nbytes // 8)
    rates = measure(
        [
            ("habsom process, 100x100 map, 4096 inputs", lambda: f.process(X), steps),
            ("memory read (one pass over a map-sized array)", lambda: _stream_read(big), 1),
        ],
        rounds=3,
    )
    bandwidth = rates.pop("memory read (one pass over a map-sized array)") * nbytes
    return rates, bandwidth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000, help="scans per round (small map)")
    ap.add_argument("--big-steps", type=int, default=20, help="steps per round (big map)")
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()

    rates = measure(small_map_cases(args.n), rounds=args.rounds)
    print("## 10x10 map, 16 inputs (medians of interleaved rounds)\n")
    print(table(rates, "obvious NumPy step"))
    learn, step = rates["habsom process (learning)"], rates["habsom step (streaming)"]
    ro = rates["habsom process (learn=False)"]
    npy, npy_ro = rates["obvious NumPy step"], rates["obvious NumPy step (learn=False)"]
    print("\n## Targets\n")
    print("| ratio | measured | target |\n|---|---:|---:|")
    print(f"| learning process / obvious NumPy step | {learn / npy:.1f}x | 40x |")
    if "MiniSom winner + update" in rates:
        ms = rates["MiniSom winner + update"]
        print(f"| learning process / MiniSom | {learn / ms:.1f}x | 50x |")
        print(f"| step / MiniSom | {step / ms:.1f}x | 5x |")
    print(f"| learn=False process / obvious NumPy step (learning) | {ro / npy:.1f}x | 100x |")
    print(f"| learn=False process / obvious NumPy step (learn=False) | {ro / npy_ro:.1f}x | - |")

    big, bw = big_map(args.big_steps)
    ((name, sps),) = big.items()
    print("\n## 100x100 map, 4096 inputs (camera-image sized), learning\n")
    print("| case | steps/s | map bytes read/s | fraction of measured read bandwidth |")
    print("|---|---:|---:|---:|")
    map_bytes = 100 * 100 * 4096 * 8
    print(f"| {name} | {sps:.1f} | {sps * map_bytes / 1e9:.1f} GB/s | {sps * map_bytes / bw:.0%} |")
    print(
        f"\nMeasured read bandwidth in this run: {bw / 1e9:.1f} GB/s (one compiled pass over 328 MB)."
    )


if __name__ == "__main__":
    main()
