"""The length-specialised learning kernels: bit-identical to the reference and to the
generic kernels, on random, piecewise-constant (exact ties) and real sonar streams."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom import NoveltyFilter
from habsom.models.som import _kernels_learn as KL
from tests.kernels.streams import piecewise, uci, uniform
from tests.kernels.vector_reference import VectorReference
from tests.naive import PARAMS

N = 12_000  # steps per stream here; the benchmark checks a million of each


def _generic(f: NoveltyFilter) -> NoveltyFilter:
    """A copy of ``f`` that runs the kernels for inputs of any length."""
    g = f.copy()
    g._kl = KL.generic()
    return g


def _assert_same(f: NoveltyFilter, ref: VectorReference) -> None:
    assert np.array_equal(f.weights, ref.weights)
    assert np.array_equal(f.efficacy, ref.efficacy)


STREAMS = {
    "uniform": lambda: uniform(N, 16, 1),
    "piecewise": lambda: piecewise(N, 16, 2),
    "uci": lambda: uci(N),
}


@pytest.mark.parametrize("stream", list(STREAMS))
def test_process_is_bit_identical_to_the_reference(stream: str) -> None:
    X = STREAMS[stream]()
    w0 = np.random.default_rng(3).random((10, 10, 16))
    f = NoveltyFilter.from_weights(w0)
    assert f._kl is not None and f._kl.dim == 16
    ref = VectorReference(w0)
    cut = 2 * N // 3
    for part, forget in ((X[:cut], True), (X[cut:], False)):
        nov, win = f.process(part, forget=forget, return_winners=True)
        want_nov, want_win = ref.run(part, forget=forget)
        assert np.array_equal(win, want_win)
        assert np.array_equal(nov, want_nov)
        _assert_same(f, ref)
    assert f.last_winner == int(want_win[-1])
    if stream == "piecewise":
        assert ref.ties > N // 100  # exact ties really happened (distance 0 to several units)


def test_step_is_bit_identical_to_the_reference() -> None:
    rng = np.random.default_rng(4)
    X = np.vstack([piecewise(1500, 16, 5), uci(1500)])
    learn = rng.random(len(X)) < 0.8
    forget = rng.random(len(X)) < 0.5
    w0 = rng.random((10, 10, 16))
    f = NoveltyFilter.from_weights(w0)
    ref = VectorReference(w0)
    for t in range(len(X)):
        want, want_c = ref.step(X[t], bool(learn[t]), bool(forget[t]))
        assert f.step(X[t], learn=bool(learn[t]), forget=bool(forget[t])) == want
        assert f.last_winner == want_c
    _assert_same(f, ref)
    assert ref.ties > 0


SHAPES = [(1, 1, 3), (1, 7, 4), (3, 5, 2), (6, 4, 24), (2, 3, 1), (7, 7, 16)]


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: "x".join(map(str, s)))
@pytest.mark.parametrize("params", PARAMS, ids=lambda p: ",".join(p) or "paper")
def test_generated_kernels_match_generic_and_reference(
    shape: tuple[int, int, int], params: dict[str, Any]
) -> None:
    rows, cols, dim = shape
    rng = np.random.default_rng(rows * 100 + cols * 10 + dim)
    w0 = rng.random(shape)
    X = np.vstack([piecewise(1200, dim, dim), rng.random((800, dim))])
    f = NoveltyFilter.from_weights(w0, **params)
    g = _generic(f)
    ref = VectorReference(w0, **params)
    for part, forget in ((X[:1400], True), (X[1400:], False)):
        a = f.process(part, forget=forget, return_winners=True)
        b = g.process(part, forget=forget, return_winners=True)
        r = ref.run(part, forget=forget)
        for x, y, z in zip(a, b, r, strict=True):
            assert np.array_equal(x, y) and np.array_equal(x, z)
    assert np.array_equal(f.weights, g.weights) and np.array_equal(f.efficacy, g.efficacy)
    _assert_same(f, ref)


def test_long_inputs_use_the_generic_kernels() -> None:
    assert KL.kernels(KL.MAX_DIM + 1) is KL.generic() and KL.generic().dim == 0
    with pytest.raises(ValueError, match="positive"):
        KL.kernels(0)
    dim = KL.MAX_DIM + 1
    w0 = np.random.default_rng(5).random((3, 3, dim))
    f = NoveltyFilter.from_weights(w0)
    assert f._kl is KL.generic()
    X = piecewise(300, dim, 6)
    ref = VectorReference(w0)
    assert all(
        np.array_equal(a, b)
        for a, b in zip(f.process(X, return_winners=True), ref.run(X), strict=True)
    )
    assert [f.step(x) for x in X] == [ref.step(x)[0] for x in X]
    _assert_same(f, ref)


def test_ties_go_to_the_lowest_index() -> None:
    w = np.random.default_rng(7).random((4, 4, 16))
    w[3, 3] = w[1, 2] = w[0, 1]  # three identical units, far apart on the grid
    f = NoveltyFilter.from_weights(w)
    _, win = f.process(np.tile(w[0, 1], (5, 1)), return_winners=True)
    assert win.tolist() == [1] * 5
    v = w[0, 1].copy()
    g = NoveltyFilter.from_weights(w)
    g.step(v)
    assert g.last_winner == 1


quantised = st.integers(0, 4).map(lambda k: k / 4)


@settings(max_examples=40, deadline=None)
@given(
    dim=st.sampled_from([1, 2, 3, 16]),
    rows=st.integers(1, 4),
    cols=st.integers(1, 4),
    radius=st.integers(0, 2),
    twins=st.booleans(),
    data=st.data(),
)
def test_quantised_streams_match_the_generic_kernels(
    dim: int, rows: int, cols: int, radius: int, twins: bool, data: st.DataObject
) -> None:
    """Inputs and weights on a coarse grid: distances tie exactly all the time."""
    n = data.draw(st.integers(1, 200))
    X = np.array(
        data.draw(st.lists(st.lists(quantised, min_size=dim, max_size=dim), min_size=n, max_size=n))
    )
    w0 = np.array(
        data.draw(st.lists(quantised, min_size=rows * cols * dim, max_size=rows * cols * dim))
    )
    w0 = w0.reshape(rows, cols, dim)
    if twins:
        w0[...] = w0[0, 0]
    forget = data.draw(st.booleans())
    f = NoveltyFilter.from_weights(w0, radius=radius)
    g = _generic(f)
    a = f.process(X, forget=forget, return_winners=True)
    b = g.process(X, forget=forget, return_winners=True)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert np.array_equal(f.weights, g.weights) and np.array_equal(f.efficacy, g.efficacy)


@pytest.mark.parametrize("novelty", ["efficacy", "mismatch", "combined"])
@pytest.mark.parametrize("scale", [0.3, "auto"])
def test_readouts_match_the_generic_kernels(novelty: str, scale: float | str) -> None:
    """Every readout, fixed or learned scale, batches of every size against the ring and the
    refresh: novelty, distances, efficacies and the readout's state, bit for bit."""
    w0 = np.random.default_rng(9).random((10, 10, 16))
    params: dict[str, Any] = {"novelty": novelty, "scale": scale}
    if scale == "auto":
        params |= {"scale_window": 50, "scale_refresh": 7}
    f = NoveltyFilter.from_weights(w0, **params)
    g = _generic(f)
    X = np.vstack([uci(1500), piecewise(1500, 16, 9)])
    lo = 0
    for size in (1, 3, 6, 7, 8, 49, 50, 51, 100, 13, 1000, 1, 2, 1500):
        part = X[lo : lo + size]
        lo += size
        forget = size % 2 == 0
        a, b = f.trace(part, forget=forget), g.trace(part, forget=forget)
        for name in ("novelty", "winners", "distance", "efficacy"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (name, size)
        assert np.array_equal(f._aux, g._aux), size  # scale, count, last distance, ring
    assert [f.step(x) for x in X[:300]] == [g.step(x) for x in X[:300]]
    assert f.scale == g.scale and f.last_distance == g.last_distance
    assert np.array_equal(f._aux, g._aux)
    assert np.array_equal(f.weights, g.weights) and np.array_equal(f.efficacy, g.efficacy)


@settings(max_examples=40, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 120), min_size=1, max_size=8),
    window=st.integers(1, 60),
    refresh=st.integers(1, 30),
)
def test_learned_scale_bookkeeping_matches_step_by_step(
    sizes: list[int], window: int, refresh: int
) -> None:
    """The efficacy readout's automatic scale, brought up to date once per batch, equals the
    one kept step by step, whatever the batch sizes, the ring's length and the refresh."""
    X = uci(sum(sizes))
    params = {"scale_window": window, "scale_refresh": refresh}
    f = NoveltyFilter.from_weights(np.random.default_rng(2).random((4, 5, 16)), **params)
    g = _generic(f)
    lo = 0
    for size in sizes:
        assert np.array_equal(f.process(X[lo : lo + size]), g.process(X[lo : lo + size]))
        lo += size
        assert np.array_equal(f._aux, g._aux)


