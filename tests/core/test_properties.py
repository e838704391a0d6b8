"""Invariants of the filter, checked with hypothesis."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from habsom import NoveltyFilter

dims = st.integers(1, 6)
maps = st.tuples(st.integers(1, 5), st.integers(1, 5))


@st.composite
def scenario(draw: st.DrawFn) -> tuple[NoveltyFilter, np.ndarray, np.ndarray, np.ndarray]:
    dim = draw(dims)
    rows, cols = draw(maps)
    radius = draw(st.integers(0, 2))
    n = draw(st.integers(1, 120))
    X = draw(arrays(np.float64, (n, dim), elements=st.floats(-2, 2)))
    learn = draw(arrays(np.bool_, n))
    forget = draw(arrays(np.bool_, n))
    f = NoveltyFilter(dim, rows, cols, seed=draw(st.integers(0, 2**32 - 1)), radius=radius)
    return f, X, learn, forget


@settings(max_examples=60, deadline=None)
@given(scenario())
def test_efficacy_stays_in_bounds(
    s: tuple[NoveltyFilter, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    f, X, learn, forget = s
    low = f.params.y0 - 1 / f.params.alpha
    for x, lrn, fgt in zip(X, learn, forget, strict=True):
        nov = f.step(x, learn=bool(lrn), forget=bool(fgt))
        assert low - 1e-12 <= nov <= f.params.y0
        y = f.efficacy
        assert (y >= low - 1e-12).all() and (y <= f.params.y0).all()


@settings(max_examples=60, deadline=None)
@given(scenario())
def test_not_learning_never_changes_state(
    s: tuple[NoveltyFilter, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    f, X, _, forget = s
    f.process(X[: len(X) // 2])  # some history first
    w, y, n = f.weights, f.efficacy, f.n_learned
    first = f.process(X, learn=False)
    for x, fgt in zip(X, forget, strict=True):
        f.step(x, learn=False, forget=bool(fgt))
    again = f.process(X, learn=False, forget=False)
    assert np.array_equal(f.weights, w) and np.array_equal(f.efficacy, y) and f.n_learned == n
    assert np.array_equal(first, again)


@settings(max_examples=30, deadline=None)
@given(scenario(), st.integers(0, 120))
def test_save_load_resume_equals_uninterrupted(
    tmp_path_factory: object, s: tuple[NoveltyFilter, np.ndarray, np.ndarray, np.ndarray], cut: int
) -> None:
    f, X, learn, _ = s
    cut = min(cut, len(X))
    whole = f.copy()
    want = np.array([whole.step(x, learn=bool(lrn)) for x, lrn in zip(X, learn, strict=True)])
    got = [f.step(x, learn=bool(lrn)) for x, lrn in zip(X[:cut], learn[:cut], strict=True)]
    path = Path(str(tmp_path_factory.mktemp("state"))) / "f.npz"  # type: ignore[attr-defined]
    f.save(path)
    g = NoveltyFilter.load(path)
    assert g.params == f.params and g.n_learned == f.n_learned
    got += [g.step(x, learn=bool(lrn)) for x, lrn in zip(X[cut:], learn[cut:], strict=True)]
    assert np.array_equal(np.array(got), want)
    assert np.array_equal(g.weights, whole.weights)
    assert np.array_equal(g.efficacy, whole.efficacy)


def test_state_accessors_are_copies() -> None:
    f = NoveltyFilter(3, 1, 1, seed=0)  # 1 unit: the transposed storage is contiguous too
    w = f.weights
    w[:] = 99.0
    y = f.efficacy
    y[:] = -5.0
    assert (f.weights < 1).all() and (f.efficacy == 1.0).all()
