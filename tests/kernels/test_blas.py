"""Non-learning scoring of a small map runs its matrix products on one BLAS thread."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from habsom import NoveltyFilter, _blas
from habsom.models.som import _kernels_score
from tests.kernels.vector_reference import VectorReference


def _blas_threads() -> list[int]:
    return [int(lib["num_threads"]) for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_small_map_products_run_on_one_thread_and_the_setting_comes_back() -> None:
    assert _blas_threads(), "threadpoolctl sees no BLAS library"
    with threadpool_limits(2, user_api="blas"):
        with _blas.blas_threads(5000, 1600):
            assert set(_blas_threads()) == {1}
        assert set(_blas_threads()) == {2}
        with _blas.blas_threads(10, 1600):  # a handful of scans: not worth switching
            assert set(_blas_threads()) == {2}
        with _blas.blas_threads(5000, _blas.SMALL_MAP + 1):  # a big map keeps its threads
            assert set(_blas_threads()) == {2}


def test_pinned_scoring_gives_the_same_winners() -> None:
    f = NoveltyFilter(48, seed=0)  # long inputs: the matrix-product path
    assert not _kernels_score.uses_direct(48, 100)
    X = np.random.default_rng(1).random((3000, 48))
    pinned = f.winners(X)
    old = _blas.THREADS
    try:
        _blas.THREADS = None
        free = f.winners(X)
    finally:
        _blas.THREADS = old
    assert np.array_equal(pinned, free)
    ref = VectorReference(f.weights)
    assert pinned.tolist() == [int(np.argmin(ref.distances(x))) for x in X]
