"""Bad input gets a clear error naming the problem, and the state is unchanged.

The input checks are the model protocol's, so they run over every registered model; the
checks of each model's own parameters follow (the GWR's: ``tests/models/test_gwr_bad_input.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from habsom import InputError, NoveltyFilter
from habsom.core.protocol import NoveltyModel
from habsom.models.registry import MODELS, make_model
from tests.unchanged import assert_unchanged, snapshot

#: A fresh model of each registered kind, on inputs of length 4 (the fixture trains it a little).
TRAINED: dict[str, Callable[[], NoveltyModel]] = {
    "som": lambda: NoveltyFilter(4, 3, 3, seed=1),
    "gwr": lambda: make_model("gwr", 4, seed=1, activity_threshold="auto", calibration_window=5),
}


def test_every_model_is_checked() -> None:
    assert TRAINED.keys() == MODELS.keys()


@pytest.fixture(params=list(TRAINED))
def model(request: pytest.FixtureRequest) -> NoveltyModel:
    m = TRAINED[request.param]()
    m.process(np.random.default_rng(0).random((60, 4)))
    return m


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
@pytest.mark.parametrize("learn", [True, False])
def test_step_refuses(model: NoveltyModel, x: Any, match: str, learn: bool) -> None:
    snap = snapshot(model)
    with pytest.raises(InputError, match=match):
        model.step(x, learn=learn)
    assert_unchanged(model, snap)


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
def test_process_refuses(model: NoveltyModel, X: Any, match: str) -> None:
    snap = snapshot(model)
    for call in (model.process, model.trace, model.score):
        with pytest.raises(InputError, match=match):
            call(X)
    assert_unchanged(model, snap)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("row", [0, 57, 99])
def test_one_bad_row_refuses_whole_batch(model: NoveltyModel, bad: float, row: int) -> None:
    X = np.random.default_rng(2).random((100, 4))
    X[row, 2] = bad
    snap = snapshot(model)
    for learn in (True, False):
        with pytest.raises(InputError, match=f"index \\({row}, 2\\)"):
            model.process(X, learn=learn)
    assert_unchanged(model, snap)


def test_process_empty_batch(model: NoveltyModel) -> None:
    snap = snapshot(model)
    assert model.process(np.empty((0, 4))).shape == (0,)
    assert_unchanged(model, snap)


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
