"""The scikit-learn adapter's sign conventions and online learning."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MinMaxScaler

from habsom import NoveltyFilter
from habsom.adapters.sklearn import AUTO_CONTAMINATION, HabSOMNovelty
from habsom.core.protocol import NOVELTY_READOUTS


def test_signs_threshold_and_novelty_agree() -> None:
    rng = np.random.default_rng(0)
    X = np.tile(rng.random((4, 6)), (30, 1))
    est = HabSOMNovelty(rows=5, cols=5, random_state=0, threshold=0.4).fit(X)
    Z = np.vstack([X[:4], rng.random((20, 6)) + 2.0])
    n = est.novelty_samples(Z)
    np.testing.assert_array_equal(est.score_samples(Z), -n)
    np.testing.assert_allclose(est.decision_function(Z), 0.4 - n)
    np.testing.assert_array_equal(est.predict(Z), np.where(n < 0.4, 1, -1))
    assert (est.predict(Z[:4]) == 1).all() and (est.predict(Z[4:]) == -1).mean() > 0.5


def test_fit_is_the_filter_and_partial_fit_continues() -> None:
    rng = np.random.default_rng(1)
    X = rng.random((50, 5))
    ref = NoveltyFilter(5, 3, 3, seed=2)
    ref.process(X)
    est = HabSOMNovelty(rows=3, cols=3, random_state=2).partial_fit(X[:20]).partial_fit(X[20:])
    assert isinstance(est.filter_, NoveltyFilter)
    np.testing.assert_array_equal(est.filter_.weights, ref.weights)
    np.testing.assert_array_equal(est.novelty_samples(X), ref.process(X, learn=False))


def test_in_a_pipeline() -> None:
    rng = np.random.default_rng(2)
    X = rng.normal(5, 2, (80, 4))
    pipe = make_pipeline(MinMaxScaler(), HabSOMNovelty(rows=4, cols=4, random_state=0))
    assert set(pipe.fit(X).predict(X)) <= {-1, 1}


def test_every_filter_parameter_reaches_the_filter() -> None:
    """Each of NoveltyFilter's hyper-parameters is an estimator parameter that takes effect."""
    from dataclasses import fields

    from habsom import FilterParams

    est = HabSOMNovelty(
        rows=3, cols=4, eta_neighbour=0.05, stimulus="distance", tau_winner=7.0, random_state=0
    )
    est.fit(np.random.default_rng(0).random((20, 5)))
    assert isinstance(est.filter_, NoveltyFilter)
    p = est.filter_.params
    assert (est.filter_.rows, est.filter_.cols) == (3, 4)
    assert (p.eta_neighbour, p.stimulus, p.tau_winner) == (0.05, "distance", 7.0)
    assert {f.name for f in fields(FilterParams)} <= set(est.get_params())


def test_contamination_sets_the_threshold_from_the_training_scores() -> None:
    rng = np.random.default_rng(4)
    X = np.vstack([rng.normal(0.5, 0.05, (400, 6)), rng.random((40, 6))])
    for c in (0.05, 0.1, 0.25):
        est = HabSOMNovelty(rows=5, cols=5, random_state=0, novelty="combined", contamination=c)
        est.fit(X)
        n = est.novelty_samples(X)
        assert est.threshold_ == -est.offset_
        assert est.offset_ == np.percentile(-n, 100 * c)
        assert abs((est.predict(X) == -1).mean() - c) < 0.02
    with pytest.raises(ValueError, match="contamination"):
        HabSOMNovelty(contamination=0.7).fit(X)


def _familiar(n: int, rng: np.random.Generator) -> np.ndarray:
    """Rows of six recurring places, a little noise on each: all of them familiar."""
    places = np.random.default_rng(0).random((6, 8))
    return places[rng.integers(6, size=n)] + rng.normal(0, 0.03, (n, 8))


@pytest.mark.parametrize("model", ["som", "gwr"])
@pytest.mark.parametrize("novelty", NOVELTY_READOUTS)
def test_the_default_threshold_flags_about_the_contamination_of_familiar_rows(
    model: str, novelty: str
) -> None:
    """By default the threshold is calibrated on the training rows, for every model and
    readout: a fixed novelty (0.5 had been the default) flagged 49%, 84% and 100% of these
    familiar rows under the SOM's three readouts, and 0%, 74% and 94% under the GWR's."""
    rng = np.random.default_rng(1)
    X, Z = _familiar(800, rng), _familiar(800, rng)  # Z: more of the same, not learned
    est = HabSOMNovelty(model=model, novelty=novelty, random_state=0).fit(X)  # type: ignore[arg-type]
    c = AUTO_CONTAMINATION
    assert est.threshold_ == -est.offset_ == -np.percentile(-est.novelty_samples(X), 100 * c)
    for rows in (X, Z):
        flagged = float((est.predict(rows) == -1).mean())
        assert c / 4 <= flagged <= 2 * c, (rows is X, flagged)
    same = HabSOMNovelty(model=model, novelty=novelty, contamination=c, random_state=0).fit(X)  # type: ignore[arg-type]
    assert same.threshold_ == est.threshold_  # "auto" is that share


def test_a_threshold_by_hand_is_absolute_and_excludes_a_contamination() -> None:
    X = _familiar(100, np.random.default_rng(2))
    est = HabSOMNovelty(rows=4, cols=4, random_state=0, threshold=0.3).fit(X)
    assert est.threshold_ == 0.3 and est.offset_ == -0.3
    with pytest.raises(ValueError, match=r"threshold=0.3 and contamination=0.1: give one of them"):
        HabSOMNovelty(threshold=0.3, contamination=0.1).fit(X)
    for bad in (float("nan"), float("inf"), True, "high"):
        with pytest.raises(ValueError, match=r"threshold=.* must be a finite number or None"):
            HabSOMNovelty(threshold=bad).fit(X)  # type: ignore[arg-type]


def test_other_models_through_the_registry() -> None:
    from habsom import GrowingNoveltyFilter

    X = np.random.default_rng(5).random((200, 4))
    est = HabSOMNovelty(model="gwr", novelty="mismatch", random_state=1).fit(X)
    assert isinstance(est.filter_, GrowingNoveltyFilter)
    assert est.filter_.params.novelty == "mismatch"
    want = GrowingNoveltyFilter(4, seed=1, novelty="mismatch")
    want.process(X)
    np.testing.assert_array_equal(est.novelty_samples(X), want.score(X))
    est = HabSOMNovelty(model="gwr", model_params={"max_nodes": 30}, random_state=1).fit(X)
    assert est.filter_.params.max_nodes == 30  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="rows, eta set with model='gwr'"):
        HabSOMNovelty(model="gwr", rows=3, eta=0.1).fit(X)
    with pytest.raises(ValueError, match="model='hopfield' must be one of"):
        HabSOMNovelty(model="hopfield").fit(X)
    with pytest.raises(ValueError, match="the 'som' model takes its parameters directly"):
        HabSOMNovelty(model_params={"eta": 0.1}).fit(X)
