"""Parallel exact winners for non-learning scoring of one large log (numba ``prange``).

Without learning every scan is independent, so a long log splits into chunks scored on all
cores at once. Each chunk does what :meth:`habsom.NoveltyFilter.winners` does on one core:
the ranking ``|w_j|^2 - 2 w_j.x`` from a small product computed here (no BLAS, so no BLAS
threads to fight the chunks' own), then the exact re-measurement of near ties by
:func:`habsom._kernels.winners_from_products`: the same winner as ``step``, ties included.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from habsom._kernels import winners_from_products

__all__ = ["CHUNK", "MIN_PARALLEL", "winners_parallel"]

#: Scans per chunk of the parallel loop.
CHUNK = 2048
#: Fewer scans than this go to the serial path (thread start-up costs more than it gives).
MIN_PARALLEL = 8 * CHUNK


@njit(cache=True, nogil=True, error_model="numpy", fastmath=False)
def _products(wt: np.ndarray, X: np.ndarray, G: np.ndarray) -> None:
    """``G = X wt`` for a small map, written out (units innermost, contiguous)."""
    dim, units = wt.shape
    for t in range(X.shape[0]):
        for j in range(units):
            G[t, j] = 0.0
        for i in range(dim):
            x = X[t, i]
            for j in range(units):
                G[t, j] += x * wt[i, j]


@njit(cache=True, parallel=True, error_model="numpy")
def winners_parallel(
    wt: np.ndarray, X: np.ndarray, w2: np.ndarray, coef: float, w2max: float, out: np.ndarray
) -> None:
    """Exact winners of every row of ``X`` (shape ``(n, dim)``) into ``out``, chunks in parallel.

    ``coef`` scales the rounding bound ``coef * (w2max + |x|^2)`` within which units are
    re-measured exactly (as in the serial path).
    """
    n = X.shape[0]
    dim, units = wt.shape
    nchunks = (n + CHUNK - 1) // CHUNK
    for c in prange(nchunks):
        lo = c * CHUNK
        hi = min(lo + CHUNK, n)
        Xc = X[lo:hi]
        G = np.empty((hi - lo, units))
        _products(wt, Xc, G)
        tol = np.empty(hi - lo)
        for t in range(hi - lo):
            s = 0.0
            for i in range(dim):
                s += Xc[t, i] * Xc[t, i]
            tol[t] = coef * (w2max + s) + 1e-300
        winners_from_products(wt, Xc, G, w2, tol, out[lo:hi])
