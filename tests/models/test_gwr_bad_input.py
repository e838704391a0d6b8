"""Bad input to the GWR gets a clear error naming the problem, and the state is unchanged.

What every model refuses alike (wrong shapes, NaN, a bad row in a batch) is checked over all
models, this one included, in ``tests/core/test_bad_input.py``; here, what is the GWR's own.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from habsom import InputError
from habsom.models.gwr import GrowingNoveltyFilter
from tests.unchanged import assert_unchanged, snapshot


@pytest.fixture
def net() -> GrowingNoveltyFilter:
    g = GrowingNoveltyFilter(4, seed=1, activity_threshold="auto", calibration_window=5)
    g.process(np.random.default_rng(0).random((60, 4)))
    return g


def test_values_whose_distances_would_overflow_are_refused(net: GrowingNoveltyFilter) -> None:
    snap = snapshot(net)
    with pytest.raises(InputError, match=r"beyond \+-1e\+150 at \[0, 1, 2, 3\]"):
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
        ({"max_age": 0}, r"max_age=0 must lie in \[1, 2\*\*24\]"),
        ({"max_nodes": 1}, r"max_nodes=1 must lie in \[2, 2\*\*24\]"),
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
