"""Compile the models' numba kernels into numba's on-disk cache once, before the tests run.

Run: ``python scripts/warm_kernels.py`` (from any folder; ``NUMBA_CACHE_DIR`` names the cache,
as in ``make test``). Without it, each of pytest's workers starts with the same empty cache
and compiles every kernel signature itself (neither finds the other's, both start at once);
with it, they load them. The calls below go through the models' public methods, so they
compile exactly what those methods compile: for the SOM, the kernels of each input length
in :data:`DIMS` (the lengths the test suite uses; a length not listed is compiled by the
first test that needs it, as before), and the read-only and strided variants that numba
compiles apart (a read-only batch, a strided or read-only scan). The simulator's and the
coverage's few small kernels are left to the tests. The work is split over two
processes, as pytest's two workers would split it; a second run loads everything from the
cache in a few seconds.
"""

from __future__ import annotations

import contextlib
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

#: The SOM input lengths that the test suite learns and steps on (each has kernels of its own;
#: 65 stands for every length beyond ``MAX_DIM``, which share the generic kernels).
DIMS = (16, 2, 4, 8, 1, 3, 5, 6, 24, 40, 65)
#: The lengths it learns on but never steps on.
PROCESS_ONLY = (10,)
#: The lengths it scores without learning (the direct kernel), and of those, long calls
#: (the screen, from :data:`~habsom.models.som._kernels_score.SCREEN_MIN_DIM` inputs).
SCORE_ONLY = (13, 32)
SCREENED = (8, 13, 16, 24, 32)
#: The lengths whose read-only batch (process, score) the tests present.
READONLY_BATCH = (2,)
#: The lengths whose strided or read-only scan (step) the tests present.
ODD_SCAN = (6,)

_READOUTS = ("mismatch", "range")  # a non-learning batch: readout_many, range_many


def _frozen(a: np.ndarray) -> np.ndarray:
    b = a.copy()
    b.flags.writeable = False
    return b


def _odd_scans(m: Any, x: np.ndarray) -> None:
    """A strided scan, a read-only one and a strided one that is refused."""
    from habsom.errors import HabsomError

    m.step(np.repeat(x, 2)[::2])
    m.step(_frozen(x))
    bad = np.repeat(x, 2)
    bad[0] = np.nan
    with contextlib.suppress(HabsomError):
        m.step(bad[::2])


def _som(dim: int) -> None:
    """The SOM's kernels for inputs of length ``dim``: learn, step, score, each path."""
    from habsom.models.registry import make_model

    X = np.random.default_rng(dim).random((40, dim))
    for readout in _READOUTS:
        m = make_model("som", dim, seed=0, rows=4, cols=4, novelty=readout, scale="auto")
        if dim not in SCORE_ONLY:
            m.process(X)
        if dim not in SCORE_ONLY + PROCESS_ONLY:
            m.step(X[0])
        m.score(X)
        m.trace(X, learn=False)
        if dim in READONLY_BATCH and readout == "mismatch":
            m.process(_frozen(X))
            m.score(_frozen(X))
        if dim in ODD_SCAN:
            _odd_scans(m, X[0])
    if dim in SCREENED:
        m = make_model("som", dim, seed=0, rows=10, cols=10)
        m.score(np.random.default_rng(1).random((8192, dim)))
    if dim == 16:  # the product path (large maps)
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
    _odd_scans(m, X[0])


def _run(task: str) -> float:
    start = time.process_time()
    if task == "gwr":
        _gwr()
    else:
        _som(int(task))
    return time.process_time() - start


def main() -> int:
    tasks = ["gwr", *(str(d) for d in DIMS + PROCESS_ONLY + SCORE_ONLY)]
    with ProcessPoolExecutor(max_workers=2) as pool:
        for task, cpu in zip(tasks, pool.map(_run, tasks), strict=True):
            print(f"  warm-up {'som dim ' + task if task != 'gwr' else 'gwr'}: {cpu:.1f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
