"""The single-precision screen gives the direct kernel's winners and eq. 1 sums, bit for bit.

The direct kernel is itself checked against ``step`` and eq. 1 written out
(``tests/fleet/test_parallel_scoring.py``); here the screen meets the cases its bound is for:
units closer together than single precision can tell apart, exact duplicates, magnitudes from
``1e-30`` to beyond :data:`habsom.models.som._kernels_screen.SCREEN_MAX`, and inputs of every screened
length.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.models.som import _kernels_learn as KL
from habsom.models.som import _kernels_score as KS
from habsom.models.som import _kernels_screen as KSc


def _direct(
    wt: np.ndarray, y: np.ndarray, X: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = len(X)
    out, sqd, eff = np.empty(n, dtype=np.int64), np.empty(n), np.empty(n)
    kern = KL.kernels(wt.shape[0])
    assert kern is not None
    kern.winners(wt, y, X, out, sqd, eff)
    return out, sqd, eff


def _screened(
    wt: np.ndarray, y: np.ndarray, X: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    sc = KSc.screen(wt)
    assert sc is not None
    n = len(X)
    out = np.full(n, -1, dtype=np.int64)
    sqd, eff = np.full(n, np.nan), np.full(n, np.nan)
    bad, undecided = KSc.winners(wt, y, sc, X, out, sqd, eff)
    assert bad == -1
    return out, sqd, eff, undecided


def _same(wt: np.ndarray, y: np.ndarray, X: np.ndarray) -> int:
    out, sqd, eff, undecided = _screened(wt, y, X)
    ref = _direct(wt, y, X)
    np.testing.assert_array_equal(out, ref[0])
    np.testing.assert_array_equal(sqd, ref[1])  # the same bits, not merely close
    np.testing.assert_array_equal(eff, ref[2])
    return undecided


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.sampled_from([8, 13, 16, 24, 32]),
    gap=st.sampled_from([0.0, 1e-12, 1e-9, 1e-7, 1e-5, 1e-3]),
    scale=st.sampled_from([1e-30, 1e-6, 1.0, 3.0, 1e6, 1e11]),
)
def test_near_twins_get_the_winner_of_eq_1(seed: int, dim: int, gap: float, scale: float) -> None:
    """Pairs of units ``gap`` apart (relative), scans half-way between them: single precision
    cannot tell the twins apart, so the bound must send them to eq. 1."""
    rng = np.random.default_rng(seed)
    units = 40
    W = rng.random((units, dim))
    W[units // 2 :] = W[: units // 2] * (1.0 + gap * rng.standard_normal((units // 2, dim)))
    y = rng.random(units)
    pick = rng.integers(0, units // 2, size=3001)  # an odd count: the last row is alone
    X = 0.5 * (W[pick] + W[pick + units // 2]) + 1e-4 * rng.standard_normal((3001, dim))
    X = np.concatenate([X, rng.random((1000, dim))]) * scale
    wt = np.ascontiguousarray((W * scale).T)
    undecided = _same(wt, y, np.ascontiguousarray(X))
    assert 0 <= undecided <= len(X)
    if gap <= 1e-7 and scale >= 1e-6:
        assert undecided > 0  # the twins were sent to eq. 1, not told apart by the screen


def test_the_undecided_are_few_on_a_trained_map() -> None:
    from habsom import NoveltyFilter

    rng = np.random.default_rng(1)
    f = NoveltyFilter(16, seed=1)
    f.process(rng.random((5000, 16)))
    X = rng.random((20_001, 16))  # blocks of BLOCK rows and an odd last one
    undecided = _same(f._wt, f._y, X)
    assert undecided < 0.01 * len(X)  # the bound is tight enough to leave eq. 1 idle


def test_values_beyond_the_screen_are_measured_by_eq_1() -> None:
    rng = np.random.default_rng(2)
    W = rng.random((30, 16))
    y = rng.random(30)
    X = rng.random((2000, 16))
    X[::7, 3] = KSc.SCREEN_MAX * 4.0  # single precision would overflow on these rows
    X[5::11, 9] = -1e100
    _same(np.ascontiguousarray(W.T), y, X)
    big = np.ascontiguousarray(W.T) * (KSc.SCREEN_MAX * 2.0)
    assert KSc.screen(big) is None  # such a map is not screened at all
    assert KSc.screen(np.ones((KSc.MAX_DIM + 1, 4))) is None


@pytest.mark.parametrize("dim", [4, KS.SCREEN_MIN_DIM, 16])
def test_the_scoring_paths_agree_whether_or_not_they_screen(dim: int) -> None:
    """``winners`` screens long calls of long enough inputs, and the answer does not change."""
    rng = np.random.default_rng(dim)
    wt = np.ascontiguousarray(rng.random((dim, 100)))
    y = rng.random(100)
    n = KS.SCREEN_MIN_ROWS + 3
    X = rng.random((n, dim))
    out, sqd, eff = np.empty(n, dtype=np.int64), np.empty(n), np.empty(n)
    bad, direct = KS.winners(wt, y, X, out, sqd, eff, limit=1e150, n_threads=2)
    assert (bad, direct) == (-1, True)
    ref = _direct(wt, y, X)
    for got, want in zip((out, sqd, eff), ref, strict=True):
        np.testing.assert_array_equal(got, want)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    units=st.sampled_from([1, 2, 7, 64, 100, 129, 300, 1024]),
    dim=st.sampled_from([8, 16]),
    scale=st.sampled_from([1e-20, 1.0, 1e9]),
)
def test_scans_on_the_units_and_maps_of_any_size(
    seed: int, units: int, dim: int, scale: float
) -> None:
    """Scans equal to a unit (squared distance 0: rounding makes some keys negative) and near
    one, on maps whose unit index takes 0 to 10 low bits of the keys' patterns."""
    rng = np.random.default_rng(seed)
    W = rng.random((units, dim)) * scale
    pick = rng.integers(0, units, size=1501)
    X = np.concatenate(
        [
            W[pick],
            W[pick] * (1.0 + 1e-7 * rng.standard_normal((1501, dim))),
            rng.random((500, dim)) * scale,
        ]
    )
    _same(np.ascontiguousarray(W.T), rng.random(units), X)


