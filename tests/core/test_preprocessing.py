from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from habsom import InputError, ranges_to_inputs


@given(arrays(np.float64, st.integers(1, 40), elements=st.floats(0, 100)), st.floats(0.1, 10))
def test_inputs_in_unit_interval_and_inverted(r: np.ndarray, max_range: float) -> None:
    v = ranges_to_inputs(r, max_range)
    assert ((v >= 0) & (v <= 1)).all()
    assert (v[r >= max_range] == 0).all()
    order = np.argsort(r, kind="stable")
    assert (np.diff(v[order]) <= 0).all()  # nearer objects give larger inputs


def test_values() -> None:
    assert ranges_to_inputs([0.0, 2.0, 4.0, np.inf]).tolist() == [1.0, 0.5, 0.0, 0.0]


@pytest.mark.parametrize(
    ("bad", "match"),
    [([1.0, -0.1], "negative"), ([np.nan], "NaN"), (["a"], "numeric")],
)
def test_bad_ranges(bad: Any, match: str) -> None:
    with pytest.raises(InputError, match=match):
        ranges_to_inputs(bad)


def test_rep117_special_values() -> None:
    """REP 117: +inf nothing in range (0), -inf too close (1), NaN no valid reading."""
    got = ranges_to_inputs([np.inf, -np.inf, np.nan, 1.0], nan="no-echo")
    assert got.tolist() == [0.0, 1.0, 0.0, 0.75]
    with pytest.raises(InputError, match="REP 117"):
        ranges_to_inputs([1.0, np.nan])


def test_bad_max_range() -> None:
    with pytest.raises(ValueError, match="max_range"):
        ranges_to_inputs([1.0], 0.0)
