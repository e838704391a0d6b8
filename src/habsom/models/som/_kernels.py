"""The habituating SOM's arithmetic (Marsland, Nehmzow & Shapiro 2000): its symbols, its state's
layout and the exact pieces of scoring without learning.

The symbols follow the paper:

* input ``v`` (length N), weights ``w_j`` of unit ``j``, squared distance
  ``d_j = sum_i (w_ji - v_i)^2`` (eq. 1), the winner ``c = argmin_j d_j``;
* the neighbourhood ``N(c)``: units at Chebyshev grid distance ``<= radius`` from ``c``;
* the SOM update ``w_j += eta (v - w_j)`` for ``j`` in ``N(c)`` (eq. 2);
* one Euler step of Stanley's habituation ``tau dy/dt = alpha (y0 - y) - S`` (eq. 3):
  ``y_j += (alpha (y0 - y_j) - S_j) / tau_j``.

Storage: the weights are held transposed, ``wt[i, j] = w_ji`` (shape ``(N, units)``), so that
a distance loop can stream each input component across all units with unit stride. The sum
over ``i`` is always taken in the order ``i = 0, 1, ..., N-1`` for every unit, so the numbers
are those of a plain sequential sum (no ``fastmath``: reassociation would change the last
bits of the efficacies).

Parameters travel as one float64 array ``p`` (see the ``P_*`` indices); each filter also
holds preallocated work arrays: ``work`` (floats: the distances ``d``, the neighbours'
stimuli, habituation scratch), ``iwork`` (integers: the last winner, the neighbour list) and
``aux`` (the readout's state: scale, count, the last winner's distance and efficacy, then the
ring of recent distances of an automatic scale) and, last, ``rs``, the per-input scale of a
range-aware readout (:func:`habsom.core.readout.residual_state_size`; empty for the others).
All of them, weights and efficacies included, are views of two flat arrays, one of floats
and one of integers (:func:`views`, :func:`residual_state`), so that a call from Python
unboxes two objects instead of eight.

The learning kernels, the one place where eqs. 1-3 are computed while learning, are
:mod:`habsom.models.som._kernels_learn`'s; habituation is
:func:`habsom.core.habituation.habituate`, the one habituation kernel of every model, and the
novelty readouts come from :mod:`habsom.core.readout`, shared with the other models.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from habsom.core.readout import ST_COUNT, ST_SCALE

# Indices into the parameter vector ``p``.
P_ETA = 0  # learning rate of the winner
P_ETA_NB = 1  # learning rate of the winner's neighbours
P_ALPHA = 2
P_Y0 = 3
P_TAU_WINNER = 4
P_TAU_NEIGHBOUR = 5
P_TAU_RECOVER = 6
P_RADIUS = 7  # stored as float, used as int
P_STIMULUS = 8  # 0: S = 1 (unit stimulus), 1: S_j = d_j (the paper's literal "S(t) = d")
P_READOUT = 9  # readout code (habsom.core.readout)
P_AUTO = 10  # 1: the scale is learned (record every learning step's distance)
P_QUANTILE = 11
P_REFRESH = 12
P_FLOOR = 13  # y0 - 1/alpha
P_LIMIT = 14  # largest magnitude of an input value
N_PARAMS = 15

#: Returned by the step kernel when the input holds a NaN, an infinity or a value beyond the
#: limit (nothing is changed).
BAD_INPUT = -1

# Layout of ``aux``: the readout's state, then the last step's measurements, then the ring.
A_SCALE = ST_SCALE
A_COUNT = ST_COUNT
A_DELTA = 2
A_EFFICACY = 3
A_NOVELTY = 4
A_RING = 5


# Layout of the integer state ``ibuf``: a header of sizes, then ``iwork``.
H_DIM = 0
H_UNITS = 1
H_COLS = 2
H_WINDOW = 3  # length of the automatic scale's ring (0 for a fixed scale)
H_LEARNED = 4  # learning steps taken (counted here by the step kernel)
N_HEADER = 5


def new_state(
    dim: int, units: int, cols: int, window: int, residual: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Fresh ``(fbuf, ibuf)`` for a map of ``units`` units in ``cols`` columns, inputs of length
    ``dim``, a ring of ``window`` and a per-input scale's state of ``residual`` floats: zero
    weights and efficacies, no winner, no scale."""
    fbuf = np.zeros(dim * units + N_PARAMS + A_RING + window + 4 * units + 1 + dim + residual)
    ibuf = np.full(N_HEADER + units + 1, -1, dtype=np.int64)
    ibuf[H_DIM], ibuf[H_UNITS], ibuf[H_COLS], ibuf[H_WINDOW] = dim, units, cols, window
    ibuf[H_LEARNED] = 0
    fbuf[dim * units + N_PARAMS + A_SCALE] = np.nan
    return fbuf, ibuf


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def views(
    fbuf: np.ndarray, ibuf: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The filter's arrays, as views of its two flat arrays (:func:`new_state`).

    ``fbuf`` holds, in this order: the weights ``wt`` (``(N, units)``, first, so they are as
    aligned as an array of their own), the parameters ``p``, ``aux``, the efficacies ``y``,
    ``work`` and ``x`` (room for one input); ``ibuf`` holds the header (``H_*``) and ``iwork``.
    Returns ``(wt, y, p, work, iwork, aux, x)``; a kernel call unboxes two arrays, not seven.
    """
    dim = ibuf[H_DIM]
    units = ibuf[H_UNITS]
    o = dim * units
    wt = fbuf[:o].reshape((dim, units))
    p = fbuf[o : o + N_PARAMS]
    o += N_PARAMS
    aux = fbuf[o : o + A_RING + ibuf[H_WINDOW]]
    o += A_RING + ibuf[H_WINDOW]
    y = fbuf[o : o + units]
    o += units
    work = fbuf[o : o + 3 * units + 1]
    o += 3 * units + 1
    x = fbuf[o : o + dim]
    return wt, y, p, work, ibuf[N_HEADER:], aux, x


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def residual_state(fbuf: np.ndarray, ibuf: np.ndarray) -> np.ndarray:
    """``rs``, the per-input scale's state: what ``fbuf`` holds after :func:`views`' arrays."""
    units = ibuf[H_UNITS]
    return fbuf[(ibuf[H_DIM] + 4) * units + N_PARAMS + A_RING + ibuf[H_WINDOW] + 1 + ibuf[H_DIM] :]


@njit(cache=True, nogil=True, error_model="numpy")
def first_invalid(a: np.ndarray, limit: float) -> int:
    """Index of the first entry of the flat array ``a`` that is NaN, infinite or beyond
    ``limit`` in magnitude; -1 when there is none (one pass, no temporaries)."""
    for i in range(a.shape[0]):
        if not abs(a[i]) <= limit:
            return i
    return -1


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def eq1(wt: np.ndarray, X: np.ndarray, t: int, j: int, dim: int) -> float:
    """Eq. 1's sum ``sum_i (w_ji - x_ti)^2`` for row ``t`` and unit ``j``, in the order
    ``i = 0, 1, ...``: the bits the learning kernels compare (``dim``: the input length, a constant
    where the caller's is)."""
    s = 0.0
    for i in range(dim):
        diff = wt[i, j] - X[t, i]
        s += diff * diff
    return s


@njit(cache=True, nogil=True, error_model="numpy")
def winner_distances(wt: np.ndarray, X: np.ndarray, winners: np.ndarray, delta: np.ndarray) -> None:
    """``delta[t] = sqrt(d_c)`` for each row's winner ``c``, with eq. 1's sequential sum
    (the same bits as the learning kernels')."""
    dim = wt.shape[0]
    for t in range(X.shape[0]):
        delta[t] = math.sqrt(eq1(wt, X, t, winners[t], dim))


@njit(cache=True, nogil=True, error_model="numpy")
def winners_from_products(
    wt: np.ndarray,
    X: np.ndarray,
    G: np.ndarray,
    w2: np.ndarray,
    tol: np.ndarray,
    winners: np.ndarray,
) -> None:
    """Exact winners of many scans from one matrix product ``G = X wt`` (no update).

    ``d_tj = |w_j|^2 - 2 w_j.x_t + |x_t|^2``; the last term is the same for every unit, so
    ``e_tj = |w_j|^2 - 2 G_tj`` ranks the units. The expansion rounds differently from eq. 1,
    so every unit whose ``e_tj`` lies within ``tol[t]`` (a bound on the expansion's rounding
    error) of the row's minimum is re-measured with the exact sequential sum of eq. 1, and the
    lowest index among the exact minima wins: the winner a step picks, bit for bit.
    """
    dim, units = wt.shape
    for t in range(X.shape[0]):
        # One pass: the smallest and second smallest e, and where the smallest is.
        m1 = np.inf
        m2 = np.inf
        arg = 0
        for j in range(units):
            e = w2[j] - 2.0 * G[t, j]
            if e < m1:
                m2 = m1
                m1 = e
                arg = j
            elif e < m2:
                m2 = e
        if m2 - m1 > tol[t]:  # a clear winner: no rounding can change the order
            winners[t] = arg
            continue
        limit = m1 + tol[t]
        everyone = not limit < np.inf  # an overflowed bound: re-measure every unit
        best = -1
        best_d = np.inf
        for j in range(units):
            if everyone or w2[j] - 2.0 * G[t, j] <= limit:
                s = eq1(wt, X, t, j, dim)
                if best < 0 or s < best_d:  # the lowest index among the exact minima
                    best_d = s
                    best = j
        winners[t] = best