def test_without_distances_the_winners_are_the_same() -> None:
    rng = np.random.default_rng(4)
    wt = np.ascontiguousarray(rng.random((16, 100)))
    y = rng.random(100)
    X = rng.random((9001, 16))
    sc = KSc.screen(wt)
    assert sc is not None
    ref = _direct(wt, y, X)
    out, eff = np.empty(len(X), dtype=np.int64), np.empty(len(X))
    sqd = np.full(len(X), -1.0)
    bad, undecided = KSc.winners(wt, y, sc, X, out, sqd, eff, distances=False)
    assert bad == -1
    np.testing.assert_array_equal(out, ref[0])
    np.testing.assert_array_equal(eff, ref[2])
    assert (sqd == -1.0).sum() == len(X) - undecided  # eq. 1 only where the band held several
    sqd2 = np.empty(len(X))
    assert KS.winners(wt, y, X, out, sqd2, eff, n_threads=2, distances=False) == (-1, False)
    assert KS.winners(wt, y, X, out, sqd2, eff, n_threads=2) == (-1, True)
    np.testing.assert_array_equal(sqd2, ref[1])


@pytest.mark.parametrize("row", [0, 1, KSc.BLOCK - 1, KSc.BLOCK, KSc.BLOCK + 1, 9000])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 2e150])
def test_the_screen_reports_the_first_bad_row(row: int, value: float) -> None:
    rng = np.random.default_rng(row)
    wt = np.ascontiguousarray(rng.random((16, 50)))
    X = rng.random((9001, 16))
    X[row, 7] = value
    X[row + 1 :: 997, 3] = np.nan  # later bad rows are not the first
    sc = KSc.screen(wt)
    assert sc is not None
    n = len(X)
    bad, _ = KSc.winners(
        wt, rng.random(50), sc, X, np.empty(n, np.int64), np.empty(n), np.empty(n), limit=1e150
    )
    assert bad == row


def test_work_arrays_too_small_are_refused() -> None:
    wt = np.ascontiguousarray(np.random.default_rng(5).random((16, 10)))
    sc = KSc.screen(wt)
    assert sc is not None
    work = KSc.buffers(sc, 100)
    with pytest.raises(ValueError, match="do not fit"):
        KSc.keys(sc, np.zeros((101, 16)), work)
    with pytest.raises(ValueError, match="do not fit"):
        KSc.keys(sc, np.zeros((10, 15)), work)
