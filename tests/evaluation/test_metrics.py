"""The benchmark's metrics against scikit-learn's, and the alarm arithmetic by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.metrics import average_precision_score, roc_auc_score
from sklearn.metrics import roc_curve as sk_roc_curve

from habsom.evaluation.errors import EvaluationError
from habsom.evaluation.metrics import (
    alarm_stats,
    auprc,
    auroc,
    budget_threshold,
    roc_curve,
    threshold,
)

KNOWN = [
    ([0, 0, 1, 1], [0.1, 0.4, 0.35, 0.8]),  # scikit-learn's own doc example
    ([1, 0, 1, 0, 1], [0.9, 0.9, 0.5, 0.5, 0.1]),  # ties across classes
    ([0, 1], [1.0, 0.0]),  # perfectly wrong
    ([0, 0, 0, 1], [0.2, 0.2, 0.2, 0.2]),  # all tied
]


@pytest.mark.parametrize(("y", "s"), KNOWN)
def test_known_cases_match_sklearn(y: list[int], s: list[float]) -> None:
    assert auroc(y, s) == pytest.approx(roc_auc_score(y, s), abs=1e-12)
    assert auprc(y, s) == pytest.approx(average_precision_score(y, s), abs=1e-12)
    fpr, tpr = roc_curve(y, s)
    f2, t2, _ = sk_roc_curve(y, s, drop_intermediate=False)
    np.testing.assert_allclose(fpr, f2)
    np.testing.assert_allclose(tpr, t2)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.booleans(), st.integers(0, 6)),  # few distinct scores: many ties
        min_size=2,
        max_size=60,
    )
)
def test_random_cases_match_sklearn(pairs: list[tuple[bool, int]]) -> None:
    y = np.array([p[0] for p in pairs])
    s = np.array([p[1] for p in pairs], dtype=float) / 6
    if y.all() or not y.any():
        assert math.isnan(auroc(y, s))
        return
    assert auroc(y, s) == pytest.approx(roc_auc_score(y, s), abs=1e-12)
    assert auprc(y, s) == pytest.approx(average_precision_score(y, s), abs=1e-12)


def test_auroc_is_invariant_to_monotone_maps() -> None:
    rng = np.random.default_rng(0)
    y = rng.random(200) < 0.3
    s = rng.normal(size=200) + y
    assert auroc(y, s) == pytest.approx(auroc(y, np.exp(3 * s)))
    assert auroc(y, -s) == pytest.approx(1 - auroc(y, s))


def test_non_finite_scores_are_refused() -> None:
    with pytest.raises(ValueError, match="finite"):
        auroc([0, 1], [0.0, float("nan")])
    with pytest.raises(ValueError, match="same length"):
        auprc([0, 1, 1], [0.0, 1.0])


def test_alarm_stats_by_hand() -> None:
    labels = np.array([0, 0, 1, 1, 1, 0, 0, 1, 1, 0], dtype=bool)
    scores = np.array([0.0, 0.9, 0.1, 0.2, 0.8, 0.0, 0.0, 0.1, 0.1, 0.7])
    st_ = alarm_stats(labels, scores, 0.5, [(2, 5), (7, 9)], step_m=np.full(10, 0.1))
    assert st_.delays == (2, None)  # first event: alarm on its third scan; second: missed
    assert st_.detected == 0.5
    assert st_.median_delay == 2.0
    assert st_.false_alarms == 2  # scans 1 and 9
    assert st_.false_alarm_rate == pytest.approx(2 / 5)
    assert st_.false_alarms_per_10m == pytest.approx(10 * 2 / 0.5)
    assert alarm_stats(labels, scores, 0.5, []).false_alarms_per_10m is None


def test_threshold_is_a_quantile_of_finite_scores() -> None:
    cal = np.concatenate([np.arange(100.0), [np.nan]])
    assert threshold(cal, 0.99) == pytest.approx(np.quantile(np.arange(100.0), 0.99))
    with pytest.raises(ValueError, match="calibration"):
        threshold([np.nan])


@settings(max_examples=60, deadline=None)
@given(
    scores=st.lists(st.floats(-5, 5, allow_nan=False), min_size=1, max_size=300),
    step=st.sampled_from([0.1, 0.5, 1.0]),
    per=st.sampled_from([10.0, 100.0]),
)
def test_budget_threshold_is_the_lowest_within_the_budget(
    scores: list[float], step: float, per: float
) -> None:
    c = np.array(scores)
    steps = np.full(len(c), step)
    thr = budget_threshold(c, steps, per)
    allowed = int(np.floor(round(len(c) * step / per, 9)))
    assert (c > thr).sum() <= allowed  # within the budget
    lower = c[c < thr]
    if lower.size:  # the next score down would let one alarm too many through
        assert (c > lower.max()).sum() > allowed


def test_budget_threshold_ignores_unscored_scans_and_refuses_nonsense() -> None:
    # 30 scans of 1 m, the first ten unscored (NaN): 20 m scored allow two alarms.
    c = np.concatenate([np.full(10, np.nan), np.arange(20.0)])
    assert budget_threshold(c, np.ones(30), 10.0) == 17.0
    with pytest.raises(EvaluationError, match="no finite"):
        budget_threshold([np.nan], [1.0], 10.0)
    with pytest.raises(EvaluationError, match="do not match"):
        budget_threshold([1.0, 2.0], [1.0], 10.0)
    with pytest.raises(EvaluationError, match="per="):
        budget_threshold([1.0], [1.0], 0.0)
