"""The scikit-learn adapter's sign conventions and online learning."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MinMaxScaler

from habsom import NoveltyFilter
from habsom.adapters.sklearn import HabSOMNovelty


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
