"""Speed of habsom's filter against its peers, and its exactness, measured in one run.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_filter.py`` (from any folder;
``--docs docs/filter.md`` also writes the report into that page's speed section). Prints
Markdown: rates over shuffled, interleaved rounds (median and range), ratios taken within each
round, and the targets:

* learning ``process`` >= 3M scans/s, and >= 1.5x the generic kernel (the kernels for inputs
  of any length, ``habsom.models.som._kernels_learn.generic``, which longer inputs use), both
  run on the same inputs in the same rounds;
* learning ``process`` >= 40x the obvious NumPy step and >= 50x MiniSom;
* streaming ``step`` not slower than with the generic kernel, and >= 5x MiniSom;
* non-learning ``process`` >= 100x the obvious NumPy step (its default path: the exact direct
  kernel on every core, ``habsom.models.som._kernels_score``), against the matrix-product path with
  OpenBLAS's own threads;
* exactness: a million learning steps of each of a uniform, a piecewise-constant (exact
  ties) and the real UCI stream, bit-identical to the plain NumPy reference
  (``tests/kernels/vector_reference.py``: novelty, winners, weights and efficacies);
* a 100x100 map with 4096 inputs, learning, against the machine's memory bandwidth.

Absolute times on a shared machine lie; ratios taken in the same rounds are what count.
"""

from __future__ import annotations

import argparse
import re
import shlex
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit
from numpy.typing import NDArray

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from any folder: `benchmarks` and `tests` importable
from benchmarks._paths import scoring_path  # noqa: E402
from benchmarks._timing import Case, add_clock_option, measure, paired_ratio, samples  # noqa: E402
from habsom import NoveltyFilter  # noqa: E402
from habsom.models.som import _kernels_learn as KL  # noqa: E402
from tests.kernels.streams import piecewise, uci, uniform  # noqa: E402
from tests.kernels.vector_reference import VectorReference  # noqa: E402

P = {"eta": 0.25, "alpha": 1.05, "y0": 1.0, "tw": 3.33, "tn": 14.33, "tr": 100.0, "radius": 1}
BEGIN, END = "<!-- bench_filter: begin -->", "<!-- bench_filter: end -->"

LEARN = "habsom process (learning)"
LEARN_OLD = "generic kernel: process (learning)"
STEP = "habsom step (streaming)"
STEP_OLD = "generic kernel: step (streaming)"
RO = "habsom process (learn=False)"
RO_FREE = "matrix-product path (learn=False), BLAS threads not pinned"
NPY = "obvious NumPy step"
NPY_RO = "obvious NumPy step (learn=False)"
MINISOM = "MiniSom winner + update"
RIVER = "River HalfSpaceTrees score_one + learn_one"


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


def _generic(f: NoveltyFilter) -> NoveltyFilter:
    """``f`` run by the kernels for inputs of any length (``_kernels_learn.generic``)."""
    f._kl = KL.generic()
    return f


def _unpinned(run: Callable[[], object]) -> Callable[[], object]:
    """``run`` on the matrix-product path, one thread, with BLAS's own threads (how it ran
    before pinning)."""

    def call() -> object:
        with scoring_path(1, direct=False, blas=None):
            return run()

    return call


