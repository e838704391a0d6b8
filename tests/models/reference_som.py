"""The SOM's plain reference for the conformance suite (``tests/naive.py``, the paper's readout)."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from habsom import NoveltyFilter
from tests.naive import NaiveFilter, Spec

#: The compiled sums may round differently from the reference's loop.
ABS = 1e-12
_SPEC = {f.name for f in fields(Spec)}


def supports(params: dict[str, Any]) -> bool:
    """The reference reads out the efficacy only."""
    return bool(params.get("novelty", "efficacy") == "efficacy")


def naive(m: NoveltyFilter) -> NaiveFilter:
    p = m.params.to_dict()
    return NaiveFilter(m.weights.tolist(), **{k: v for k, v in p.items() if k in _SPEC})


def step(ref: NaiveFilter, x: np.ndarray, learn: bool, forget: bool) -> tuple[float, int]:
    return ref.step(x.tolist(), learn, forget)


def assert_same(m: NoveltyFilter, ref: NaiveFilter) -> None:
    np.testing.assert_allclose(m.weights, np.array(ref.w), rtol=0, atol=ABS)
    np.testing.assert_allclose(m.efficacy, np.array(ref.y), rtol=0, atol=ABS)
