"""Non-learning winners on several threads: the winners ``step`` picks, ties included."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom import NoveltyFilter
from habsom.models.som import _kernels as K
from habsom.models.som import _kernels_score as KS


def _winners(
    f: NoveltyFilter, X: np.ndarray, n_threads: int
) -> tuple[np.ndarray, np.ndarray | None]:
    wt = f.state_arrays()["weights"].reshape(-1, f.dim).T.copy()
    y = f.state_arrays()["efficacy"].reshape(-1)
    out = np.full(len(X), -1, dtype=np.int64)
    sqd = np.full(len(X), np.nan)
    eff = np.full(len(X), np.nan)
    bad, got = KS.winners(wt, y, np.ascontiguousarray(X), out, sqd, eff, n_threads=n_threads)
    assert bad == -1
    np.testing.assert_array_equal(eff, y[out])
    return out, (sqd if got else None)


def _exact(W: np.ndarray, x: np.ndarray) -> tuple[int, float]:
    """Eq. 1's sequential sum, unit by unit, and the lowest index among the minima."""
    d = []
    for w in W:
        s = 0.0
        for i in range(len(x)):
            e = float(w[i]) - float(x[i])
            s += e * e
        d.append(s)
    arr = np.array(d)
    j = int(np.flatnonzero(arr == arr.min())[0])
    return j, d[j]


@pytest.mark.parametrize(("dim", "rows"), [(16, 10), (16, 30), (40, 10)])
def test_every_thread_count_gives_the_winners_of_step(dim: int, rows: int) -> None:
    rng = np.random.default_rng(dim + rows)
    f = NoveltyFilter(dim, rows=rows, cols=rows, seed=1)
    f.process(rng.random((3000, dim)))
    n = KS.MIN_PARALLEL * 2 + 777  # parts of uneven length
    X = rng.random((n, dim))
    X[::97] = X[0]  # repeated scans
    one, sqd1 = _winners(f, X, 1)
    assert (sqd1 is not None) == KS.uses_direct(dim, rows * rows)
    for k in (2, 3, 5):
        many, sqd = _winners(f, X, k)
        np.testing.assert_array_equal(many, one)
        if sqd1 is not None:
            assert sqd is not None and np.array_equal(sqd, sqd1)
    g = NoveltyFilter.from_state(f.state_meta(), f.state_arrays())
    W = f.weights.reshape(-1, dim)
    for t in range(0, n, 997):  # the streaming step, no learning, row by row
        g.step(X[t], learn=False, forget=False)
        assert g.last_winner == one[t]
        j, d = _exact(W, X[t])
        assert one[t] == j
        if sqd1 is not None:
            assert sqd1[t] == d  # the same bits as eq. 1's sum


def test_the_filter_scores_long_logs_on_threads_with_the_same_numbers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(3)
    f = NoveltyFilter(16, seed=2, novelty="combined", scale=0.5)
    f.process(rng.random((2000, 16)))
    X = rng.random((KS.MIN_PARALLEL * 2 + 5, 16))
    monkeypatch.setenv(KS.THREADS_ENV, "1")
    t1 = f.trace(X, learn=False)
    monkeypatch.setenv(KS.THREADS_ENV, "2")
    t2 = f.trace(X, learn=False)
    for name in ("novelty", "winners", "distance", "efficacy"):
        np.testing.assert_array_equal(getattr(t1, name), getattr(t2, name))
    dist = np.empty(len(X))
    K.winner_distances(f._wt, X, t1.winners, dist)
    np.testing.assert_array_equal(t1.distance, dist)  # sqrt of the kernel's sum, bit for bit


@pytest.mark.parametrize("raw", ["0", "-2", "two", "1.5"])
def test_a_bad_thread_setting_is_refused_by_name(raw: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KS.THREADS_ENV, raw)
    with pytest.raises(ValueError, match=KS.THREADS_ENV):
        KS.threads()


def test_threads_follow_the_setting(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KS.THREADS_ENV, "3")
    assert KS.threads() == 3
    monkeypatch.delenv(KS.THREADS_ENV)
    assert KS.threads() >= 1


def _score_in_child(seed: int) -> list[int]:
    f = NoveltyFilter(16, seed=seed)
    X = np.random.default_rng(seed).random((KS.MIN_PARALLEL * 2, 16))
    return [int(v) for v in f.winners(X)[:50]]