def small_map_cases(n: int) -> tuple[list[Case], Callable[[], bool]]:
    """The 10x10 map's cases, and a check that the two kernels' filters ended identical."""
    rng = np.random.default_rng(0)
    X = rng.random((n, 16))
    w0 = rng.random((10, 10, 16))
    cases: list[Case] = []
    f_new, f_old = NoveltyFilter.from_weights(w0), _generic(NoveltyFilter.from_weights(w0))
    cases.append((LEARN, lambda: f_new.process(X), n))
    cases.append((LEARN_OLD, lambda: f_old.process(X), n))
    m = max(n // 4, 100)
    s_new, s_old = NoveltyFilter.from_weights(w0), _generic(NoveltyFilter.from_weights(w0))
    cases.append((STEP, lambda: [s_new.step(x) for x in X[:m]], m))
    cases.append((STEP_OLD, lambda: [s_old.step(x) for x in X[:m]], m))
    f_ro = NoveltyFilter.from_weights(w0)
    Xbig = rng.random((20 * n, 16))
    cases.append((RO, lambda: f_ro.process(Xbig, learn=False), 20 * n))
    cases.append((RO_FREE, _unpinned(lambda: f_ro.process(Xbig, learn=False)), 20 * n))
    nf = NumpyFilter(w0)
    k = max(n // 10, 100)
    cases.append((NPY, lambda: [nf.step(x) for x in X[:k]], k))
    cases.append((NPY_RO, lambda: [nf.step(x, False) for x in X[:k]], k))
    try:
        from minisom import MiniSom

        som = MiniSom(10, 10, 16, sigma=1.0, learning_rate=0.25, random_seed=0)

        def minisom_loop() -> None:
            for x in X[:k]:
                som.update(x, som.winner(x), 0, 1)

        cases.append((MINISOM, minisom_loop, k))
    except ImportError:
        print("(minisom not installed: pip install 'habsom[bench]')", file=sys.stderr)
    try:
        from river.anomaly import HalfSpaceTrees

        hst = HalfSpaceTrees(seed=0)
        dicts = [dict(enumerate(x.tolist())) for x in X[:k]]

        def river_loop() -> None:
            for d in dicts:
                hst.score_one(d)  # type: ignore[no-untyped-call]
                hst.learn_one(d)  # type: ignore[no-untyped-call]

        cases.append((RIVER, river_loop, k))
    except ImportError:
        print("(river not installed: pip install 'habsom[bench]')", file=sys.stderr)

    def same_state() -> bool:
        return all(
            np.array_equal(a, b)
            for a, b in (
                (f_new.weights, f_old.weights),
                (f_new.efficacy, f_old.efficacy),
                (s_new.weights, s_old.weights),
                (s_new.efficacy, s_old.efficacy),
            )
        )

    return cases, same_state


def exactness(steps: int, chunk: int = 50_000) -> list[dict[str, object]]:
    """Learning over ``steps`` scans of each stream, against the NumPy reference."""
    w0 = np.random.default_rng(3).random((10, 10, 16))
    rows = []
    for name, X in (
        ("uniform", uniform(steps, 16, 1)),
        ("piecewise-constant", piecewise(steps, 16, 2)),
        ("UCI wall-following (16-sonar ring, repeated)", uci(steps)),
    ):
        t0 = time.perf_counter()
        f = NoveltyFilter.from_weights(w0)
        ref = VectorReference(w0)
        first_bad = -1
        cut = 2 * steps // 3
        for lo in range(0, steps, chunk):
            part = X[lo : min(lo + chunk, steps)]
            forget = lo < cut  # forgetting on, then off: both schedules of the recovery
            nov, win = f.process(part, forget=forget, return_winners=True)
            want_nov, want_win = ref.run(part, forget=forget)
            same = (nov == want_nov) & (win == want_win)
            if first_bad < 0 and not same.all():
                first_bad = lo + int(np.argmin(same))
        rows.append(
            {
                "stream": name,
                "steps": steps,
                "ties": ref.ties,
                "novelty and winners": "identical" if first_bad < 0 else f"differ at {first_bad}",
                "weights": "identical" if np.array_equal(f.weights, ref.weights) else "differ",
                "efficacies": "identical" if np.array_equal(f.efficacy, ref.efficacy) else "differ",
                "seconds": time.perf_counter() - t0,
            }
        )
    return rows


@njit(fastmath=True, nogil=True)
def _stream_read(a: NDArray[np.float64]) -> float:
    """Sum an array in one pass (vectorised, reassociated): the memory read-bandwidth probe."""
    s = 0.0
    for k in range(a.shape[0]):
        s += a[k]
    return s


def big_map(steps: int, clock: str) -> tuple[dict[str, float], float]:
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
        clock=clock,
    )
    bandwidth = rates.pop("memory read (one pass over a map-sized array)") * nbytes
    return rates, bandwidth


def _fmt_range(r: list[float]) -> str:
    return f"{min(r):,.0f}-{max(r):,.0f}"


def report(args: argparse.Namespace, command: str) -> tuple[str, str]:
    """The Markdown report and the one-line summary, from one run."""
    out: list[str] = []
    cases, same_state = small_map_cases(args.n)
    s = samples(cases, rounds=args.rounds, clock=args.clock)
    med = {k: statistics.median(v) for k, v in s.items()}
    clock = {"cpu": "CPU time of the benchmark's process, all threads", "wall": "wall time"}
    out.append(
        f"Command: `{command}` ({args.rounds} interleaved rounds, timed by {clock[args.clock]}).\n"
    )
    out.append("#### 10x10 map, 16 inputs\n")
    out.append("| case | scans/s (median) | range over rounds | vs obvious NumPy step |")
    out.append("|---|---:|---:|---:|")
    for name, r in s.items():
        out.append(f"| {name} | {med[name]:,.0f} | {_fmt_range(r)} | {med[name] / med[NPY]:.1f}x |")

    def ratio(a: str, b: str) -> tuple[float, float, float]:
        return paired_ratio(s[a], s[b])

    learn_old = ratio(LEARN, LEARN_OLD)
    step_old = ratio(STEP, STEP_OLD)
    pin = ratio(RO, RO_FREE)
    rows: list[tuple[str, tuple[float, float, float], float, str]] = [
        ("learning process, scans/s", (med[LEARN], min(s[LEARN]), max(s[LEARN])), 3e6, "n"),
        ("learning process / generic kernel", learn_old, 1.5, "x"),
        ("learning process / obvious NumPy step", ratio(LEARN, NPY), 40, "x"),
        ("streaming step / generic kernel's step", step_old, 1.0, "x"),
        ("learn=False process / obvious NumPy step (learning)", ratio(RO, NPY), 100, "x"),
        ("learn=False process / matrix-product path, BLAS's own threads", pin, 1.0, "x"),
    ]
    if MINISOM in s:
        rows.insert(3, ("learning process / MiniSom", ratio(LEARN, MINISOM), 50, "x"))
        rows.insert(5, ("streaming step / MiniSom", ratio(STEP, MINISOM), 5, "x"))
    out.append("\n#### Targets (ratios taken within each round: median, lowest-highest)\n")
    out.append("| measure | median | lowest-highest | target | median meets it |")
    out.append("|---|---:|---:|---:|---|")
    for label, (m, lo, hi), target, kind in rows:
        if kind == "n":
            out.append(
                f"| {label} | {m:,.0f} | {lo:,.0f}-{hi:,.0f} | {target:,.0f} | {m >= target} |"
            )
        else:
            out.append(f"| {label} | {m:.2f}x | {lo:.2f}-{hi:.2f}x | {target:g}x | {m >= target} |")
    identical = same_state()
    out.append(
        f"\nAfter every round, the filters run by the two kernels hold "
        f"{'bit-identical' if identical else 'DIFFERENT'} weights and efficacies."
    )

    summary = (
        f"learning `process` ~{med[LEARN] / 1e6:.1f}M scans/s, {learn_old[0]:.2f}x the generic "
        f"kernel ({learn_old[1]:.2f}-{learn_old[2]:.2f}x over rounds), "
        f"~{med[LEARN] / med[NPY]:.0f}x an obvious per-step NumPy version"
    )
    if MINISOM in s:
        summary += f" and ~{med[LEARN] / med[MINISOM]:.0f}x MiniSom"
    summary += (
        f"; streaming `step` {step_old[0]:.2f}x the generic kernel's; non-learning `process` "
        f"~{med[RO] / med[NPY]:.0f}x the NumPy step, {pin[0]:.0f}x the matrix-product path with BLAS's own threads"
    )

    if args.exact_steps:
        out.append("\n#### Exactness: learning, against the plain NumPy reference\n")
        out.append(
            "Each stream from the same initial 10x10 map, forgetting on for the first two "
            "thirds and off for the rest; ties: steps whose smallest distance several units "
            "shared exactly.\n"
        )
        out.append("| stream | steps | ties | novelty and winners | weights | efficacies |")
        out.append("|---|---:|---:|---|---|---|")
        ex = exactness(args.exact_steps)
        for row in ex:
            out.append(
                f"| {row['stream']} | {row['steps']:,} | {row['ties']:,} | "
                f"{row['novelty and winners']} | {row['weights']} | {row['efficacies']} |"
            )
        ok = all(
            r["novelty and winners"] == r["weights"] == r["efficacies"] == "identical" for r in ex
        )
        summary += (
            f"; bit-identical to the reference over {args.exact_steps:,} steps of each stream"
            if ok
            else "; NOT bit-identical to the reference"
        )

    if args.big_steps:
        big, bw = big_map(args.big_steps, args.clock)
        ((name, sps),) = big.items()
        map_bytes = 100 * 100 * 4096 * 8
        out.append("\n#### 100x100 map, 4096 inputs (camera-image sized), learning\n")
        out.append("| case | steps/s | map bytes read/s | fraction of measured read bandwidth |")
        out.append("|---|---:|---:|---:|")
        out.append(
            f"| {name} | {sps:.1f} | {sps * map_bytes / 1e9:.1f} GB/s | {sps * map_bytes / bw:.0%} |"
        )
        out.append(
            f"\nMeasured read bandwidth in this run: {bw / 1e9:.1f} GB/s (one compiled pass over 328 MB)."
        )
    return "\n".join(out) + "\n", summary


SLOW = "<!-- docs-test: slow a benchmark: timing rounds and a million-step exactness check take minutes -->"


def write_docs(page: Path, text: str) -> None:
    """Replace the text between the page's ``bench_filter`` markers with ``text`` (marked for
    the docs test as a slow command: the report names the command it came from)."""
    text = f"{SLOW}\n{text}"
    body = page.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if not pattern.search(body):
        raise SystemExit(f"{page}: no {BEGIN} ... {END} markers to write between")
    page.write_text(pattern.sub(lambda _: f"{BEGIN}\n{text}{END}", body), encoding="utf-8")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000, help="scans per round (small map)")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--exact-steps", type=int, default=1_000_000, help="0: no exactness check")
    ap.add_argument("--big-steps", type=int, default=20, help="steps per round (big map); 0: none")
    add_clock_option(ap)
    ap.add_argument("--docs", type=Path, help="also write the report into this page")
    args = ap.parse_args()
    argv = [a for a in sys.argv[1:]]
    if "--docs" in argv:
        i = argv.index("--docs")
        del argv[i : i + 2]
    command = shlex.join([".venv/bin/python", "benchmarks/bench_filter.py", *argv])
    text, summary = report(args, command)
    print(text)
    print(f"Summary: {summary}.")
    if args.docs:
        write_docs(args.docs, text + f"\nIn one line: {summary}.\n")


if __name__ == "__main__":
    main()
