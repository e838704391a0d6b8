"""Speed of scoring a fleet's logs, and of non-learning scoring of one long log, in one run.

Run: ``.venv/bin/python benchmarks/bench_fleet.py`` (from any folder; ``--logs``/``--scans``
make the fleet smaller, ``--big`` the long log shorter, ``--rounds`` sets the rounds, 5).
Prints Markdown:

* ``score_many`` over ``--logs`` generated CSV logs of ``--scans`` scans (frozen model,
  ``--no-learn``): a process pool of one worker against one of two, and a local Dask cluster
  of two workers against the pool of two (Dask's overhead), interleaved rounds, ratios taken
  within each round;
* non-learning scoring of one ``--big``-scan log (10x10 map, 16 inputs) with
  ``NoveltyFilter.score``: its default (the single-precision screen with exact decisions on
  every core, see ``habsom.models.som._kernels_score``) against the same on one thread, the exact direct
  kernel without the screen, the matrix-product path (one BLAS thread; and BLAS's own threads),
  the screen's float32 products alone (not exact: the work done before any winner is decided)
  and an obvious NumPy version, in the same rounds, each in a shuffled order (the two slow
  ones on the first 2 % of the scans: rates are per scan); targets >= 5M scans/s and >= 100x
  NumPy. Wall time and process CPU time.

The machine's load average is printed beside the numbers: on a shared machine, ratios taken
in the same rounds are what count.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._paths import scoring_path  # noqa: E402
from benchmarks._timing import paired_ratio  # noqa: E402


def _load() -> str:
    return "load average " + " ".join(f"{v:.1f}" for v in os.getloadavg())


def make_fleet(folder: Path, n_logs: int, n_scans: int) -> list[Path]:
    """``n_logs`` CSV logs of ``n_scans`` scans of 16 ranges (made once per folder)."""
    from habsom.io import write_csv

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for k in range(n_logs):
        p = folder / f"log{k:04d}.csv"
        if not p.exists():
            rng = np.random.default_rng(k)
            r = np.round(rng.uniform(0.2, 3.8, 16) + rng.normal(0, 0.1, (n_scans, 16)), 3)
            cols: dict[str, NDArray[np.floating]] = {"time_s": np.arange(n_scans) * 0.1}
            cols.update({f"range_{i}": np.clip(r[:, i], 0.05, 5.0) for i in range(16)})
            write_csv(p, cols)
        out.append(p)
    return out


def bench_fleet(n_logs: int, n_scans: int, rounds: int) -> None:
    from habsom.fleet import local_client, score_many
    from habsom.pipeline import ScoreConfig, score_log

    tmp = Path(tempfile.gettempdir()) / f"habsom-bench-fleet-{n_logs}x{n_scans}"
    t0 = time.perf_counter()
    logs = make_fleet(tmp / "logs", n_logs, n_scans)
    print(f"fleet: {n_logs} logs of {n_scans} scans ({time.perf_counter() - t0:.1f} s to make)")
    state = tmp / "ref.npz"
    score_log(logs[0], ScoreConfig(seed=0)).model.save(state)
    config = ScoreConfig(state=state, learn=False)
    times: dict[str, list[float]] = {"pool 1": [], "pool 2": [], "dask 2": []}
    with (
        ProcessPoolExecutor(1) as p1,
        ProcessPoolExecutor(2) as p2,
        local_client(2) as client,
    ):
        runners: dict[str, Callable[[Path], object]] = {
            "pool 1": lambda d: score_many(logs, config, out_dir=d, executor=p1, redo=True),
            "pool 2": lambda d: score_many(logs, config, out_dir=d, executor=p2, redo=True),
            "dask 2": lambda d: score_many(logs, config, out_dir=d, client=client, redo=True),
        }
        for name, fn in runners.items():  # warm up: imports and compilation in the workers
            fn(tmp / f"warm-{name.replace(' ', '')}")
        for k in range(rounds):
            order = list(runners.items())
            order = order[k % 3 :] + order[: k % 3]
            for name, fn in order:
                t = time.perf_counter()
                fn(tmp / f"out-{name.replace(' ', '')}")
                times[name].append(time.perf_counter() - t)
    print(f"\n{_load()}\n")
    print("| runner | logs/s (median) | scans/s (median) | seconds per round |")
    print("|---|---|---|---|")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(
            f"| {name} | {n_logs / m:.1f} | {n_logs * n_scans / m / 1e6:.2f}M | "
            + ", ".join(f"{t:.1f}" for t in ts)
            + " |"
        )
    sp = paired_ratio([1 / t for t in times["pool 2"]], [1 / t for t in times["pool 1"]])
    ov = paired_ratio(times["dask 2"], times["pool 2"])
    print(
        f"\ntwo workers / one worker (speed, per round): median {sp[0]:.2f}x (range {sp[1]:.2f}-{sp[2]:.2f})"
    )
    print(
        f"Dask / process pool, both two workers (time, per round): median {ov[0]:.2f}x (range {ov[1]:.2f}-{ov[2]:.2f})"
    )


def numpy_scores(
    W: NDArray[np.float64], y: NDArray[np.float64], X: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The obvious NumPy version: all distances by broadcasting, argmin, look up the efficacy."""
    out = np.empty(len(X))
    for lo in range(0, len(X), 4096):
        d = ((X[lo : lo + 4096, None, :] - W[None, :, :]) ** 2).sum(axis=2)
        out[lo : lo + 4096] = y[d.argmin(axis=1)]
    return out


