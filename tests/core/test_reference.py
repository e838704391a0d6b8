"""The compiled filter against the plain reference of the specification (tests/naive.py)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from habsom import NoveltyFilter
from tests.naive import PARAMS, NaiveFilter

SHAPES = [(10, 10, 16), (1, 1, 3), (1, 7, 4), (3, 5, 2), (6, 4, 24)]


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: "x".join(map(str, s)))
@pytest.mark.parametrize("params", PARAMS, ids=lambda p: ",".join(p) or "paper")
def test_matches_reference(shape: tuple[int, int, int], params: dict[str, Any]) -> None:
    dim = shape[2]
    rng = np.random.default_rng(hash((shape, tuple(params))) % 2**32)
    w0 = rng.random(shape)
    ref = NaiveFilter(w0.tolist(), **params)
    f = NoveltyFilter.from_weights(w0, **params)
    # Inputs from a few clusters, so that units really habituate, plus fresh noise.
    centres = rng.random((4, dim))
    X = centres[rng.integers(0, 4, 160)] + 0.05 * rng.standard_normal((160, dim))
    learn = rng.random(160) < 0.7
    forget = rng.random(160) < 0.5
    for t in range(160):
        want, want_c = ref.step(X[t].tolist(), bool(learn[t]), bool(forget[t]))
        got = f.step(X[t], learn=bool(learn[t]), forget=bool(forget[t]))
        assert got == pytest.approx(want, abs=1e-12)
        assert f.last_winner == want_c
    np.testing.assert_allclose(f.weights, np.array(ref.w), rtol=0, atol=1e-12)
    np.testing.assert_allclose(f.efficacy, np.array(ref.y), rtol=0, atol=1e-12)
    assert f.efficacy.min() < params.get("y0", 1.0) - 1e-3  # something habituated


@pytest.mark.parametrize("learn", [True, False])
@pytest.mark.parametrize("forget", [True, False])
@pytest.mark.parametrize("shape", SHAPES[:3], ids=lambda s: "x".join(map(str, s)))
def test_process_equals_steps_bit_for_bit(
    shape: tuple[int, int, int], learn: bool, forget: bool
) -> None:
    rows, cols, dim = shape
    rng = np.random.default_rng(7)
    a = NoveltyFilter(dim, rows, cols, seed=3)
    a.process(rng.random((50, dim)))  # some habituation first, so efficacies differ
    b = a.copy()
    X = rng.random((9000, dim))  # more than one chunk of the non-learning path
    got, winners = a.process(X, learn=learn, forget=forget, return_winners=True)
    want = np.empty(len(X))
    want_w = np.empty(len(X), dtype=np.int64)
    for t, x in enumerate(X):
        want[t] = b.step(x, learn=learn, forget=forget)
        want_w[t] = b.last_winner or 0
    assert np.array_equal(got, want)
    assert np.array_equal(winners, want_w)
    assert np.array_equal(a.weights, b.weights)
    assert np.array_equal(a.efficacy, b.efficacy)


def test_non_learning_winners_exact_on_near_ties() -> None:
    """Inputs equidistant from two units: the matrix-product path must still pick the exact winner."""
    rng = np.random.default_rng(11)
    w = rng.random((4, 4, 16))
    w[0, 1] = w[2, 3] + 1e-15  # two almost identical units
    f = NoveltyFilter.from_weights(w)
    X = np.vstack([w[2, 3] + 1e-9 * rng.standard_normal((200, 16)), rng.random((200, 16))])
    g = f.copy()
    _, winners = f.process(X, learn=False, return_winners=True)
    for t, x in enumerate(X):
        g.step(x, learn=False)
        assert winners[t] == g.last_winner


def test_tie_goes_to_lowest_index() -> None:
    w = np.zeros((2, 3, 2))
    f = NoveltyFilter.from_weights(w)
    f.step([0.5, 0.5])
    assert f.last_winner == 0
    assert f.winners(np.array([[0.1, 0.2]])).tolist() == [0]


def test_neighbourhood_is_chebyshev_without_wrap() -> None:
    f = NoveltyFilter(2, 5, 5, seed=0, radius=1)
    w = f.weights
    w[0, 0] = [0.0, 0.0]  # make corner unit (0, 0) the winner
    f = NoveltyFilter.from_weights(w)
    before = f.weights
    f.step([0.0, 0.0], forget=False)
    moved = np.any(f.weights != before, axis=2)
    expect = np.zeros((5, 5), bool)
    expect[:2, :2] = True
    # (0,0) itself does not move (it sits on the input); its 3 in-grid neighbours do.
    expect[0, 0] = False
    assert np.array_equal(moved, expect)
    habituated = f.efficacy < 1.0
    want = np.zeros((5, 5), bool)
    want[:2, :2] = True
    assert np.array_equal(habituated, want)  # no wrap-around to row 4 or column 4
