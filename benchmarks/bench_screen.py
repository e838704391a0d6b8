"""Would a single-precision screen make non-learning scoring faster? Measured, in one run.

Run: ``.venv/bin/python benchmarks/bench_screen.py`` (from any folder; ``--scans`` sets the
log's length, ``--rounds`` the rounds). Prints Markdown.

``NoveltyFilter.score`` finds each scan's winner with eq. 1 summed in double precision (the
direct kernel of ``habsom._kernels_score``). A single-precision screen would do about half the
arithmetic: rank the units by ``e_j = |w_j|^2 - 2 w_j.x`` in float32 (eight lanes a vector
instead of four), and run eq. 1 only to decide between units within a bound on the screen's
rounding error, and for the winner's own distance. This benchmark times, on a 10x10 map of 16
inputs, side by side in interleaved rounds:

* ``score`` as it is (exact, every core);
* **the screen alone**: the float32 keys and their smallest, with no decision and no eq. 1 at
  all; not exact: the part of the work that any exact kernel built on the screen also does;
* **the screen made exact**: the keys, then every unit within the bound re-measured by eq. 1
  (the lowest index among the exact minima wins) and the winner's eq. 1 sum; checked here
  against ``score``'s winners and distances on every scan;
* the obvious NumPy version (broadcast, ``argmin``), on the first 2 % of the scans.

The bound: rounding the inputs, the weights and ``|w_j|^2`` to float32 and the 17 additions
each cost at most ``u = 2^-24`` of ``W^2 + 2 W |x|`` (``W = max_j |w_j|``), so the keys are
within ``B = 24 u (W^2 + 2 W |x|)`` (with a margin) of their exact values, and eq. 1's double
sums within ``19 * 2^-53 (W + |x|)^2`` of the exact squared distances; a unit whose key lies
more than twice both above the smallest key cannot win.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from numba import njit
from numpy.typing import NDArray

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._paths import scoring_path  # noqa: E402
from benchmarks._timing import paired_ratio, samples  # noqa: E402

D = 16  # a compile-time constant: the kernels are specialised on it, as habsom's are
_U32 = 2.0**-24
_U64 = 2.0**-53
_IMAX = 2**31 - 1


@njit(inline="always", nogil=True, error_model="numpy")
def _key(b: int) -> int:
    """Sign-folded bit pattern of a float32: orders as the floats do (an involution)."""
    return b ^ ((b >> 31) & _IMAX)


@njit(inline="always", nogil=True, error_model="numpy")
def _keys(w32: np.ndarray, k32: np.ndarray, X: np.ndarray, t: int, e: np.ndarray) -> None:
    """Row ``t``'s float32 keys ``|w_j|^2 - 2 w_j.x`` into ``e``, one pass over the inputs."""
    units = w32.shape[1]
    for j in range(units):
        e[j] = k32[j]
    for i in range(D):
        xi = np.float32(-2.0 * X[t, i])
        for j in range(units):
            e[j] += xi * w32[i, j]


@njit(nogil=True, error_model="numpy")
def screen_alone(w32: np.ndarray, k32: np.ndarray, X: np.ndarray, out: np.ndarray) -> None:
    """The smallest key of each row (its bit pattern): the screen's work and nothing else."""
    e = np.empty(w32.shape[1], dtype=np.float32)
    ei = e.view(np.int32)
    for t in range(X.shape[0]):
        _keys(w32, k32, X, t, e)
        m = _IMAX
        for j in range(e.shape[0]):
            m = min(m, _key(ei[j]))
        out[t] = m


@njit(nogil=True, error_model="numpy")
def screen_exact(
    wt: np.ndarray,
    w32: np.ndarray,
    k32: np.ndarray,
    wnorm: float,
    X: np.ndarray,
    out: np.ndarray,
    sqd: np.ndarray,
) -> int:
    """Each row's exact winner and eq. 1 sum via the screen; returns the undecided rows."""
    units = wt.shape[1]
    e = np.empty(units, dtype=np.float32)
    ei = e.view(np.int32)
    lim = np.empty(1, dtype=np.float32)
    limi = lim.view(np.int32)
    undecided = 0
    for t in range(X.shape[0]):
        x2 = 0.0
        for i in range(D):
            x2 += X[t, i] * X[t, i]
        _keys(w32, k32, X, t, e)
        m = _IMAX
        for j in range(units):
            m = min(m, _key(ei[j]))
        limi[0] = _key(m)
        xn = np.sqrt(x2) * (1.0 + 1e-6)
        b = (D + 8) * _U32 * 1.001 * (wnorm * wnorm + 2.0 * wnorm * xn) + 2.0**-100
        top = float(lim[0]) + 2.0 * b + 2.0 * (D + 3) * _U64 * (wnorm + xn) ** 2
        lim[0] = np.float32(top + abs(top) * 2.0**-23 + 2.0**-140)  # rounded no lower
        level = _key(limi[0])
        count = 0
        for j in range(units):
            count += _key(ei[j]) <= level
        if count > 1:
            undecided += 1
        best = -1
        best_d = np.inf
        for j in range(units):
            if _key(ei[j]) <= level:
                s = 0.0
                for i in range(D):
                    diff = wt[i, j] - X[t, i]
                    s += diff * diff
                if best < 0 or s < best_d:  # the lowest index among the exact minima
                    best_d = s
                    best = j
                if count == 1:
                    break
        out[t] = best
        sqd[t] = best_d
    return undecided


