"""The compiled GWR against the plain reference of its specification (naive_gwr.py)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter
from tests.models.naive_gwr import NaiveGWR

CASES: list[tuple[str, dict[str, Any], int]] = [
    ("defaults", {}, 600),
    ("removals", {"max_age": 4, "activity_threshold": 0.6, "firing_threshold": 0.5}, 1500),
    ("capacity", {"max_nodes": 7, "activity_threshold": 0.9, "firing_threshold": 0.6}, 800),
    (
        "auto-combined",
        {
            "activity_threshold": "auto",
            "novelty": "combined",
            "calibration_window": 20,
            "calibration_quantile": 0.75,
            "scale_window": 50,
            "scale_refresh": 7,
            "firing_threshold": 0.5,
            "max_age": 6,
            "max_nodes": 40,
        },
        1200,
    ),
    ("mismatch-fixed", {"novelty": "mismatch", "scale": 0.3, "activity_threshold": 0.7}, 800),
    (
        "habituation",
        {
            "alpha": 2.0,
            "y0": 0.8,
            "tau_winner": 2.5,
            "tau_neighbour": 4.0,
            "tau_recover": 9.0,
            "firing_threshold": 0.6,
            "eps_winner": 0.5,
            "eps_neighbour": 0.2,
            "max_age": 8,
        },
        1000,
    ),
]


def stream(n: int, dim: int, seed: int) -> NDArray[np.float64]:
    """Runs of scans from drifting clusters: old regions fall out of use, so edges age out
    and nodes go."""
    rng = np.random.default_rng(seed)
    centres = rng.random((6, dim))
    phase = (np.arange(n) * 6) // max(n, 1)
    X = centres[(phase + (np.arange(n) // 15) % 2) % 6] + 0.05 * rng.standard_normal((n, dim))
    X[rng.random(n) < 0.05] = rng.random(dim)  # outliers
    return np.asarray(X, dtype=np.float64)


def assert_same(g: GrowingNoveltyFilter, ref: NaiveGWR) -> None:
    ids = sorted(ref.w)
    assert g.node_ids.tolist() == ids
    assert np.array_equal(g.weights, np.array([ref.w[i] for i in ids]))
    assert np.array_equal(g.efficacy, np.array([ref.h[i] for i in ids]))
    assert [tuple(e) for e in g.edges.tolist()] == ref.edge_list()
    assert g.insertions_refused == ref.refused


@pytest.mark.parametrize(("label", "params", "n"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("forget", [True, False])
def test_step_matches_reference(label: str, params: dict[str, Any], n: int, forget: bool) -> None:
    dim = 5
    X = stream(n, dim, seed=len(label))
    g = GrowingNoveltyFilter(dim, seed=3, **params)
    ref = NaiveGWR(g.weights.tolist(), **params)
    learn = np.random.default_rng(7).random(n) < 0.85
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        for i, x in enumerate(X):
            got = g.step(x, learn=bool(learn[i]), forget=forget)
            want = ref.step(x.tolist(), bool(learn[i]), forget)
            assert got == want[0], f"scan {i}"
            assert g.last_winner == want[1]
            if i % 97 == 0:
                assert_same(g, ref)
    assert_same(g, ref)
    assert g.insertions > 0


def test_streams_exercise_removal_and_capacity() -> None:
    """The cases above really reach removals and a full network (else they test less)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        g = GrowingNoveltyFilter(5, seed=3, **CASES[1][1])
        g.process(stream(CASES[1][2], 5, seed=len(CASES[1][0])))
        assert g.removals > 0
        g = GrowingNoveltyFilter(5, seed=3, **CASES[2][1])
        g.process(stream(CASES[2][2], 5, seed=len(CASES[2][0])))
        assert g.at_capacity and g.insertions_refused > 0


@pytest.mark.parametrize(("label", "params", "n"), CASES, ids=[c[0] for c in CASES])
def test_process_matches_reference(label: str, params: dict[str, Any], n: int) -> None:
    dim = 5
    X = stream(n, dim, seed=len(label) + 1)
    g = GrowingNoveltyFilter(dim, seed=4, **params)
    ref = NaiveGWR(g.weights.tolist(), **params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        tr = g.trace(X)
    want = [ref.step(x.tolist()) for x in X]
    assert tr.novelty.tolist() == [w[0] for w in want]
    assert tr.winners.tolist() == [w[1] for w in want]
    assert tr.distance.tolist() == [w[2] for w in want]
    assert tr.efficacy.tolist() == [w[3] for w in want]
    assert_same(g, ref)
    if g.params.calibrates:
        assert g.calibrated and g.activity_threshold == ref.a_t and g.scale == ref.scale


def test_sixteen_inputs_hundred_nodes() -> None:
    """The benchmark's shape (16 inputs, up to 100 nodes, full), against the reference."""
    rng = np.random.default_rng(0)
    X = rng.random((3000, 16))
    params: dict[str, Any] = {"max_nodes": 100, "firing_threshold": 0.3}
    g = GrowingNoveltyFilter(16, seed=0, **params)
    ref = NaiveGWR(g.weights.tolist(), **params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        nov = g.process(X, forget=False)
    assert nov.tolist() == [ref.step(x.tolist(), True, False)[0] for x in X]
    assert_same(g, ref)
    assert g.at_capacity
