"""Bad input gets a clear error naming the problem, and the state is unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from habsom import InputError, NoveltyFilter


def snapshot(f: NoveltyFilter) -> tuple[np.ndarray, np.ndarray, int]:
    return f.weights, f.efficacy, f.n_learned


def assert_unchanged(f: NoveltyFilter, snap: tuple[np.ndarray, np.ndarray, int]) -> None:
    assert np.array_equal(f.weights, snap[0])
    assert np.array_equal(f.efficacy, snap[1])
    assert f.n_learned == snap[2]


@pytest.fixture
def filt() -> NoveltyFilter:
    f = NoveltyFilter(4, 3, 3, seed=1)
    f.process(np.random.default_rng(0).random((20, 4)))
    return f


@pytest.mark.parametrize(
    ("x", "match"),
    [
        ([0.1, 0.2, 0.3], r"shape \(4,\)"),
        ([0.1, 0.2, 0.3, 0.4, 0.5], r"shape \(4,\)"),
        ([[0.1, 0.2, 0.3, 0.4]], r"shape \(4,\)"),
        ([0.1, np.nan, 0.3, 0.4], "NaN or infinite values at \\[1\\]"),
        ([0.1, 0.2, np.inf, 0.4], "NaN or infinite"),
        (["a", "b", "c", "d"], "numeric"),
        ([0.1, None, 0.3, 0.4], "NaN or infinite"),
        ({"a": 1}, "numeric|shape"),
        (np.zeros((2, 2, 4)), "shape"),
    ],
)
def test_step_refuses(filt: NoveltyFilter, x: Any, match: str) -> None:
    snap = snapshot(filt)
    with pytest.raises(InputError, match=match):
        filt.step(x)
    assert_unchanged(filt, snap)


@pytest.mark.parametrize(
    ("X", "match"),
    [
        (np.zeros((5, 3)), "4 columns"),
        (np.zeros(4), "2-d"),
        (np.zeros((2, 3, 4)), "2-d"),
        ([["x"] * 4], "numeric"),
        ([[0.0] * 4, [0.0] * 3], "numeric"),  # ragged
    ],
)
def test_process_refuses(filt: NoveltyFilter, X: Any, match: str) -> None:
    snap = snapshot(filt)
    with pytest.raises(InputError, match=match):
        filt.process(X)
    assert_unchanged(filt, snap)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("row", [0, 57, 99])
def test_one_bad_row_refuses_whole_batch(filt: NoveltyFilter, bad: float, row: int) -> None:
    X = np.random.default_rng(2).random((100, 4))
    X[row, 2] = bad
    snap = snapshot(filt)
    for learn in (True, False):
        with pytest.raises(InputError, match=f"index \\({row}, 2\\)"):
            filt.process(X, learn=learn)
    assert_unchanged(filt, snap)


def test_process_empty_batch(filt: NoveltyFilter) -> None:
    snap = snapshot(filt)
    assert filt.process(np.empty((0, 4))).shape == (0,)
    assert_unchanged(filt, snap)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tau_winner": 1.0}, "tau_winner=1.0 is below alpha"),
        ({"tau_recover": 0.5}, "overshoot"),
        ({"eta": 1.5}, r"eta=1.5 must lie in \[0, 1\]"),
        ({"eta": -0.1}, "eta"),
        ({"eta_neighbour": 2.0}, "eta_neighbour"),
        ({"radius": -1}, "radius"),
        ({"radius": 1.5}, "radius"),
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"y0": -1.0}, "y0"),
        ({"stimulus": "foo"}, "stimulus"),
        ({"rows": 0}, "rows"),
        ({"dim": 2.5}, "dim"),
        ({"eta": "0.25"}, "number"),
    ],
)
def test_parameters_validated(kwargs: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = {"dim": 4, **kwargs}
    with pytest.raises(ValueError, match=match):
        NoveltyFilter(**args)


def test_from_weights_validated() -> None:
    with pytest.raises(InputError, match="3-d"):
        NoveltyFilter.from_weights(np.zeros((3, 4)))
    with pytest.raises(InputError, match="NaN"):
        NoveltyFilter.from_weights(np.full((2, 2, 3), np.nan))
