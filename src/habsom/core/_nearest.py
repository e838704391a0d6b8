"""The nearest-unit search every model shares: one input's squared distance to many units.

A model stores its units' weights transposed, ``wt[i, j]`` the ``i``-th component of unit
``j`` (shape ``(N, capacity)``), so that this loop streams each input component across the
units with unit stride. Each distance is the plain sequential sum
``d_j = sum_i (wt[i, j] - x[i])^2`` in the order ``i = 0, 1, ..., N-1``: eight components are
taken per pass over the units (fewer loads and stores of ``d``), still added one by one in
that order, so the numbers are those of the sequential sum bit for bit (no ``fastmath``).

The helpers are inlined into the models' kernels (numba IR), which keep their own choice of
winner: the SOM's lowest index among the minima (:func:`nearest`), the GWR's best two among
its live nodes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["nearest", "squared_distances"]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def squared_distances(wt: np.ndarray, x: np.ndarray, d: np.ndarray, n: int) -> None:
    """Fill ``d[:n]`` with the squared distances of ``x`` to units ``0 .. n-1`` of ``wt``."""
    dim = wt.shape[0]
    for j in range(n):
        d[j] = 0.0
    k = 0
    while k + 8 <= dim:
        x0, x1, x2, x3 = x[k], x[k + 1], x[k + 2], x[k + 3]
        x4, x5, x6, x7 = x[k + 4], x[k + 5], x[k + 6], x[k + 7]
        for j in range(n):
            e0 = wt[k, j] - x0
            e1 = wt[k + 1, j] - x1
            e2 = wt[k + 2, j] - x2
            e3 = wt[k + 3, j] - x3
            e4 = wt[k + 4, j] - x4
            e5 = wt[k + 5, j] - x5
            e6 = wt[k + 6, j] - x6
            e7 = wt[k + 7, j] - x7
            acc = (((d[j] + e0 * e0) + e1 * e1) + e2 * e2) + e3 * e3
            d[j] = (((acc + e4 * e4) + e5 * e5) + e6 * e6) + e7 * e7
        k += 8
    while k < dim:
        xk = x[k]
        for j in range(n):
            e = wt[k, j] - xk
            d[j] += e * e
        k += 1


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def nearest(d: np.ndarray, n: int) -> int:
    """The unit with the smallest of ``d[:n]``, the lowest index among equal minima."""
    best = 0
    best_d = d[0]
    for j in range(1, n):
        if d[j] < best_d:
            best_d = d[j]
            best = j
    return best
