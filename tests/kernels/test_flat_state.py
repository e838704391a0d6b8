"""Both models keep their state in flat arrays that their named arrays view: a step sees and
changes the same numbers whatever the input's strides, and a copy, a pickle round trip or a
refused input keeps the views and the flat arrays one state."""

from __future__ import annotations

import copy
import pickle
import warnings
from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import ArrayLike

from habsom import NoveltyFilter
from habsom.errors import InputError
from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter

Model = NoveltyFilter | GrowingNoveltyFilter


def _som() -> NoveltyFilter:
    return NoveltyFilter(6, 3, 4, seed=1)


def _gwr() -> GrowingNoveltyFilter:
    g = GrowingNoveltyFilter(6, seed=1, max_nodes=20)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        g.process(np.random.default_rng(2).random((300, 6)))
    return g


MODELS: dict[str, Callable[[], Model]] = {"som": _som, "gwr": _gwr}


def _snapshot(m: Model) -> list[np.ndarray]:
    return [m.weights, m.efficacy, np.asarray(m.state_meta()["n_learned"])]


@pytest.mark.parametrize("model", list(MODELS))
def test_any_strides_and_read_only_inputs_step_alike(model: str) -> None:
    """A strided view, a read-only array and a list give the numbers of a contiguous array."""
    X = np.random.default_rng(3).random((40, 6))
    wide = np.zeros((40, 12))
    wide[:, ::2] = X  # wide[t, ::2] is a strided view of row t
    ro = X.copy()
    ro.setflags(write=False)
    ways: dict[str, Callable[[int], ArrayLike]] = {
        "contiguous": lambda t: X[t].copy(),
        "strided": lambda t: wide[t, ::2],
        "read-only": lambda t: ro[t],
        "list": lambda t: X[t].tolist(),
    }
    got = {}
    for name, make in ways.items():
        m = MODELS[model]()
        got[name] = ([m.step(make(t), forget=t % 3 > 0) for t in range(40)], _snapshot(m))
    want_nov, want_state = got["contiguous"]
    for name in ("strided", "read-only", "list"):
        nov, state = got[name]
        assert nov == want_nov, name
        assert all(np.array_equal(a, b) for a, b in zip(state, want_state, strict=True)), name
    assert wide[0, ::2].strides == (16,)  # the strided case really is strided


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("how", ["pickle", "deepcopy", "copy"])
def test_a_copy_is_one_state_again(model: str, how: str) -> None:
    m = MODELS[model]()
    makers: dict[str, Callable[[], Model]] = {
        "pickle": lambda: pickle.loads(pickle.dumps(m)),
        "deepcopy": lambda: copy.deepcopy(m),
        "copy": m.copy,
    }
    c = makers[how]()
    X = np.random.default_rng(4).random((30, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)  # a copy warns again, once
        want = [m.step(x) for x in X]
        assert [c.step(x) for x in X] == want
    for a, b in zip(_snapshot(c), _snapshot(m), strict=True):
        assert np.array_equal(a, b)
    assert c.last_winner == m.last_winner and c.last_distance == m.last_distance
    assert not np.shares_memory(c._fbuf, m._fbuf)


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize(
    "bad", [[np.nan] * 6, [0.0] * 5 + [np.inf], [0.0] * 5 + [1e200], [0.5] * 5, [[0.5] * 6]]
)
def test_a_refused_step_changes_nothing(model: str, bad: list[float] | list[list[float]]) -> None:
    m = MODELS[model]()
    m.step(np.full(6, 0.25))
    before = _snapshot(m), m.last_winner, m.last_distance, m._fbuf.copy(), m._ibuf.copy()
    for x in (bad, np.array(bad), np.array(bad)[..., ::-1]):
        with pytest.raises(InputError, match="scan"):
            m.step(x)
    after = _snapshot(m), m.last_winner, m.last_distance, m._fbuf, m._ibuf
    assert all(np.array_equal(a, b) for a, b in zip(before[0], after[0], strict=True))
    assert before[1:3] == after[1:3]
    # Everything but the room for one input (the flat array's last six floats, scratch).
    assert np.array_equal(before[3][:-6], after[3][:-6], equal_nan=True)
    assert np.array_equal(before[4], after[4])
