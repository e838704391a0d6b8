"""The GWR's own parameters get a clear error naming the parameter and what it accepts.

What every model refuses alike (wrong shapes, NaN, values whose distances would overflow, a
bad row in a batch, with the state unchanged) is the conformance suite's
(``tests/models/conformance.py``).
"""

from __future__ import annotations

from typing import Any

import pytest

from habsom.models.gwr import GrowingNoveltyFilter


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
