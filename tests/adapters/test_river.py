"""River's own checks on :class:`HabSOMAnomaly`, plus its conventions stated as tests."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from river import checks

from habsom import NoveltyFilter
from habsom.adapters.river import HabSOMAnomaly
from habsom.errors import InputError

Sample = tuple[dict[str, float], int]


def stream(n: int = 600, seed: int = 0) -> list[Sample]:
    """A seeded stream: three recurring places (label 0) and rare random scans (label 1).

    River's own anomaly data set (CreditCard) is a download, which this machine cannot make;
    this stream stands in for it in the data-driven checks.
    """
    rng = np.random.default_rng(seed)
    places = rng.random((3, 8))
    out: list[Sample] = []
    for _ in range(n):
        if rng.random() < 0.05:
            v, y = rng.random(8), 1
        else:
            v, y = places[rng.integers(3)] + rng.normal(0, 0.02, 8), 0
        out.append(({f"s{j}": float(v[j]) for j in range(8)}, y))
    return out


def _checks() -> Iterator[Any]:
    for params in HabSOMAnomaly._unit_test_params():
        model = HabSOMAnomaly(**params)
        for check in checks.yield_checks(model):
            yield pytest.param(model, check, id=f"{check.__name__}-{params}")


#: River's checks that drop features from some dicts, expecting a model to carry on: the
#: adapter refuses a dict that lacks a learned feature instead (a sensor that did not report
#: is not a reading of 0), and these checks hold that it does.
DROPS_FEATURES = {
    "check_emerging_features",
    "check_disappearing_features",
    "check_radically_disappearing_features",
}


@pytest.mark.parametrize(("model", "check"), list(_checks()))
def test_river_checks(model: HabSOMAnomaly, check: Callable[..., None]) -> None:
    if isinstance(check, functools.partial) and "dataset" in check.keywords:
        # Same River check, on the local stand-in stream (10x longer for the memory check).
        name = check.func.__name__
        n = 6000 if name == "check_bounded_memory_growth" else 600
        if name in DROPS_FEATURES:
            with pytest.raises(InputError, match=r"features? 's\d'.* missing"):
                check.func(model.clone(), dataset=stream(n))
        else:
            check.func(model.clone(), dataset=stream(n))
    else:
        check(model.clone())


def test_the_feature_dropping_checks_are_river_s() -> None:
    names = {getattr(c, "func", c).__name__ for c in checks.yield_checks(HabSOMAnomaly())}
    assert names >= DROPS_FEATURES  # no stale name


def test_score_one_is_pure_and_higher_is_more_novel() -> None:
    det = HabSOMAnomaly(rows=4, cols=4, seed=0)
    data = stream(300)
    for x, _ in data[:200]:
        det.learn_one(x)
    f = det._filter
    assert isinstance(f, NoveltyFilter)
    before = (f.weights, f.efficacy, f.n_learned)
    scores = [det.score_one(x) for x, _ in data[200:]]
    after = (f.weights, f.efficacy, f.n_learned)
    np.testing.assert_array_equal(before[0], after[0])
    np.testing.assert_array_equal(before[1], after[1])
    assert before[2] == after[2]
    labels = np.array([y for _, y in data[200:]])
    s = np.array(scores)
    assert s[labels == 1].mean() > s[labels == 0].mean()


def test_no_evidence_during_the_grace_period() -> None:
    det = HabSOMAnomaly(y0=0.8, grace_period=3, seed=0)
    assert det.score_one({"a": 0.3}) == 0.0  # nothing learned: no notion of normal yet
    for _ in range(2):
        det.learn_one({"a": 0.3})
    assert det.score_one({"a": 0.9}) == 0.0
    det.learn_one({"a": 0.3})
    assert det.score_one({"a": 0.9}) == pytest.approx(0.8)  # an unvisited unit: y0


def test_grace_period_validated() -> None:
    with pytest.raises(ValueError, match="grace_period=-1 must be a non-negative integer"):
        HabSOMAnomaly(grace_period=-1).learn_one({"a": 0.3})


def scaled_places(n: int, seed: int = 0) -> list[dict[str, float]]:
    rng = np.random.default_rng(seed)
    places = rng.random((3, 8))
    out = []
    for _ in range(n):
        v = places[rng.integers(3)] + rng.normal(0, 0.02, 8)
        out.append({f"s{j}": float(v[j]) for j in range(8)})
    return out


@pytest.mark.parametrize("novelty", ["efficacy", "mismatch", "combined"])
def test_learns_inside_a_protecting_quantile_filter(novelty: str) -> None:
    """River's QuantileFilter (protect_anomaly_detector=True) lets the model learn."""
    from river import anomaly, compose, preprocessing

    class FullyNovelFirst(HabSOMAnomaly):
        """The former rule: "fully novel" (y0) before any learning, no grace."""

        def score_one(self, x: dict[Any, Any]) -> float:
            if self._filter is None:
                return float(self.y0)
            return float(self._filter.score(self._vector(x)[None, :])[0])

    def learned(grace: int | None) -> int:
        det = (
            FullyNovelFirst(seed=0, novelty=novelty)  # type: ignore[arg-type]
            if grace is None
            else HabSOMAnomaly(seed=0, novelty=novelty, grace_period=grace)  # type: ignore[arg-type]
        )
        qf = anomaly.QuantileFilter(det, q=0.95)
        model = compose.Pipeline(preprocessing.MinMaxScaler(), qf)
        for x in scaled_places(600):
            model.score_one(x)
            model.learn_one(x)
        assert det._filter is not None
        return det._filter.n_learned

    assert learned(100) >= 0.8 * 600
    if novelty != "mismatch":
        # Scoring "fully novel" before learning anything locks the filter out for good.
        assert learned(None) < 10


def test_key_order_and_missing_features() -> None:
    a, b = HabSOMAnomaly(seed=3), HabSOMAnomaly(seed=3)
    x = {"p": 0.2, "q": 0.9, "r": 0.4}
    for _ in range(4):
        a.learn_one(x)
        b.learn_one(dict(reversed(list(x.items()))))
    assert a.score_one(x) == b.score_one(x)
    assert a.score_one(x) == a.score_one({**x, "later": 5.0})  # a feature added later: ignored


@pytest.mark.parametrize("grace", [0, 100])
def test_a_missing_feature_is_an_error_naming_it(grace: int) -> None:
    det = HabSOMAnomaly(seed=3, grace_period=grace)
    x = {"p": 0.2, "q": 0.9, "r": 0.4}
    det.learn_one(x)
    f = det._filter
    assert isinstance(f, NoveltyFilter)
    before = (f.weights.copy(), f.n_learned)
    with pytest.raises(InputError, match=r"feature 'r' missing: .* 3 features \('p', 'q', 'r'\)"):
        det.score_one({"p": 0.2, "q": 0.9})  # not scored as r = 0, in the grace period too
    with pytest.raises(InputError, match=r"features 'p', 'r' missing"):
        det.learn_one({"q": 0.9})
    np.testing.assert_array_equal(f.weights, before[0])  # the refused scan changed nothing
    assert f.n_learned == before[1]


def test_every_filter_parameter_reaches_the_filter() -> None:
    from dataclasses import fields

    from habsom import FilterParams

    det = HabSOMAnomaly(rows=2, cols=3, eta_neighbour=0.1, stimulus="distance", seed=0)
    det.learn_one({"a": 0.2, "b": 0.7})
    assert isinstance(det._filter, NoveltyFilter)
    p = det._filter.params
    assert (p.eta_neighbour, p.stimulus) == (0.1, "distance")
    assert {f.name for f in fields(FilterParams)} <= set(det._get_params())
