"""The parallel exact-winner kernel: the same winners as ``step`` and the serial path, ties included."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom import NoveltyFilter
from habsom import _kernels_score as KS


def _parallel(f: NoveltyFilter, X: np.ndarray) -> np.ndarray:
    wt = f.state_arrays()["weights"].reshape(-1, f.dim).T.copy()
    w2 = np.einsum("ij,ij->j", wt, wt)
    out = np.empty(len(X), dtype=np.int64)
    eps = float(np.finfo(np.float64).eps)
    KS.winners_parallel(
        wt, np.ascontiguousarray(X), w2, 16.0 * (f.dim + 4) * eps, float(w2.max()), out
    )
    return out


def test_parallel_kernel_equals_serial_path_and_steps() -> None:
    rng = np.random.default_rng(0)
    f = NoveltyFilter(16, rows=10, cols=10, seed=1)
    f.process(rng.random((3000, 16)))
    n = KS.MIN_PARALLEL + 777  # a ragged last chunk
    X = rng.random((n, 16))
    X[::97] = X[0]  # repeated scans
    win = _parallel(f, X)
    np.testing.assert_array_equal(win, f.winners(X))  # the serial exact path
    g = NoveltyFilter.from_state(f.state_meta(), f.state_arrays())
    for t in range(0, n, 211):  # the streaming step, no learning, row by row
        g.step(X[t], learn=False, forget=False)
        assert g.last_winner == win[t]


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), levels=st.integers(1, 3))
def test_exact_ties_go_to_the_lowest_index(seed: int, levels: int) -> None:
    """Units with equal weights, scans on a coarse grid: exact ties everywhere."""
    rng = np.random.default_rng(seed)
    f = NoveltyFilter(16, rows=10, cols=10, seed=seed % 1000)
    meta, arrays = f.state_meta(), f.state_arrays()
    w = np.round(rng.random((10, 10, 16)) * levels) / max(levels, 1)
    w[5:] = w[:5]  # every unit of the second half equals one of the first
    arrays["weights"] = w
    f = NoveltyFilter.from_state(meta, arrays)
    X = np.round(rng.random((KS.MIN_PARALLEL + 5, 16)) * levels) / max(levels, 1)
    got = _parallel(f, X)
    np.testing.assert_array_equal(got, f.winners(X))
    W = w.reshape(100, 16)
    for t in range(0, len(X), 503):
        d = np.array([sum((W[j, i] - X[t, i]) ** 2 for i in range(16)) for j in range(100)])
        assert got[t] == int(np.flatnonzero(d == d.min())[0])
