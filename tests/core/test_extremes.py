"""Extreme values, odd array types, degenerate sizes and threads: refused clearly or correct."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from habsom import InputError, NoveltyFilter
from habsom.core.habituation import HabituationParams, curve, recovery_presentations
from habsom.core.inputs import INPUT_LIMIT
from tests.unchanged import assert_unchanged, snapshot


@pytest.mark.parametrize("name", ["tau_winner", "tau_neighbour", "tau_recover"])
def test_a_zero_time_constant_is_refused_with_a_message(name: str) -> None:
    zero: dict[str, Any] = {name: 0.0}
    int_zero: dict[str, Any] = {name: 0}
    for make in (
        lambda: NoveltyFilter(4, **zero),
        lambda: NoveltyFilter(4, **int_zero),
        lambda: HabituationParams(**zero),
    ):
        with pytest.raises(ValueError, match=rf"{name}=0(\.0)? must be a positive time constant"):
            make()
    with pytest.raises(ValueError, match=r"tau=0\.0 must be a positive"):
        curve([1.0], tau=0.0)
    with pytest.raises(ValueError, match="tau=0 must be a positive"):
        recovery_presentations(tau=0)


@pytest.fixture
def filt() -> NoveltyFilter:
    f = NoveltyFilter(16, seed=1)
    f.process(np.random.default_rng(0).random((50, 16)))
    return f


@pytest.mark.parametrize("value", [1e155, 1e200, 1.7e308, -1e308])
def test_values_that_would_overflow_are_refused_everywhere(
    filt: NoveltyFilter, value: float
) -> None:
    """Once accepted, 1e155 gave winner -1 without learning and 1e308 inf/NaN weights."""
    x = np.full(16, 0.5)
    x[3] = value
    X = np.vstack([np.full((4, 16), 0.5), x])
    snap = snapshot(filt)
    for call in (
        lambda: filt.step(x),
        lambda: filt.step(x, learn=False),
        lambda: filt.process(X),
        lambda: filt.process(X, learn=False),
        lambda: filt.winners(X),
        lambda: filt.score(X),
        lambda: filt.trace(X, learn=False),
    ):
        with pytest.raises(InputError, match=r"beyond \+-1e\+150 .*would overflow"):
            call()
    assert_unchanged(filt, snap)
    with pytest.raises(InputError, match="beyond"):
        NoveltyFilter.from_weights(np.full((2, 2, 3), value))


def test_the_largest_accepted_values_stay_finite_and_agree(filt: NoveltyFilter) -> None:
    rng = np.random.default_rng(3)
    X = INPUT_LIMIT * rng.choice([-1.0, 1.0], (300, 16)) * rng.random((300, 16))
    g = filt.copy()
    ro = filt.process(X, learn=False, return_winners=True)[1]
    for t, x in enumerate(X):
        g.step(x, learn=False)
        assert g.last_winner == ro[t] >= 0
    for novelty in ("efficacy", "combined", "mismatch"):
        h = filt.with_params(novelty=novelty, stimulus="distance", tau_winner=5.0)
        a, b = h.copy(), h.copy()
        n = a.process(X)
        assert np.array_equal(n, [b.step(x) for x in X])
        assert np.isfinite(n).all() and np.isfinite(a.weights).all()
        assert np.isfinite(a.efficacy).all() and np.array_equal(a.efficacy, b.efficacy)


@pytest.mark.parametrize(
    ("x", "match"),
    [
        (np.full(16, 0.5 + 1j), "complex"),
        (np.arange(16).astype("datetime64[s]"), "dates or durations"),
        (np.arange(16).astype("timedelta64[s]"), "dates or durations"),
        (np.ma.masked_array(np.full(16, 0.5), mask=[True] + [False] * 15), "masked"),
        ([str(v) for v in np.full(16, 0.5)], "numeric"),
        ([10**400] + [0] * 15, "numeric"),
    ],
    ids=["complex", "datetime", "timedelta", "masked", "strings", "huge-int"],
)
def test_odd_array_types_are_refused(filt: NoveltyFilter, x: Any, match: str) -> None:
    snap = snapshot(filt)
    with pytest.raises(InputError, match=match):
        filt.step(x)
    with pytest.raises(InputError, match=match):
        filt.process(np.asarray(x)[None, :] if not isinstance(x, np.ma.MaskedArray) else x[None, :])
    assert_unchanged(filt, snap)


def test_a_masked_array_without_masked_values_is_plain_data(filt: NoveltyFilter) -> None:
    X = np.random.default_rng(0).random((5, 16))
    assert np.array_equal(filt.score(np.ma.masked_array(X)), filt.score(X))


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: NoveltyFilter(0), "dim=0 must be a positive integer"),
        (lambda: NoveltyFilter(3, 0, 4), "rows=0"),
        (lambda: NoveltyFilter.from_weights(np.zeros((0, 3, 4))), "at least one unit"),
        (lambda: NoveltyFilter.from_weights(np.zeros((2, 3, 0))), "at least one unit"),
        (lambda: NoveltyFilter(3, radius=2**64), "radius=18446744073709551616 must lie in"),
        (lambda: NoveltyFilter(3, radius=int(np.uint64(2**63))), "radius"),
    ],
)
def test_degenerate_sizes_are_refused(make: Any, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make()


def test_any_radius_beyond_the_map_is_the_whole_map() -> None:
    X = np.random.default_rng(0).random((100, 3))
    want = NoveltyFilter(3, 4, 5, seed=0, radius=5).process(X)
    assert np.array_equal(NoveltyFilter(3, 4, 5, seed=0, radius=2**63 - 1).process(X), want)


def test_two_threads_on_one_filter_are_serialised() -> None:
    """Each call holds the filter's lock: the result is one order or the other, never a mix."""
    rng = np.random.default_rng(0)
    A, B = rng.random((60_000, 16)), rng.random((60_000, 16))
    f = NoveltyFilter(16, seed=0)
    orders = []
    for first, second in ((A, B), (B, A)):
        g = f.copy()
        g.process(first)
        g.process(second)
        orders.append((g.weights, g.efficacy))
    start = threading.Barrier(2)

    def run(X: np.ndarray) -> None:
        start.wait()
        f.process(X)

    threads = [threading.Thread(target=run, args=(X,)) for X in (A, B)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert f.n_learned == 120_000
    assert any(np.array_equal(f.weights, w) and np.array_equal(f.efficacy, y) for w, y in orders)
