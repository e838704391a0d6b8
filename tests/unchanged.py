"""A model's whole state before and after something that must not change it."""

from __future__ import annotations

from typing import Any

import numpy as np

from habsom.core.protocol import NoveltyModel

State = tuple[dict[str, np.ndarray], dict[str, Any]]


def snapshot(m: NoveltyModel) -> State:
    """Everything a state file would hold: the arrays (copies) and the metadata."""
    return {k: np.array(v, copy=True) for k, v in m.state_arrays().items()}, m.state_meta()


def assert_unchanged(m: NoveltyModel, snap: State) -> None:
    """``m``'s state is the one ``snap`` took, to the bit (NaN where NaN was)."""
    arrays, meta = m.state_arrays(), m.state_meta()
    assert arrays.keys() == snap[0].keys()
    for k, v in arrays.items():
        assert v.dtype == snap[0][k].dtype and np.array_equal(v, snap[0][k], equal_nan=True), k
    assert meta == snap[1]
