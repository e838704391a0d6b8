"""Where the single-precision screen pays: its thresholds and block size, measured.

Run: ``.venv/bin/python benchmarks/bench_screen.py`` (from any folder; about a minute). Prints
Markdown, one thread throughout (``habsom.models.som._kernels_score.winners`` with ``n_threads=1``):

* the time of the direct kernel over that of the screened path, for inputs of 4, 8 and 16
  values, maps of 9 to 100 units and calls of 1,024 to 65,536 scans, every other setting the
  library's (the screen's set-up, BLAS pinned to one thread, the values checked): above 1 the
  screen is faster. ``SCREEN_MIN_ROWS`` and ``SCREEN_MIN_DIM`` in ``habsom.models.som._kernels_score``
  are chosen from this table;
* the screened path's scans/s for blocks of 1,024 to 16,384 scans on a 10x10 map of 16 inputs
  (``BLOCK`` in ``habsom.models.som._kernels_screen``);
* where a screened scan's time goes on that map: the pass that checks the values and converts
  them to single precision, the float32 product, and the decision, each timed alone over the
  same blocks, beside the whole;
* the range-aware readouts' speed beside the mismatch's (``--readouts`` prints this table
  alone): scans/s of ``score`` (a frozen model, 8,192 scans a call) and of learning
  ``process`` (4,096 scans a call) for a 10x10 SOM of 16 and 24 inputs and a GWR of 16 inputs
  grown on 2,000 scans, each readout's per-round ratio to ``"mismatch"`` on the same model;
  the target, :data:`READOUT_TARGET` (0.75), is for scoring; learning is shown beside it
  (an automatic per-input scale selects one median per input every ``scale_refresh``
  learning steps, where the mismatch selects one).

Each cell is the median of interleaved rounds; the machine's load average is printed beside.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _once(fn: Callable[[], object], items: int) -> float:
    """Items/s of one call of ``fn``."""
    t = time.perf_counter()
    fn()
    return items / (time.perf_counter() - t)


def _cell(dim: int, units: int, n: int, rounds: int, rng: np.random.Generator) -> float:
    """Direct time over screened time for one map and call length, median over rounds."""
    from habsom.models.som import _kernels_score as KS

    wt = np.ascontiguousarray(rng.random((dim, units)))
    y = rng.random(units)
    X = rng.random((n, dim))
    out, sqd, eff = np.empty(n, np.int64), np.empty(n), np.empty(n)
    reps = max(1, 65536 // n)  # about as many scans in every cell

    def call(screen: bool) -> Callable[[], object]:
        def go() -> object:
            KS.SCREEN_MIN_ROWS = 0 if screen else sys.maxsize
            KS.SCREEN_MIN_DIM = 1
            for _ in range(reps):
                KS.winners(wt, y, X, out, sqd, eff, limit=1e150, n_threads=1, distances=False)
            return None

        return go

    screened, direct = call(True), call(False)
    screened()  # warm up: compilation, caches
    direct()
    ratios = [_once(screened, n * reps) / _once(direct, n * reps) for _ in range(rounds)]
    return statistics.median(ratios)  # interleaved: one ratio per round


def thresholds(rounds: int) -> None:
    from habsom.models.som import _kernels_score as KS

    rng = np.random.default_rng(0)
    sizes = (1024, 8192, 65536)
    print("direct kernel time / screened time (one thread; above 1: the screen is faster)\n")
    print("| inputs | units | " + " | ".join(f"{n:,} scans" for n in sizes) + " |")
    print("|---:|---:|" + "---:|" * len(sizes))
    old = KS.SCREEN_MIN_ROWS, KS.SCREEN_MIN_DIM
    try:
        for dim in (4, 8, 16):
            for units in (9, 25, 100):
                cells = [f"{_cell(dim, units, n, rounds, rng):.2f}" for n in sizes]
                print(f"| {dim} | {units} | " + " | ".join(cells) + " |")
    finally:
        KS.SCREEN_MIN_ROWS, KS.SCREEN_MIN_DIM = old
    print(
        f"\nthe library screens calls of at least {old[0]:,} scans of at least {old[1]} inputs; "
        f"{_load()}"
    )


def _paper_map(n: int, seed: int) -> tuple[Any, ...]:
    """A 10x10 map of 16 inputs, its efficacies, ``n`` scans, its screen and output arrays."""
    from habsom.models.som import _kernels_screen as KSc

    rng = np.random.default_rng(seed)
    wt = np.ascontiguousarray(rng.random((16, 100)))
    sc = KSc.screen(wt)
    assert sc is not None
    outputs = np.empty(n, np.int64), np.empty(n), np.empty(n)
    return wt, rng.random(100), rng.random((n, 16)), sc, outputs


def blocks(n: int, rounds: int) -> None:
    from habsom._blas import blas_threads
    from habsom.models.som import _kernels_screen as KSc

    wt, y, X, sc, (out, sqd, eff) = _paper_map(n, seed=1)
    sizes = (1024, 2048, 4096, 8192, 16384)
    rates: dict[int, list[float]] = {b: [] for b in sizes}
    old = KSc.BLOCK
    try:
        with blas_threads(n, wt.size):
            for k in range(rounds + 1):
                for b in sizes:
                    KSc.BLOCK = b
                    r = _once(lambda: KSc.winners(wt, y, sc, X, out, sqd, eff, distances=False), n)
                    if k:  # the first round warms up
                        rates[b].append(r)
    finally:
        KSc.BLOCK = old
    print(f"\nscreened scans/s by block size (10x10 map, 16 inputs, {n:,} scans, one thread)\n")
    print("| block | scans/s (median) |")
    print("|---:|---:|")
    for b in sizes:
        mark = " (the library's)" if b == old else ""
        print(f"| {b:,}{mark} | {statistics.median(rates[b]) / 1e6:.2f}M |")
    print(f"\n{_load()}")


def stages(n: int, rounds: int) -> None:
    from habsom._blas import blas_threads
    from habsom.models.som import _kernels_screen as KSc

    wt, y, X, sc, (out, sqd, eff) = _paper_map(n, seed=2)
    prepare, decide = KSc._kernels(16)
    work = KSc.buffers(sc, n)
    spans = [(lo, min(lo + KSc.BLOCK, n)) for lo in range(0, n, KSc.BLOCK)]

    def check() -> None:
        for lo, hi in spans:
            prepare(X[lo:hi], sc.wnorm, np.inf, work.inputs, work.slack, work.xmax)

    def product() -> None:
        for lo, hi in spans:
            np.matmul(work.inputs[: hi - lo], sc.weights, out=work.keys[: hi - lo])

    KSc.keys(sc, X[: KSc.BLOCK], work)  # the decision reads real keys (those of the first block)

    def decision() -> None:
        for lo, hi in spans:
            r = hi - lo
            decide(
                wt, y, X[:r], work.keys, work.slack, work.xmax,
                out[lo:hi], sqd[lo:hi], eff[lo:hi], False,
            )  # fmt: skip

    def whole() -> None:
        KSc.winners(wt, y, sc, X, out, sqd, eff, distances=False)

    cases = {"checks and conversion": check, "float32 product": product, "decision": decision}
    cases["the whole screened path"] = whole
    ns: dict[str, list[float]] = {k: [] for k in cases}
    with blas_threads(n, wt.size):
        for k in range(rounds + 1):
            for name, fn in cases.items():
                r = _once(fn, n)
                if k:  # the first round warms up
                    ns[name].append(1e9 / r)
    print(f"\nwhere a screened scan's time goes (10x10 map, 16 inputs, {n:,} scans, one thread)\n")
    print("| part | ns a scan (median) |")
    print("|---|---:|")
    for name, v in ns.items():
        print(f"| {name} | {statistics.median(v):.1f} |")
    print(f"\n{_load()}")


#: The slowest a range readout may be, as a fraction of the mismatch's scans/s.
READOUT_TARGET = 0.75
_READOUTS = ("mismatch", "nearer", "farther", "range", "range-combined")


def _readout_cases(label: str, model: Any, rng: np.random.Generator) -> list[Any]:
    """``score`` and learning ``process`` of ``model`` under every readout of :data:`_READOUTS`."""
    X = rng.random((8192, model.dim))
    L = rng.random((4096, model.dim))
    cases = []
    for nov in _READOUTS:
        m = model.with_params(novelty=nov)
        m.process(L)  # past the first scale window's refreshes
        cases.append((f"{label}|score|{nov}", lambda m=m: m.score(X), len(X)))
        cases.append((f"{label}|process|{nov}", lambda m=m: m.process(L), len(L)))
    return cases


def readouts(rounds: int) -> bool:
    """The range readouts' scans/s over the mismatch's; whether every scoring ratio meets the
    target."""
    import warnings

    from benchmarks._timing import paired_ratio, samples
    from habsom import NoveltyFilter
    from habsom.models.gwr import GrowingNoveltyFilter

    rng = np.random.default_rng(0)
    warnings.simplefilter("ignore")  # a full GWR says so, no more
    gwr = GrowingNoveltyFilter(16, seed=0, max_nodes=200)
    gwr.process(rng.random((2000, 16)))
    models = {
        "SOM 10x10, 16 inputs": NoveltyFilter(16, seed=0),
        "SOM 10x10, 24 inputs": NoveltyFilter(24, seed=0),
        f"GWR, 16 inputs, {gwr.n_nodes} nodes": gwr,
    }
    cases = [c for label, m in models.items() for c in _readout_cases(label, m, rng)]
    s = samples(cases, rounds, clock="cpu")
    print(f"\nrange readouts / mismatch, scans/s (median of {rounds} rounds, CPU time)\n")
    print("| model | call | readout | scans/s | / mismatch (range) | target | met |")
    print("|---|---|---|---:|---:|---:|---|")
    ok = True
    for name, _, _ in cases:
        label, call, nov = name.split("|")
        if nov == "mismatch":
            continue
        r, lo, hi = paired_ratio(s[name], s[f"{label}|{call}|mismatch"])
        target = READOUT_TARGET if call == "score" else None
        met = "-" if target is None else str(r >= target)
        ok &= met != "False"
        print(
            f"| {label} | {call} | {nov} | {statistics.median(s[name]):,.0f} | "
            f"{r:.2f} ({lo:.2f}-{hi:.2f}) | {target or '-'} | {met} |"
        )
    print(f"\n{_load()}")
    return ok


def _load() -> str:
    return "load average " + " ".join(f"{v:.1f}" for v in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--scans", type=int, default=1_000_000, help="scans for the block sizes")
    ap.add_argument("--readouts", action="store_true", help="only the range readouts' table")
    a = ap.parse_args()
    if a.readouts:
        sys.exit(0 if readouts(a.rounds) else 1)
    thresholds(a.rounds)
    blocks(a.scans, a.rounds)
    stages(a.scans, a.rounds)
    readouts(a.rounds)


if __name__ == "__main__":
    main()
