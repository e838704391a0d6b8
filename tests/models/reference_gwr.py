"""The GWR's plain reference for the conformance suite (``naive_gwr.py``): exact equality."""

from __future__ import annotations

from typing import Any

import numpy as np

from habsom.models.gwr import GrowingNoveltyFilter
from tests.models.naive_gwr import NaiveGWR

ABS = 0.0


def supports(params: dict[str, Any]) -> bool:
    """The reference covers every configuration."""
    return True


def naive(m: GrowingNoveltyFilter) -> NaiveGWR:
    return NaiveGWR(m.weights.tolist(), **m.params.to_dict())


def step(ref: NaiveGWR, x: np.ndarray, learn: bool, forget: bool) -> tuple[float, int]:
    novelty, winner, _, _ = ref.step(x.tolist(), learn, forget)
    return novelty, winner


def assert_same(g: GrowingNoveltyFilter, ref: NaiveGWR) -> None:
    ids = sorted(ref.w)
    assert g.node_ids.tolist() == ids
    assert np.array_equal(g.weights, np.array([ref.w[i] for i in ids]))
    assert np.array_equal(g.efficacy, np.array([ref.h[i] for i in ids]))
    assert [tuple(e) for e in g.edges.tolist()] == ref.edge_list()
    assert g.insertions_refused == ref.refused
