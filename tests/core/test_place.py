"""The place memory: exact to a plain reference, ``process`` == ``step``, its invariants,
bad input refused before anything changes, a bounded memory."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.core.place import (
    PLACE_PARAMS,
    PlaceMemory,
    PlaceParams,
    auto_tolerance,
    unit_count,
)
from habsom.errors import InputError, ParameterError
from habsom.models.registry import make_model
from tests.core.place_reference import RefPlace


def _walk(rng: np.random.Generator, n: int, kind: str, passes: int = 3) -> np.ndarray:
    """Keys of ``passes`` passes along a route (distance) or round a loop (pose), noisy."""
    t = np.tile(np.arange(n // passes) * 0.1, passes)[:n]
    t = np.concatenate([t, np.zeros(n - len(t))])
    if kind == "distance":
        return np.asarray(t + rng.normal(0, 0.01, n))
    ang = t / 3.0
    return np.stack([3 * np.cos(ang), 3 * np.sin(ang), ang + math.pi / 2], axis=1)


def _winners(rng: np.random.Generator, keys: np.ndarray, n_units: int) -> np.ndarray:
    """Winners that mostly depend on the place, sometimes not."""
    base = np.floor(np.abs(keys if keys.ndim == 1 else keys[:, 0]) * 3).astype(np.int64)
    noise = rng.integers(0, n_units, len(base))
    return np.where(rng.random(len(base)) < 0.8, base % n_units, noise)


def _compare(
    mem: PlaceMemory, ref: RefPlace, w: np.ndarray, keys: np.ndarray, learn: bool, forget: bool
) -> None:
    tr = mem.process(w, keys, learn=learn, forget=forget)
    k2 = keys.reshape(len(w), -1)
    want = np.array(
        [ref.step(int(a), list(map(float, b)), learn, forget) for a, b in zip(w, k2, strict=True)]
    )
    np.testing.assert_array_equal(tr.novelty, want[:, 0])
    np.testing.assert_array_equal(tr.familiar, want[:, 1])
    np.testing.assert_array_equal(tr.smoothed, want[:, 2])


@pytest.mark.parametrize("kind", ["distance", "pose"])
@pytest.mark.parametrize("tolerance", ["auto", 0.15])
def test_matches_the_reference_bit_for_bit(kind: str, tolerance: Any) -> None:
    rng = np.random.default_rng(3)
    params = {"kind": kind, "tolerance": tolerance, "budget": 7 * 12, "calibration": 8}
    mem, ref = PlaceMemory(7, **params), RefPlace(7, **params)
    keys = _walk(rng, 240, kind)
    w = _winners(rng, keys, 7)
    for a, b, learn, forget in (
        (0, 5, True, False),
        (5, 150, True, False),
        (150, 200, False, False),
        (200, 240, True, True),
    ):
        _compare(mem, ref, w[a:b], keys[a:b], learn, forget)
    assert mem.evicted > 0  # 12 places do not hold the route: the LRU was exercised
    assert mem.n_places == len(ref.rows) == mem.max_places
    for place, row in ref.rows.items():
        np.testing.assert_array_equal(mem._y[mem._slots[place]], row)
    assert list(mem._slots) == list(ref.rows)  # the same order: least recently learned first


def test_process_equals_a_loop_of_step() -> None:
    rng = np.random.default_rng(5)
    keys = _walk(rng, 180, "distance")
    w = _winners(rng, keys, 9)
    flags = [(True, False)] * 100 + [(False, False)] * 30 + [(True, True)] * 50
    a, b = PlaceMemory(9, budget=9 * 30), PlaceMemory(9, budget=9 * 30)
    out = []
    for (learn, forget), grp in _groups(flags):
        tr = a.process(w[grp], keys[grp], learn=learn, forget=forget)
        out.append(np.stack([tr.novelty, tr.familiar, tr.smoothed], axis=1))
    steps = np.array(
        [b.step(int(w[i]), keys[i], learn=lrn, forget=f) for i, (lrn, f) in enumerate(flags)]
    )
    batch_out = np.concatenate(out)
    np.testing.assert_array_equal(batch_out[:, :2], steps)
    for k, v in a.state_arrays().items():
        np.testing.assert_array_equal(v, b.state_arrays()[k], err_msg=k)
    assert a.state_meta() == b.state_meta()


def _groups(flags: list[tuple[bool, bool]]) -> list[tuple[tuple[bool, bool], slice]]:
    out, start = [], 0
    for i in range(1, len(flags) + 1):
        if i == len(flags) or flags[i] != flags[start]:
            out.append((flags[start], slice(start, i)))
            start = i
    return out


def test_smoothed_equals_across_batches_and_steps() -> None:
    rng = np.random.default_rng(8)
    keys = _walk(rng, 90, "distance")
    w = _winners(rng, keys, 5)
    a, b = PlaceMemory(5), PlaceMemory(5)
    sa = a.process(w, keys).smoothed
    sb = np.concatenate(
        [b.process(w[i : i + 7], keys[i : i + 7]).smoothed for i in range(0, 90, 7)]
    )
    np.testing.assert_array_equal(sa, sb)


def test_a_unit_new_here_is_novel_and_a_missing_one_noticed() -> None:
    mem = PlaceMemory(4, tolerance=0.5, smooth=1)
    keys = np.tile(np.arange(0.0, 5.0, 0.1), 3)
    w = np.where(keys < 2.5, 1, 2)
    mem.process(w, keys, forget=False)
    tr = mem.read([1, 3, 2, 1], [1.0, 1.0, 4.0, 9.0])
    assert tr.novelty[0] < 0.01  # the unit that always won here
    assert tr.novelty[1] == 1.0  # a unit that never won here
    assert tr.missing[1] > 0.99  # ... where another is well known: it is missing
    assert tr.novelty[3] == 1.0 and tr.missing[3] == 0.0  # a place never visited
    assert tr.familiar[3] == 1.0


def test_drift_of_a_fraction_of_a_place_is_still_here() -> None:
    mem = PlaceMemory(3, tolerance=0.4, smooth=1)
    keys = np.tile(np.arange(0.0, 8.0, 0.1), 3)
    mem.process(np.zeros(len(keys), dtype=np.int64), keys, forget=False)
    assert mem.read([0] * 5, [0.39, 0.41, 3.0, 3.0 * 1.05, 7.9]).novelty.max() < 0.05


def test_auto_tolerance_from_the_spacing() -> None:
    keys = np.arange(0.0, 10.0, 0.1)
    mem = PlaceMemory(3, calibration=10)
    tr = mem.process(np.zeros(9, dtype=np.int64), keys[:9])
    assert mem.tolerance is None and mem.pending == 9 and (tr.novelty == 1).all()
    mem.process([0], keys[9:10])
    assert mem.tolerance == pytest.approx(0.4) and mem.pending == 0 and mem.n_places == 3
    assert auto_tolerance(np.zeros((5, 1))) == 0.4  # nothing moved: the fallback
    pose = np.stack([np.arange(10) * 0.3, np.zeros(10), np.zeros(10)], axis=1)
    assert auto_tolerance(pose) == pytest.approx(1.2)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 5), st.floats(-3, 3), st.booleans(), st.booleans()),
        min_size=1,
        max_size=60,
    ),
    st.sampled_from([0.2, 0.7, "auto"]),
    st.integers(6, 60),
)
def test_invariants(scans: list[tuple[int, float, bool, bool]], tol: Any, budget: int) -> None:
    mem = PlaceMemory(6, tolerance=tol, budget=budget, calibration=4)
    p = mem.params
    for w, key, learn, forget in scans:
        nov, fam = mem.step(w, key, learn=learn, forget=forget)
        assert 0.0 <= fam <= nov <= 1.0
        y = mem._y[: mem.n_places]
        assert ((y >= p.floor) & (y <= p.y0)).all()
        assert mem.n_places <= mem.max_places
    far = 1e6
    assert mem.read([0, 5], [far, -far]).novelty.tolist() == [1.0, 1.0]  # never visited


@pytest.mark.parametrize(
    ("winners", "places", "match"),
    [
        ([0, 1], [0.0, math.nan], "NaN"),
        ([0, 1], [0.0], "shape"),
        ([0, 1], [[0.0, 1.0], [0.0, 1.0]], "shape"),
        ([0, 7], [0.0, 1.0], "unit id"),
        ([0, -1], [0.0, 1.0], "unit id"),
        ([0.5, 1], [0.0, 1.0], "unit ids"),
        ([0, 1], [0.0, 1e12], "beyond"),
        ([0, 1], ["a", "b"], "numeric"),
    ],
)
def test_bad_input_refused_before_anything_changes(winners: Any, places: Any, match: str) -> None:
    mem = PlaceMemory(4, tolerance=0.3)
    mem.process([1, 2, 3], [0.0, 0.1, 0.2])
    before = {k: v.copy() for k, v in mem.state_arrays().items()}, mem.state_meta()
    with pytest.raises(InputError, match=match):
        mem.process(winners, places)
    for k, v in mem.state_arrays().items():
        np.testing.assert_array_equal(v, before[0][k])
    assert mem.state_meta() == before[1]


@pytest.mark.parametrize(
    "params",
    [
        {"tolerance": -0.1},
        {"tolerance": 0.0},
        {"tolerance": "big"},
        {"kind": "gps"},
        {"budget": 3},
        {"budget": 0},
        {"tau_winner": 0.5},
        {"smooth": 0},
        {"calibration": 1},
    ],
)
def test_bad_parameters_refused(params: dict[str, Any]) -> None:
    with pytest.raises(ParameterError):
        PlaceMemory(4, **params)


@pytest.mark.slow
def test_memory_stays_within_its_budget_on_a_10_km_log() -> None:
    _within_budget(100_000)


def test_memory_stays_within_its_budget_on_a_1_km_log() -> None:
    _within_budget(10_000)


def _within_budget(n: int) -> None:
    # n scans of route, one every 0.1 m, 100 units, a budget of n / 50 places
    keys = np.arange(n) * 0.1
    w = (np.arange(n) // 7 % 100).astype(np.int64)
    places = n // 50
    mem = PlaceMemory(100, tolerance=0.25, budget=100 * places)
    size = mem.nbytes
    assert size <= places * (100 * 8 + 16)
    for a in range(0, n, n // 5):
        mem.process(w[a : a + n // 5], keys[a : a + n // 5], forget=True)
        assert mem.n_places <= mem.max_places == places
        assert mem.nbytes == size
    assert mem.evicted == n * 0.1 / 0.25 - places
    assert mem.read([w[-1]], [keys[-1]]).novelty[0] < 0.5  # the recent places are held
    assert mem.read([w[0]], [keys[0]]).novelty[0] == 1.0  # the first ones were evicted
    loop = PlaceMemory(100, kind="pose", budget=100 * 5000)  # laps of a 100 m loop
    ang = np.arange(n) * 0.1 / (100 / (2 * math.pi))
    pose = np.stack([16 * np.cos(ang), 16 * np.sin(ang), ang + math.pi / 2], axis=1)
    loop.process(w, pose)
    assert loop.n_places < loop.max_places and loop.evicted == 0


def test_units_from_the_model() -> None:
    assert unit_count(make_model("som", 4, seed=0, rows=3, cols=5)) == 15
    assert unit_count(make_model("gwr", 4, seed=0, max_nodes=40)) == 40
    with pytest.raises(ParameterError, match="n_units"):
        unit_count(object())


def test_parameters_table_matches_the_dataclass() -> None:
    assert [p.name for p in PLACE_PARAMS] == list(PlaceParams().to_dict())
