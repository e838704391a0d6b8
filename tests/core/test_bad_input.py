"""The SOM's own parameters and initial weights get a clear error naming the problem.

What every model refuses alike (wrong shapes, NaN, a bad row in a batch, with the state
unchanged) is the conformance suite's (``tests/models/conformance.py``); the GWR's own
parameters are checked in ``tests/models/test_gwr_bad_input.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from habsom import InputError, NoveltyFilter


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
