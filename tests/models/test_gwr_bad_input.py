"""Bad input to the GWR gets a clear error naming the problem, and the state is unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from habsom import InputError
from habsom.models.gwr import GrowingNoveltyFilter


def snapshot(g: GrowingNoveltyFilter) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    return g.state_arrays(), g.state_meta()


def assert_unchanged(
    g: GrowingNoveltyFilter, snap: tuple[dict[str, np.ndarray], dict[str, Any]]
) -> None:
    arrays, meta = g.state_arrays(), g.state_meta()
    assert all(np.array_equal(arrays[k], snap[0][k]) for k in arrays)
    assert meta == snap[1]


@pytest.fixture
def net() -> GrowingNoveltyFilter:
    g = GrowingNoveltyFilter(4, seed=1, activity_threshold="auto", calibration_window=5)
    g.process(np.random.default_rng(0).random((60, 4)))
    return g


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
def test_step_refuses(net: GrowingNoveltyFilter, x: Any, match: str, learn: bool) -> None:
    snap = snapshot(net)
    with pytest.raises(InputError, match=match):
        net.step(x, learn=learn)
    assert_unchanged(net, snap)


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
def test_process_refuses(net: GrowingNoveltyFilter, X: Any, match: str) -> None:
    snap = snapshot(net)
    for call in (net.process, net.trace, net.score):
        with pytest.raises(InputError, match=match):
            call(X)
    assert_unchanged(net, snap)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("row", [0, 57, 99])
def test_one_bad_row_refuses_whole_batch(net: GrowingNoveltyFilter, bad: float, row: int) -> None:
    X = np.random.default_rng(2).random((100, 4))
    X[row, 2] = bad
    snap = snapshot(net)
    for learn in (True, False):
        with pytest.raises(InputError, match=f"index \\({row}, 2\\)"):
            net.process(X, learn=learn)
    assert_unchanged(net, snap)


def test_empty_batch(net: GrowingNoveltyFilter) -> None:
    snap = snapshot(net)
    assert net.process(np.empty((0, 4))).shape == (0,)
    assert_unchanged(net, snap)


def test_values_whose_distances_would_overflow_are_refused(net: GrowingNoveltyFilter) -> None:
    snap = snapshot(net)
    with pytest.raises(InputError, match=r"beyond \+-1e\+150 .* at \[0, 1, 2, 3\]"):
        net.step(np.full(4, 1e200))
    X = np.zeros((3, 4))
    X[2, 1] = -1e151
    with pytest.raises(InputError, match=r"beyond .*index \(2, 1\)"):
        net.process(X)
    assert_unchanged(net, snap)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"activity_threshold": 0.0}, r"activity_threshold=0.0 must lie in \(0, 1\]"),
        ({"activity_threshold": 1.5}, "activity_threshold"),
        ({"activity_threshold": "often"}, "activity_threshold"),
        ({"firing_threshold": float("nan")}, "firing_threshold"),
        ({"eps_winner": 1.5}, r"eps_winner=1.5 must lie in \[0, 1\]"),
        ({"eps_neighbour": -0.1}, "eps_neighbour"),
        ({"tau_winner": 1.0}, "tau_winner=1.0 is below alpha"),
        ({"tau_recover": 0.5}, "overshoot"),
        ({"alpha": 0.0}, "alpha"),
        ({"y0": -1.0}, "y0"),
        ({"max_age": 0}, "max_age=0 must be at least 1"),
        ({"max_nodes": 1}, "max_nodes=1 must be at least 2"),
        ({"max_nodes": 2.5}, "max_nodes=2.5 must be an integer"),
        ({"calibration_window": 1}, "calibration_window"),
        ({"novelty": "surprise"}, "novelty='surprise' must be one of"),
        ({"scale": -1.0}, "scale"),
        ({"dim": 0}, "dim"),
        ({"eps_winner": "0.1"}, "number"),
    ],
)
def test_parameters_validated(kwargs: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = {"dim": 4, **kwargs}
    with pytest.raises(ValueError, match=match):
        GrowingNoveltyFilter(**args)
