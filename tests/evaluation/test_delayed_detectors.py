"""The benchmark's delayed-learning entries: learn-then-score is the plain detector's, the
stream is :class:`DelayedLearning`'s."""

from __future__ import annotations

import numpy as np
import pytest

from habsom.evaluation.detectors import DETECTORS, delayed_detector, make_detector
from habsom.models.registry import make_model
from habsom.pipeline.delayed import DelayedLearning


@pytest.mark.parametrize("form", ["hold", "defer"])
def test_the_entry_streams_delayed_and_scores_as_the_plain_detector(form: str) -> None:
    X = np.random.default_rng(1).random((120, 6))
    name = f"gwr-range-{form}5"
    assert DETECTORS[name].family == "habsom"
    late, plain = make_detector(name, 2, 6), make_detector("gwr-range", 2, 6)
    late.fit(X[:80])
    plain.fit(X[:80])
    assert np.array_equal(late.score(X[80:]), plain.score(X[80:]))
    d = DelayedLearning(make_model("gwr", 6, seed=2, novelty="range"), 5, form=form)
    expected = d.process(X, learn=True, forget=True)
    got = make_detector(name, 2, 6).stream(X)
    assert np.array_equal(got, expected)
    assert not np.array_equal(got, make_detector("gwr-range", 2, 6).stream(X))


def test_a_delayed_entry_is_named_by_its_model_readout_form_and_delay() -> None:
    spec = delayed_detector("som", "mismatch", "hold", 20)
    assert (spec.name, spec.family, spec.online) == ("som-mismatch-hold20", "habsom", True)
