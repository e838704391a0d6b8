"""The one presenter: blocks of any size present what scan-by-scan feeding presents."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.io.present import Presenter


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 60),
    every_k=st.integers(1, 7),
    every_m=st.one_of(st.none(), st.floats(0.01, 0.5)),
    cuts=st.lists(st.integers(1, 59), max_size=6),
    seed=st.integers(0, 2**16),
)
def test_blocks_equal_feeding_one_scan_at_a_time(
    n: int, every_k: int, every_m: float | None, cuts: list[int], seed: int
) -> None:
    rng = np.random.default_rng(seed)
    X = rng.random((n, 3))
    s = np.cumsum(rng.uniform(0.0, 0.2, n))
    one = Presenter(every_m=every_m, every_k=every_k)
    want_idx, want_rows = [], []
    for i in range(n):
        got = one.feed(X[i], distance_m=float(s[i]))
        if got is not None:
            want_idx.append(got.index)
            want_rows.append(got.inputs)
    blocks = Presenter(every_m=every_m, every_k=every_k)
    edges = [0, *sorted({c for c in cuts if c < n}), n]
    idx, rows = [], []
    for lo, hi in pairwise(edges):
        k, shown = blocks.block(X[lo:hi], s[lo:hi])
        idx += (k + lo).tolist()
        rows += list(shown)
    assert idx == want_idx
    np.testing.assert_array_equal(np.array(rows).reshape(-1, 3), np.array(want_rows).reshape(-1, 3))