def bench_big(n: int, rounds: int) -> None:
    from habsom import NoveltyFilter
    from habsom.models.som import _kernels_score as KS

    rng = np.random.default_rng(0)
    f = NoveltyFilter(16, rows=10, cols=10, seed=0)
    f.process(rng.random((20_000, 16)))  # a trained map, varied efficacies
    X = rng.random((n, 16))
    W = f.state_arrays()["weights"].reshape(100, 16)
    y = f.state_arrays()["efficacy"].reshape(100)
    small = X[: max(n // 50, 10_000)]
    cores = KS.threads()

    def run(
        threads: int | None,
        direct: bool = True,
        blas: int | None = 1,
        X: NDArray[np.float64] = X,
        screen: bool = True,
    ) -> Callable[[], object]:
        def go() -> object:
            with scoring_path(threads, direct, blas, screen):
                return f.score(X)

        return go

    with scoring_path(None):
        first = f.score(X)
    with scoring_path(1, direct=False):
        same = bool(np.array_equal(first, f.score(X)))
    with scoring_path(None, screen=False):
        same &= bool(np.array_equal(first, f.score(X)))
    print(
        f"\n`NoveltyFilter.score` on all {cores} threads gives the same novelty as the "
        f"one-thread matrix-product path and the unscreened direct kernel on all {n:,} scans: "
        f"{same}"
    )
    wt = np.ascontiguousarray(W.T)
    products = screen_products(wt, X, cores)
    u = undecided(wt, y, X)
    print(f"the screen sent {u:,} of the {n:,} scans ({u / n:.3%}) to eq. 1 for more than one unit")
    cases: list[tuple[str, Callable[[], object], int]] = [
        (f"`score`, {cores} threads (default)", run(None), n),
        ("`score`, 1 thread", run(1), n),
        (f"direct kernel without the screen, {cores} threads", run(None, screen=False), n),
        ("matrix-product path, 1 BLAS thread, 1 thread", run(1, direct=False), n),
        (
            "matrix-product path, BLAS's own threads",
            run(1, direct=False, blas=None, X=small),
            len(small),
        ),
        (f"the screen's products alone (not exact), {cores} threads", products, n),
        ("obvious NumPy", lambda: numpy_scores(W, y, small), len(small)),
    ]
    wall: dict[str, list[float]] = {c[0]: [] for c in cases}
    cpu: dict[str, list[float]] = {c[0]: [] for c in cases}
    for _, fn, _ in cases:
        fn()  # warm up
    order = random.Random(0)
    for _ in range(rounds):
        # A shuffled order, as benchmarks._timing's: rotating it would put each case after the
        # same one every round (the default after NumPy, whose large temporaries can make the
        # next case's first writes to fresh memory slower).
        for name, fn, items in order.sample(cases, len(cases)):
            t, c = time.perf_counter(), time.process_time()
            fn()
            wall[name].append(items / (time.perf_counter() - t))
            cpu[name].append(items / (time.process_time() - c))
    print(f"\none log of {n:,} scans, 10x10 map, 16 inputs, no learning; {_load()}\n")
    print("| path | scans/s wall (median) | scans/s per CPU-second (median) |")
    print("|---|---|---|")
    for name in wall:
        print(
            f"| {name} | {statistics.median(wall[name]) / 1e6:.2f}M | {statistics.median(cpu[name]) / 1e6:.2f}M |"
        )
    p = cases[0][0]
    vs_np = paired_ratio(wall[p], wall["obvious NumPy"])
    vs_one = paired_ratio(wall[p], wall["`score`, 1 thread"])
    vs_direct = paired_ratio(wall[p], wall[cases[2][0]])
    vs_old = paired_ratio(wall[p], wall["matrix-product path, 1 BLAS thread, 1 thread"])
    vs_blas = paired_ratio(wall[p], wall["matrix-product path, BLAS's own threads"])
    floor = paired_ratio(wall[cases[5][0]], wall["obvious NumPy"])
    rate = statistics.median(wall[p])
    print(
        f"\ndefault / NumPy: {vs_np[0]:.0f}x (range {vs_np[1]:.0f}-{vs_np[2]:.0f}); target >= 100x: {'met' if vs_np[0] >= 100 else 'NOT met'}"
    )
    print(
        f"default / 1 thread: {vs_one[0]:.2f}x; default / direct kernel without the screen: "
        f"{vs_direct[0]:.2f}x; default / matrix-product path: {vs_old[0]:.2f}x; "
        f"default / BLAS's own threads: {vs_blas[0]:.1f}x"
    )
    print(
        f"the screen's float32 products alone, before any winner is decided, run at "
        f"{floor[0]:.0f}x NumPy (range {floor[1]:.0f}-{floor[2]:.0f}): an exact path built on "
        f"them does that work and more"
    )
    print(
        f"default rate {rate / 1e6:.2f}M scans/s (range {min(wall[p]) / 1e6:.2f}-{max(wall[p]) / 1e6:.2f}M); "
        f"target >= 5M: {'met' if rate >= 5e6 else 'NOT met'} (wall time; {_load()})"
    )


def screen_products(
    wt: NDArray[np.float64], X: NDArray[np.float64], n_threads: int
) -> Callable[[], object]:
    """The float32 products of ``habsom.models.som._kernels_screen.winners`` alone, in ``n_threads``
    parts on threads and with BLAS pinned as the scoring path runs them: the part of the
    screened path's work that comes before any winner is decided (its keys are not used)."""
    from habsom._blas import blas_threads
    from habsom.models.som import _kernels_score as KS
    from habsom.models.som import _kernels_screen as KSc

    sc = KSc.screen(wt)
    assert sc is not None
    bounds = [len(X) * i // n_threads for i in range(n_threads + 1)]

    def part(i: int) -> None:
        Xp = X[bounds[i] : bounds[i + 1]]
        work = KSc.buffers(sc, len(Xp))
        for lo in range(0, len(Xp), KSc.BLOCK):
            KSc.keys(sc, Xp[lo : lo + KSc.BLOCK], work)

    def go() -> None:
        with blas_threads(len(X), wt.size):
            KS._run_parts(part, n_threads)

    return go


def undecided(wt: NDArray[np.float64], y: NDArray[np.float64], X: NDArray[np.float64]) -> int:
    """How many scans of ``X`` the screen sent to eq. 1 for more than one unit."""
    from habsom._blas import blas_threads
    from habsom.models.som import _kernels_screen as KSc

    sc = KSc.screen(wt)
    assert sc is not None
    n = len(X)
    with blas_threads(n, wt.size):
        return KSc.winners(wt, y, sc, X, np.empty(n, np.int64), np.empty(n), np.empty(n))[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--logs", type=int, default=200)
    ap.add_argument("--scans", type=int, default=5000)
    ap.add_argument("--big", type=int, default=10_000_000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--skip-fleet", action="store_true")
    a = ap.parse_args()
    if not a.skip_fleet:
        bench_fleet(a.logs, a.scans, a.rounds)
    bench_big(a.big, a.rounds)


if __name__ == "__main__":
    main()