# Slow: two fresh interpreters compile every kernel cold (about two minutes of CPU). It checks
# numba's on-disk cache (one entry per length, reused across processes), not the numbers,
# which the tests above check for every length in this process.
@pytest.mark.slow
def test_each_length_has_its_own_cache_entry(tmp_path: Path) -> None:
    """Kernels for two lengths, compiled in one process and loaded from numba's cache in
    another, in the other order, each give the generic kernels' numbers."""
    want = {}
    for dim in (2, 3):
        rng = np.random.default_rng(dim)
        g = NoveltyFilter.from_weights(rng.random((3, 4, dim)))
        g._kl = KL.generic()
        want[f"n{dim}"] = g.process(rng.random((400, dim)))
        want[f"w{dim}"] = g.weights
    np.savez(tmp_path / "want.npz", **want)
    script = textwrap.dedent(
        """
        import sys
        import numpy as np
        from habsom import NoveltyFilter
        want = np.load(sys.argv[1])
        for dim in map(int, sys.argv[2:]):
            rng = np.random.default_rng(dim)
            f = NoveltyFilter.from_weights(rng.random((3, 4, dim)))
            assert np.array_equal(f.process(rng.random((400, dim))), want[f"n{dim}"]), dim
            assert np.array_equal(f.weights, want[f"w{dim}"]), dim
            stats = f._kl.process.stats
            print(dim, sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
        """
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    runs = []
    for order in (["2", "3"], ["3", "2"]):
        out = subprocess.run(
            [sys.executable, "-c", script, str(tmp_path / "want.npz"), *order],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        assert out.returncode == 0, out.stderr
        runs.append({d: (int(h), int(m)) for d, h, m in map(str.split, out.stdout.splitlines())})
    assert runs[0] == {"2": (0, 1), "3": (0, 1)}  # compiled (hits, misses)
    assert runs[1] == {"2": (1, 0), "3": (1, 0)}  # loaded from the cache
    names = {p.name.split("-")[0] for p in (tmp_path / "cache").rglob("*.nbi")}
    assert {"_kernels_learn.process_dim2", "_kernels_learn.process_dim3"} <= names
