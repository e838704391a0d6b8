"""The GWR reports its last scan's distance to the best node, as the SOM does."""

from __future__ import annotations

import numpy as np

from habsom.models.gwr import GrowingNoveltyFilter


def test_last_distance_is_the_traced_distance_and_survives_a_score() -> None:
    rng = np.random.default_rng(0)
    X = rng.random((300, 8))
    g = GrowingNoveltyFilter(8, seed=1)
    assert g.last_distance is None
    twin = g.copy()
    tr = twin.trace(X)
    for k, x in enumerate(X):
        w_before = {int(i): w for i, w in zip(g.node_ids, g.weights, strict=True)}
        g.step(x)
        assert g.last_winner == tr.winners[k]
        assert g.last_distance == tr.distance[k]
        best = w_before[int(tr.winners[k])]
        dist = g.last_distance
        assert dist is not None
        assert abs(dist - float(np.linalg.norm(x - best))) <= 1e-12 * max(dist, 1.0)
    assert twin.last_distance == tr.distance[-1]
    before = g.last_winner, g.last_distance
    g.score(rng.random((20, 8)))
    assert (g.last_winner, g.last_distance) == before