def numpy_winners(W: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.int64]:
    """The obvious NumPy version: all distances by broadcasting, ``argmin``."""
    out = np.empty(len(X), dtype=np.int64)
    for lo in range(0, len(X), 4096):
        out[lo : lo + 4096] = ((X[lo : lo + 4096, None, :] - W[None]) ** 2).sum(axis=2).argmin(1)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=4_000_000)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()

    from habsom import NoveltyFilter
    from habsom import _kernels_score as KS

    rng = np.random.default_rng(0)
    f = NoveltyFilter(D, rows=10, cols=10, seed=0)
    f.process(rng.random((20_000, D)))  # a trained map
    X = rng.random((a.scans, D))
    wt = np.ascontiguousarray(f.weights.reshape(-1, D).T)
    w32 = wt.astype(np.float32)
    k32 = np.einsum("ij,ij->j", w32.astype(np.float64), w32.astype(np.float64)).astype(np.float32)
    wnorm = float(np.sqrt(np.einsum("ij,ij->j", wt, wt).max())) * (1.0 + 1e-6)
    n_threads = KS.threads()
    parts = [
        slice(a.scans * i // n_threads, a.scans * (i + 1) // n_threads) for i in range(n_threads)
    ]
    out = np.empty(a.scans, dtype=np.int64)
    sqd = np.empty(a.scans)
    keys = np.empty(a.scans, dtype=np.int64)
    pool = ThreadPoolExecutor(n_threads)

    def on_threads(fn: Callable[[slice], object]) -> Callable[[], object]:
        return lambda: list(pool.map(fn, parts))

    with scoring_path(None):
        ref = f.winners(X)
        ref_d = f.trace(X, learn=False).distance
    undecided = screen_exact(wt, w32, k32, wnorm, X, out, sqd)
    same = bool(np.array_equal(out, ref) and np.array_equal(np.sqrt(sqd), ref_d))

    def score() -> object:
        with scoring_path(None):
            return f.score(X)

    small = X[: max(a.scans // 50, 10_000)]
    W = f.weights.reshape(-1, D)
    cases = [
        (f"`score` (exact, {n_threads} threads)", score, a.scans),
        (
            f"screen made exact ({n_threads} threads)",
            on_threads(lambda s: screen_exact(wt, w32, k32, wnorm, X[s], out[s], sqd[s])),
            a.scans,
        ),
        (
            f"screen alone, not exact ({n_threads} threads)",
            on_threads(lambda s: screen_alone(w32, k32, X[s], keys[s])),
            a.scans,
        ),
        ("obvious NumPy", lambda: numpy_winners(W, small), len(small)),
    ]
    rates = samples(cases, rounds=a.rounds)
    pool.shutdown()
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    print(
        f"one log of {a.scans:,} scans, 10x10 map, {D} inputs, no learning; load average {load}\n"
    )
    print(
        f"the screen made exact gives `score`'s winners and distances on every scan: {same} "
        f"({undecided:,} scans, {undecided / a.scans:.3%}, needed eq. 1 for more than one unit)\n"
    )
    print("| path | scans/s (median) | vs obvious NumPy (median of rounds) |")
    print("|---|---:|---:|")
    base = rates["obvious NumPy"]
    for name, r in rates.items():
        ratio = paired_ratio(r, base)[0]
        print(f"| {name} | {statistics.median(r) / 1e6:.2f}M | {ratio:.0f}x |")
    exact, made, alone = (rates[c[0]] for c in cases[:3])
    print(
        f"\nscreen made exact / `score`: {paired_ratio(made, exact)[0]:.2f}x; "
        f"screen alone / `score`: {paired_ratio(alone, exact)[0]:.2f}x"
    )
    best = paired_ratio(alone, base)[0]
    print(
        f"the screen alone, deciding nothing, reaches {best:.0f}x the obvious NumPy version; an "
        f"exact kernel built on it does that work and more, so 100x is "
        f"{'within reach' if best >= 100 else 'out of its reach'} on this machine"
    )


if __name__ == "__main__":
    main()
