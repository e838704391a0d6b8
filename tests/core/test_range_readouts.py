"""The range-aware readouts' invariants (:mod:`habsom.core.readout`), on both models."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from habsom import NoveltyFilter
from habsom.core.readout import range_novelty, range_sides
from habsom.models.gwr import GrowingNoveltyFilter
from tests.models.naive_range import RANGE_READOUTS, NaiveRange

#: A GWR that fills its slots says so; these tests do not care.
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

_UNIT = st.floats(0.0, 1.0)
_SCALE = st.floats(1e-3, 10.0)


def _row(dim: int, elements: Any = _UNIT) -> st.SearchStrategy[np.ndarray]:
    return arrays(np.float64, dim, elements=elements)


@st.composite
def _pair(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dim = draw(st.integers(1, 12))
    return draw(_row(dim)), draw(_row(dim)), draw(_row(dim, _SCALE))


def _sides(x: np.ndarray, w: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    near, far = range_sides(x.reshape(1, -1), 0, w.reshape(-1, 1), 0, s, x.size)
    return float(near), float(far)


@settings(max_examples=80, deadline=None)
@given(_pair())
def test_nearer_is_zero_where_no_reading_came_nearer(p: tuple[np.ndarray, ...]) -> None:
    x, w, s = p
    near, _ = _sides(np.minimum(x, w), w, s)
    _, far = _sides(np.maximum(x, w), w, s)
    assert near == 0.0 and far == 0.0


@settings(max_examples=80, deadline=None)
@given(_pair())
def test_nearer_of_a_scan_is_farther_with_the_roles_swapped(p: tuple[np.ndarray, ...]) -> None:
    x, w, s = p
    near, far = _sides(x, w, s)
    near_swapped, far_swapped = _sides(w, x, s)
    assert (near, far) == (far_swapped, near_swapped)  # bit for bit


@settings(max_examples=80, deadline=None)
@given(_pair(), st.floats(0.0, 1.0))
def test_novelties_lie_in_the_unit_interval_and_range_is_the_larger_side(
    p: tuple[np.ndarray, ...], y: float
) -> None:
    x, w, s = p
    near, far = _sides(x, w, s)
    n = x.size
    got = {code: range_novelty(code, near, far, n, y, 1.0, 1.0 - 1 / 1.05) for code in (3, 4, 5, 6)}
    assert all(0.0 <= v <= 1.0 for v in got.values())
    assert got[5] == max(got[3], got[4])
    assert got[6] >= got[5] - 1e-15  # 1 - (1 - m)(1 - e) rounds


@settings(max_examples=40, deadline=None)
@given(_pair())
def test_the_compiled_readout_equals_the_plain_reference(p: tuple[np.ndarray, ...]) -> None:
    x, w, s = p
    near, far = _sides(x, w, s)
    for code, name in zip((3, 4, 5, 6), RANGE_READOUTS, strict=True):
        ref = NaiveRange(x.size, name, 1.0, 0.5, 4, 4, 1.0, 1.05)
        ref.s = s.tolist()
        assert range_novelty(code, near, far, x.size, 0.3, 1.0, 1.0 - 1 / 1.05) == ref.read(
            x.tolist(), w.tolist(), 0.3
        )


def _models(novelty: str, dim: int, seed: int) -> list[Any]:
    kw: dict[str, Any] = {"novelty": novelty, "scale_window": 32, "scale_refresh": 8}
    return [
        NoveltyFilter(dim, 3, 3, seed=seed, **kw),
        GrowingNoveltyFilter(dim, seed=seed, max_nodes=20, **kw),
    ]


@settings(max_examples=25, deadline=None)
@given(
    st.integers(1, 6),
    st.integers(0, 2**16),
    st.integers(2, 80),
    st.sampled_from(RANGE_READOUTS),
)
def test_a_learned_scale_is_positive_once_anything_was_learned(
    dim: int, seed: int, n: int, novelty: str
) -> None:
    X = np.random.default_rng(seed + 1).random((n, dim))  # not the weights' random stream
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for m in _models(novelty, dim, seed):
            assert (m.residual_scale == 0).all()  # nothing learned yet
            m.process(X)
            s = m.residual_scale
            assert (s > 0).all() and np.isfinite(s).all()
            # a scan equal to its winner leaves a zero residual; the floor at the mean keeps
            # every scale positive once any input's is
            m.process(np.repeat(X[-1:], 3 * n, axis=0))
            s = m.residual_scale
            assert (s > 0).all() or (s == 0).all()


@pytest.mark.parametrize("model", [0, 1])
def test_range_is_the_larger_of_nearer_and_farther_on_a_model(model: int) -> None:
    X = np.random.default_rng(4).random((200, 5))
    m = _models("range", 5, 1)[model]
    m.process(X[:150])
    scores = {nov: m.with_params(novelty=nov).score(X[150:]) for nov in RANGE_READOUTS}
    assert scores["range"].tolist() == np.maximum(scores["nearer"], scores["farther"]).tolist()
    assert (scores["range-combined"] >= scores["range"] - 1e-15).all()


@pytest.mark.parametrize("model", [0, 1])
def test_an_obstacle_reads_nearer_and_a_removed_one_farther(model: int) -> None:
    rng = np.random.default_rng(2)
    X = np.clip(0.3 + 0.02 * rng.standard_normal((400, 8)), 0, 1)
    m = _models("nearer", 8, 3)[model]
    m.process(X)
    far = m.with_params(novelty="farther")
    plain, obstacle, gone = X[-1].copy(), X[-1].copy(), X[-1].copy()
    obstacle[2:4] = 0.9  # two sonars echo from something near
    gone[2:4] = 0.0  # two sonars see nothing any more
    near_scores = m.score(np.stack([plain, obstacle, gone]))
    far_scores = far.score(np.stack([plain, obstacle, gone]))
    # each side reads its own change, far above the plain scan and above the other change
    assert near_scores[1] > 0.8 > 0.6 > near_scores[0] and near_scores[1] > near_scores[2]
    assert far_scores[2] > 0.8 > 0.6 > far_scores[0] and far_scores[2] > far_scores[1]


def test_a_fixed_scale_is_every_inputs_scale() -> None:
    m = NoveltyFilter(3, 2, 2, seed=0, novelty="nearer", scale=0.25)
    s = m.residual_scale
    assert s is not None and s.tolist() == [0.25] * 3
    assert "residual_scale" not in m.state_arrays()
    assert NoveltyFilter(3, seed=0).residual_scale is None
