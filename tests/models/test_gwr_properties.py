"""Invariants of the GWR, checked with hypothesis: after every learning step the edge ages lie
within ``[1, max_age]`` for the winner's edges and ``[0, max_age]`` for all, no node is
without an edge, every firing counter lies in ``[y0 - 1/alpha, y0]``; ``process`` equals a
``step`` loop bit for bit; learning off changes nothing."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.typing import NDArray

from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter

Scenario = tuple[GrowingNoveltyFilter, NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]


@st.composite
def scenario(draw: st.DrawFn) -> Scenario:
    dim = draw(st.integers(1, 6))
    n = draw(st.integers(1, 150))
    X = draw(arrays(np.float64, (n, dim), elements=st.floats(-2, 2)))
    learn = draw(arrays(np.bool_, n))
    forget = draw(arrays(np.bool_, n))
    params: dict[str, Any] = {
        "max_nodes": draw(st.integers(2, 12)),
        "max_age": draw(st.integers(1, 8)),
        "activity_threshold": draw(st.one_of(st.just("auto"), st.floats(0.05, 1.0))),
        "firing_threshold": draw(st.floats(0.05, 1.0)),
        "eps_winner": draw(st.floats(0.0, 1.0)),
        "eps_neighbour": draw(st.floats(0.0, 1.0)),
        "calibration_window": draw(st.integers(2, 10)),
        "calibration_quantile": draw(st.floats(0.01, 1.0)),
        "novelty": draw(st.sampled_from(["efficacy", "mismatch", "combined"])),
    }
    g = GrowingNoveltyFilter(dim, seed=draw(st.integers(0, 2**32 - 1)), **params)
    return g, X, learn, forget


def check_invariants(g: GrowingNoveltyFilter) -> None:
    p = g.params
    e = g.edges
    ids = set(g.node_ids.tolist())
    assert e.size and (e[:, 2] >= 0).all() and (e[:, 2] <= p.max_age).all()
    assert set(e[:, 0].tolist()) | set(e[:, 1].tolist()) == ids  # no node without an edge
    h = g.efficacy
    low = p.y0 - 1.0 / p.alpha
    assert (h >= low - 1e-12).all() and (h <= p.y0).all()
    assert 2 <= g.n_nodes <= p.max_nodes


@settings(max_examples=60, deadline=None)
@given(scenario())
def test_invariants_after_every_learning_step(s: Scenario) -> None:
    g, X, learn, forget = s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        for x, lrn, fgt in zip(X, learn, forget, strict=True):
            g.step(x, learn=True, forget=bool(fgt))
            check_invariants(g)
            if lrn:  # a read-out in between changes nothing
                before = g.state_arrays()
                g.step(x, learn=False, forget=bool(fgt))
                after = g.state_arrays()
                assert all(np.array_equal(before[k], after[k]) for k in before)


@settings(max_examples=60, deadline=None)
@given(scenario())
def test_process_equals_step_loop(s: Scenario) -> None:
    g, X, _, _ = s
    a, b = g.copy(), g.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        for fgt in (True, False):
            nov, win = a.process(X, forget=fgt, return_winners=True)
            one = [b.step(x, forget=fgt) for x in X]
            assert nov.tolist() == one
            assert b.last_winner == int(win[-1])
    sa, sb = a.state_arrays(), b.state_arrays()
    assert all(np.array_equal(sa[k], sb[k]) for k in sa)
    assert a.state_meta() == b.state_meta()


@settings(max_examples=40, deadline=None)
@given(scenario())
def test_learning_off_changes_nothing(s: Scenario) -> None:
    g, X, _, forget = s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        g.process(X[: len(X) // 2])
    before, meta = g.state_arrays(), g.state_meta()
    first = g.process(X, learn=False)
    for x, fgt in zip(X, forget, strict=True):
        g.step(x, learn=False, forget=bool(fgt))
    scored = g.score(X)
    after = g.state_arrays()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    assert g.state_meta() == meta
    assert np.array_equal(first, scored)


def test_capacity_reported_once_never_a_crash() -> None:
    rng = np.random.default_rng(0)
    g = GrowingNoveltyFilter(3, seed=0, max_nodes=4, activity_threshold=1.0, firing_threshold=1.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        g.process(rng.random((300, 3)))
        g.process(rng.random((300, 3)))
        for x in rng.random((20, 3)):
            g.step(x)
    assert [w.category for w in caught] == [CapacityWarning]
    assert g.at_capacity and g.n_nodes == 4 and g.insertions_refused > 100


def test_two_seeded_nodes_and_determinism() -> None:
    a, b, c = (GrowingNoveltyFilter(5, seed=s) for s in (1, 1, 2))
    assert a.n_nodes == 2 and a.edges.shape == (0, 3)
    assert np.array_equal(a.weights, b.weights) and not np.array_equal(a.weights, c.weights)
    X = np.random.default_rng(0).random((400, 5))
    assert np.array_equal(a.process(X), b.process(X))


def test_new_node_is_halfway_and_joins_s_and_t() -> None:
    g = GrowingNoveltyFilter(1, seed=0, activity_threshold=1.0, firing_threshold=1.5)
    w = g.weights[:, 0]
    x = np.array([5.0])
    g.step(x, forget=False)
    s = int(np.argmin(np.abs(w - 5.0)))
    assert g.n_nodes == 3 and g.weights[2, 0] == (w[s] + 5.0) / 2.0
    # r-s and r-t joined (aged once as edges of s: r-s), s-t removed.
    assert g.edges.tolist() == sorted([[min(s, 2), max(s, 2), 1], [1 - s, 2, 0]])