def test_a_process_forked_after_threaded_scoring_can_score() -> None:
    """No thread outlives a call, so a forked child is safe (OpenMP's pools are not)."""
    expected = [_score_in_child(s) for s in (4, 5)]  # threaded, in this process
    ctx = multiprocessing.get_context("fork")
    with cf.ProcessPoolExecutor(2, mp_context=ctx) as pool:
        assert list(pool.map(_score_in_child, (4, 5), timeout=120)) == expected


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), levels=st.integers(1, 3), k=st.integers(1, 4))
def test_exact_ties_go_to_the_lowest_index(seed: int, levels: int, k: int) -> None:
    """Units with equal weights, scans on a coarse grid: exact ties everywhere."""
    rng = np.random.default_rng(seed)
    f = NoveltyFilter(16, rows=10, cols=10, seed=seed % 1000)
    meta, arrays = f.state_meta(), f.state_arrays()
    w = np.round(rng.random((10, 10, 16)) * levels) / max(levels, 1)
    w[5:] = w[:5]  # every unit of the second half equals one of the first
    arrays["weights"] = w
    f = NoveltyFilter.from_state(meta, arrays)
    X = np.round(rng.random((KS.MIN_PARALLEL + 5, 16)) * levels) / max(levels, 1)
    got, _ = _winners(f, X, k)
    W = w.reshape(100, 16)
    for t in range(0, len(X), 503):
        assert got[t] == _exact(W, X[t])[0]


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("dim", [16, 40])
def test_a_bad_value_in_any_part_is_reported_at_its_row(k: int, dim: int) -> None:
    """The first bad row wins, whichever part finds it (the outputs are then undefined: the
    callers discard them, see the next test)."""
    f = NoveltyFilter(dim, seed=0)
    wt = f.state_arrays()["weights"].reshape(-1, dim).T.copy()
    y = f.state_arrays()["efficacy"].reshape(-1)
    n = KS.MIN_PARALLEL * 2
    for row, value in ((n - 1, np.nan), (n // 2 + 3, np.inf), (5, 1e300)):
        X = np.random.default_rng(row).random((n, dim))
        X[row, dim // 2] = value
        X[row + 1 :: 4001, 0] = np.nan  # later bad rows: the first is reported
        out = np.empty(n, dtype=np.int64)
        bad, _ = KS.winners(wt, y, X, out, np.empty(n), np.empty(n), limit=1e150, n_threads=k)
        assert bad == row


def test_the_filter_refuses_a_long_bad_batch_unchanged() -> None:
    from habsom.errors import InputError

    rng = np.random.default_rng(9)
    f = NoveltyFilter(16, seed=3)
    f.process(rng.random((500, 16)))
    before = f.last_winner, f.last_distance, f.state_arrays()
    X = rng.random((KS.MIN_PARALLEL * 3, 16))
    X[-2, 7] = np.nan
    calls = (
        f.score,
        f.winners,
        lambda A: f.process(A, learn=False),
        lambda A: f.trace(A, learn=False),
    )
    for call in calls:
        with pytest.raises(InputError, match="NaN"):
            call(X)
        assert (f.last_winner, f.last_distance) == before[:2]
        for name, arr in f.state_arrays().items():
            np.testing.assert_array_equal(arr, before[2][name])


@pytest.mark.parametrize(("dim", "n"), [(16, KS.SCREEN_MIN_ROWS + 1), (4, 3000), (40, 3000)])
def test_score_leaves_the_last_distance_of_every_path(dim: int, n: int) -> None:
    """Screened (no distances computed but the last), direct, and matrix-product paths: after
    ``score`` the filter's last winner and distance are those of the last row, by eq. 1."""
    rng = np.random.default_rng(dim)
    f = NoveltyFilter(dim, seed=2)
    f.process(rng.random((300, dim)))
    X = rng.random((n, dim))
    f.score(X)
    W = f.state_arrays()["weights"].reshape(-1, dim)
    c, d = _exact(W, X[-1])
    assert f.last_winner == c
    assert f.last_distance == np.sqrt(d)
    assert f.trace(X, learn=False).distance[-1] == np.sqrt(d)
