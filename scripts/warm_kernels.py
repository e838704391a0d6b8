"""Compile the models' numba kernels into numba's on-disk cache once, before the tests run.

Run: ``python scripts/warm_kernels.py`` (from any folder; ``NUMBA_CACHE_DIR`` names the cache,
as in ``make test``). Without it, each of pytest's workers starts with the same empty cache
and compiles every kernel signature itself (neither finds the other's, both start at once);
with it, they load them. The calls below go through the models' public methods, so they
compile exactly what those methods compile: for the SOM, the kernels of each input length
in :data:`DIMS` (the lengths the test suite uses; a length not listed is compiled by the
first test that needs it, as before), and the read-only and strided variants that numba
compiles apart (a read-only batch, a strided or read-only scan). The work is split over two
processes, as pytest's two workers would split it; a second run loads everything from the
cache in a few seconds.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

#: The SOM input lengths that the test suite uses (each has kernels of its own).
DIMS = (16, 2, 4, 8, 1, 3, 5, 6, 10, 24)
#: The lengths whose read-only batch (process, score) the tests present.
READONLY_BATCH = (2,)
#: The lengths whose strided or read-only scan (step) the tests present.
ODD_SCAN = (6,)

_READOUTS = ("mismatch", "range")  # a non-learning batch: readout_many, range_many


def _frozen(a: np.ndarray) -> np.ndarray:
    b = a.copy()
    b.flags.writeable = False
    return b


def _som(dim: int) -> None:
    """The SOM's kernels for inputs of length ``dim``: learn, step, score, each path."""
    from habsom.models.registry import make_model

    X = np.random.default_rng(dim).random((40, dim))
    for readout in _READOUTS:
        m = make_model("som", dim, seed=0, rows=4, cols=4, novelty=readout, scale="auto")
        m.process(X)
        m.step(X[0])
        m.score(X)
        m.trace(X, learn=False)
        if dim in READONLY_BATCH:
            m.process(_frozen(X))
            m.score(_frozen(X))
        if dim in ODD_SCAN:
            m.step(np.repeat(X[0], 2)[::2])
            m.step(_frozen(X[0]))
    if dim == 16:  # the screened path (long calls) and the product path (large maps)
        m = make_model("som", dim, seed=0, rows=10, cols=10)
        m.score(np.random.default_rng(1).random((8192, dim)))
        m = make_model("som", dim, seed=0, rows=40, cols=40)
        m.score(X)


def _gwr() -> None:
    """The GWR's kernels (not specialised on the input length): learn, step, score."""
    from habsom.models.registry import make_model

    X = np.random.default_rng(0).random((40, 2))
    for readout in _READOUTS:
        m = make_model("gwr", 2, seed=0, novelty=readout, scale="auto", activity_threshold="auto")
        m.process(X)
        m.step(X[0])
        m.score(X)
    m.process(_frozen(X))
    m.score(_frozen(X))


def _run(task: str) -> float:
    start = time.process_time()
    if task == "gwr":
        _gwr()
    else:
        _som(int(task))
    return time.process_time() - start


def main() -> int:
    tasks = ["gwr", *(str(d) for d in DIMS)]
    with ProcessPoolExecutor(max_workers=2) as pool:
        for task, cpu in zip(tasks, pool.map(_run, tasks), strict=True):
            print(f"  warm-up {'som dim ' + task if task != 'gwr' else 'gwr'}: {cpu:.1f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
