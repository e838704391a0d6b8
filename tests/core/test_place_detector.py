"""The place-aware benchmark detectors: with places, and falling back without them."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest

from habsom.evaluation.detectors import DETECTORS, make_detector


def _data() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(2)
    keys = np.tile(np.arange(60) * 0.1, 3)
    X = np.clip(
        0.5 + 0.3 * np.sin(keys[:, None] * 2 + np.arange(8)) + rng.normal(0, 0.01, (180, 8)), 0, 1
    )
    return X, keys


@pytest.mark.parametrize("name", ["gwr-range-place", "gwr-place"])
def test_without_places_the_detection_default(name: str) -> None:
    X, _ = _data()
    det, plain = make_detector(name, 0, 8), make_detector("gwr-range", 0, 8)
    assert getattr(DETECTORS[name].build(0), "uses_place", False)
    det.fit(X[:120])
    plain.fit(X[:120])
    np.testing.assert_array_equal(det.score(X[120:]), plain.score(X[120:]))
    np.testing.assert_array_equal(det.stream(X), plain.stream(X))


def test_with_places_a_change_here_scores_higher() -> None:
    X, keys = _data()
    det: Any = make_detector("gwr-range-place", 0, 8)
    det.fit(X[:120], place=keys[:120])
    test = X[120:].copy()
    # the scans of 2.0 m to 2.5 m now look like those of 4.0 m to 4.5 m: seen, but elsewhere
    test[20:25] = X[40:45]
    s = np.asarray(det.score(test, place=keys[120:]))
    assert s[20:25].mean() > s[:15].mean() + 0.2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = np.asarray(det.stream(X, place=keys))
    assert st.shape == (180,) and np.isfinite(st).all()
