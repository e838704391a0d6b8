"""GWR state files: inconsistent states are refused, naming the problem; ``with_params``
keeps what still applies. That a resumed network continues bit for bit, and that a file is
tagged with its model, is the conformance suite's (``tests/models/conformance.py``)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest

from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter

PARAMS: list[dict[str, Any]] = [
    {},
    {"activity_threshold": "auto", "calibration_window": 30, "novelty": "combined"},
    {"max_nodes": 6, "activity_threshold": 0.9, "firing_threshold": 0.6, "max_age": 3},
]


def drifting(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    centres = rng.random((5, 4))
    return np.asarray(centres[(np.arange(n) * 5) // n] + 0.05 * rng.standard_normal((n, 4)))


def _tamper(g: GrowingNoveltyFilter, **changes: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    meta, arrays = g.state_meta(), g.state_arrays()
    for k, v in changes.items():
        if k in arrays:
            arrays[k] = v
        else:
            meta[k] = v
    return meta, arrays


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"node_ids": np.array([0, 0, 1])}, "node_ids"),
        ({"node_ids": np.array([5])}, "node_ids"),
        ({"weights": np.full((3, 4), np.nan)}, "weights"),
        ({"efficacy": np.array([2.0, 0.5, 0.5])}, "efficacy"),
        ({"edges": np.array([[0, 7, 1]])}, "edge"),
        ({"edges": np.array([[0, 1, 99]])}, "ages"),
        ({"edges": np.array([[1, 0, 1]])}, "i < j"),
        ({"edges": np.array([[0, 1, 1], [0, 1, 2]])}, "twice"),
        ({"edges": np.zeros((0, 3), dtype=np.int64)}, "no edge"),
        ({"slots_used": 10**9}, "slots_used"),
        ({"n_learned": -1}, "n_learned"),
        ({"params": {"max_nodes": 1}}, "max_nodes"),
        ({"params": "x"}, "params"),
        ({"calibration": np.zeros(3)}, "calibration"),
        ({"dim": 0}, "dim"),
    ],
)
def test_hostile_states_refused(change: dict[str, Any], match: str) -> None:
    g = GrowingNoveltyFilter(4, seed=0, max_nodes=3, activity_threshold=1.0, firing_threshold=1.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        g.process(drifting(50, 0))
    assert g.n_nodes == 3
    meta, arrays = _tamper(g, **change)
    with pytest.raises(ValueError, match=match):
        GrowingNoveltyFilter.from_state(meta, arrays)


def test_with_params_keeps_what_still_applies() -> None:
    g = GrowingNoveltyFilter(4, seed=0, activity_threshold="auto", calibration_window=20)
    g.process(drifting(300, 3))
    a_t, scale = g.activity_threshold, g.scale
    assert a_t is not None and scale is not None
    same = g.with_params(novelty="combined")
    assert same.activity_threshold == a_t and same.scale == scale
    assert np.array_equal(same.weights, g.weights) and np.array_equal(same.edges, g.edges)
    fixed = g.with_params(activity_threshold=0.5, scale=0.2)
    assert fixed.activity_threshold == 0.5 and fixed.scale == 0.2
    again = g.with_params(calibration_window=30)
    assert again.activity_threshold is None and not again.calibrated
    with pytest.raises(ValueError, match="max_nodes"):
        g.with_params(max_nodes=5)
