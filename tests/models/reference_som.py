"""The SOM's plain reference for the conformance suite (``tests/naive.py``, the paper's
readout, with ``naive_range.py`` for the range readouts)."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from habsom import NoveltyFilter
from tests.models.naive_range import RANGE_READOUTS, NaiveRange
from tests.naive import NaiveFilter, Spec

#: The compiled sums may round differently from the reference's loop.
ABS = 1e-12
_SPEC = {f.name for f in fields(Spec)}


class RangedFilter(NaiveFilter):
    """The plain filter with a range readout read against the winner before its update."""

    range: NaiveRange | None = None

    def step(self, v: Any, learn: bool = True, forget: bool = True) -> tuple[float, int]:
        if self.range is None:
            return super().step(v, learn, forget)
        y, c = super().step(v, False, forget)  # the winner, nothing changed
        w = list(self.w[c // self.cols][c % self.cols])
        novelty = self.range.read(v, w, y)
        if learn:
            self.range.record(v, w)
            super().step(v, True, forget)
        return novelty, c


def supports(params: dict[str, Any]) -> bool:
    """The reference reads out the efficacy and the range readouts."""
    return params.get("novelty", "efficacy") in ("efficacy", *RANGE_READOUTS)


def naive(m: NoveltyFilter) -> NaiveFilter:
    p = m.params.to_dict()
    ref = RangedFilter(m.weights.tolist(), **{k: v for k, v in p.items() if k in _SPEC})
    if p["novelty"] in RANGE_READOUTS:
        ref.range = NaiveRange(
            m.dim,
            p["novelty"],
            p["scale"],
            p["scale_quantile"],
            p["scale_window"],
            p["scale_refresh"],
            p["y0"],
            p["alpha"],
        )
    return ref


def step(ref: NaiveFilter, x: np.ndarray, learn: bool, forget: bool) -> tuple[float, int]:
    return ref.step(x.tolist(), learn, forget)


def assert_same(m: NoveltyFilter, ref: NaiveFilter) -> None:
    np.testing.assert_allclose(m.weights, np.array(ref.w), rtol=0, atol=ABS)
    np.testing.assert_allclose(m.efficacy, np.array(ref.y), rtol=0, atol=ABS)
