"""Speed of two source trees of habsom side by side: did a change make it slower?

Run: ``.venv/bin/python benchmarks/bench_trees.py OLD NEW`` (from any folder), where ``OLD``
and ``NEW`` are checkouts (or worktrees) of habsom, say ``git worktree add ../base main~5``.
Each round runs one fresh interpreter per tree, in alternating order, with that tree's
``src/`` first on the path and its own numba cache (compiled once, before the rounds), and
each interpreter times, by its CPU clock, with one BLAS thread:

* ``NoveltyFilter.step`` (10x10 map, 16 inputs, learning) and ``GrowingNoveltyFilter.step``
  (100 nodes), one scan a call;
* ``NoveltyFilter.process`` learning 100,000 scans, and ``score`` of 1,000,000 scans;
* ``GrowingNoveltyFilter.process`` learning 50,000 scans.

Prints each round's rates and the per-round ratios ``NEW / OLD`` (median, lowest-highest):
a ratio is taken within a round, so that the machine's own drift cancels.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

#: What each interpreter runs: the rates of every case, as JSON on its last line.
PROBE = r"""
import json, time, warnings
import numpy as np
from threadpoolctl import threadpool_limits
warnings.simplefilter("ignore")
from habsom import NoveltyFilter
from habsom.models.gwr import GrowingNoveltyFilter

def best(fn, n, repeat):
    b = 0.0
    for _ in range(repeat):
        t = time.process_time(); fn(); b = max(b, n / (time.process_time() - t))
    return b

rng = np.random.default_rng(0)
X, Y, S = rng.random((100_000, 16)), rng.random((1_000_000, 16)), list(rng.random((20_000, 16)))
som = NoveltyFilter(16, seed=0); som.process(X[:1000]); som.score(Y[:1000])
gwr = GrowingNoveltyFilter(16, seed=0, max_nodes=100); gwr.process(X[:5000])

def steps(m):
    def run():
        for x in S:
            m.step(x)
    return run

with threadpool_limits(1):
    out = {
        "SOM step": best(steps(som.copy()), len(S), 3),
        "GWR step": best(steps(gwr.copy()), len(S), 3),
        "SOM process (learning)": best(lambda: som.copy().process(X), len(X), 3),
        "SOM score": best(lambda: som.score(Y), len(Y), 3),
        "GWR process (learning)": best(lambda: gwr.copy().process(X[:50_000]), 50_000, 3),
    }
print(json.dumps(out))
"""


def _rates(tree: Path, cache: Path) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CACHE_DIR=str(cache))
    r = subprocess.run(
        [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=False
    )
    if r.returncode != 0:
        raise SystemExit(f"{tree}: the probe failed:\n{r.stderr.strip()[-2000:]}")
    rates: dict[str, float] = json.loads(r.stdout.strip().splitlines()[-1])
    return rates


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=Path, help="the checkout to compare against")
    ap.add_argument("new", type=Path, help="the changed checkout")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    trees = {"old": a.old.resolve(), "new": a.new.resolve()}
    for tree in trees.values():
        if not (tree / "src" / "habsom" / "__init__.py").is_file():
            raise SystemExit(f"{tree}: not a habsom checkout (no src/habsom)")
    with tempfile.TemporaryDirectory(prefix="habsom-trees-") as tmp:
        caches = {name: Path(tmp) / name for name in trees}
        for name, tree in trees.items():  # compiles each tree's kernels into its cache
            _rates(tree, caches[name])
        rows: list[dict[str, dict[str, float]]] = []
        for i in range(a.rounds):
            order = ["old", "new"] if i % 2 == 0 else ["new", "old"]
            rows.append({name: _rates(trees[name], caches[name]) for name in order})
    print(f"old {trees['old']}\nnew {trees['new']}\n{a.rounds} rounds, CPU clock, load "
          f"average {os.getloadavg()[0]:.2f} at the end\n")  # fmt: skip
    print("| case | old (median /s) | new (median /s) | new / old, per round (median, range) |")
    print("|---|---:|---:|---:|")
    for case in rows[0]["old"]:
        old = [r["old"][case] for r in rows]
        new = [r["new"][case] for r in rows]
        ratios = [n / o for n, o in zip(new, old, strict=True)]
        print(
            f"| {case} | {statistics.median(old):,.0f} | {statistics.median(new):,.0f} | "
            f"{statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f}) |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
