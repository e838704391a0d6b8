"""Every registered model passes the conformance suite (``conformance.py``), each under each
of its own ``test_params()`` configurations."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from habsom.models.registry import MODELS, model_class
from tests.models import conformance as C
from tests.unchanged import assert_unchanged, snapshot


def _cases() -> list[Any]:
    out = []
    for name in MODELS:
        cls = model_class(name)
        for k, params in enumerate(cls.test_params()):
            for check in C.yield_checks(cls, params):
                out.append(pytest.param(cls, params, check, id=f"{name}-{k}-{check.__name__}"))
    return out


@pytest.mark.parametrize(("cls", "params", "check"), _cases())
def test_conformance(cls: Any, params: dict[str, Any], check: C.Check) -> None:
    C.run(check, cls, params)


@pytest.mark.parametrize("name", list(MODELS))
def test_every_model_is_registered_under_its_name(name: str) -> None:
    cls = model_class(name)
    assert cls.name == name and cls.test_params()
    assert {p.name for p in cls.PARAMS} >= set().union(*cls.test_params())


@pytest.mark.parametrize("name", ["som", "gwr"])
def test_the_built_in_models_have_a_reference(name: str) -> None:
    cls = model_class(name)
    assert any(
        c.__name__ == "check_matches_reference"
        for params in cls.test_params()
        for c in C.yield_checks(cls, params)
    )


@st.composite
def scenario(draw: st.DrawFn) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    cls = model_class(draw(st.sampled_from(list(MODELS))))
    params = draw(st.sampled_from(cls.test_params()))
    dim = draw(st.integers(1, 6))
    n = draw(st.integers(1, 120))
    X = draw(arrays(np.float64, (n, dim), elements=st.floats(-2, 2)))
    learn = draw(arrays(np.bool_, n))
    forget = draw(arrays(np.bool_, n))
    return C.make(cls, params, seed=draw(st.integers(0, 2**32 - 1)), dim=dim), X, learn, forget


@settings(max_examples=60, deadline=None)
@given(scenario())
def test_any_model_process_equals_step_loop_and_reading_changes_nothing(
    s: tuple[Any, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    m, X, learn, forget = s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a full model says so, no more
        a = m.copy()
        nov = []
        for x, lrn, fgt in zip(X, learn, forget, strict=True):
            nov.append(m.step(x, learn=bool(lrn), forget=bool(fgt)))
            snap = snapshot(m)
            m.step(x, learn=False, forget=bool(fgt))
            m.score(X[:3])
            assert_unchanged(m, snap)
        for fgt in (True, False):
            b = a.copy()
            assert a.process(X, forget=fgt).tolist() == [b.step(x, forget=fgt) for x in X]
            assert_unchanged(a, snapshot(b))
    assert len(nov) == len(X)
