"""The filter's numerics: every arithmetic operation of the habituating SOM, compiled.

This is the one module that computes the model of Marsland, Nehmzow & Shapiro (2000); the
public classes validate their input and call in here. The symbols follow the paper:

* input ``v`` (length N), weights ``w_j`` of unit ``j``, squared distance
  ``d_j = sum_i (w_ji - v_i)^2`` (eq. 1), the winner ``c = argmin_j d_j``;
* the neighbourhood ``N(c)``: units at Chebyshev grid distance ``<= radius`` from ``c``;
* the SOM update ``w_j += eta (v - w_j)`` for ``j`` in ``N(c)`` (eq. 2);
* one Euler step of Stanley's habituation ``tau dy/dt = alpha (y0 - y) - S`` (eq. 3):
  ``y_j += (alpha (y0 - y_j) - S_j) / tau_j``.

Storage: the weights are held transposed, ``wt[i, j] = w_ji`` (shape ``(N, units)``), so that
the distance loop streams each input component across all units with unit stride. The sum
over ``i`` is still taken in the order ``i = 0, 1, ..., N-1`` for every unit, so the numbers
are those of a plain sequential sum (no ``fastmath``: reassociation would change the last
bits of the efficacies).

Parameters travel as one float64 array ``p`` (see the ``P_*`` indices) so that a call from
Python unboxes one object instead of ten; for the same reason each filter hands the kernels
three preallocated work arrays (see :func:`work_arrays`): ``work`` (floats: the distances
``d``, the neighbours' stimuli, habituation scratch), ``iwork`` (integers: the last winner,
the neighbour list) and ``aux`` (the readout's state: scale, count, the last winner's
distance and efficacy, then the ring of recent distances of an automatic scale).

Habituation is not computed here: :func:`_learn` lists the grid neighbourhood ``N(c)`` and
hands it to :func:`habsom.core.habituation.habituate`, the one habituation kernel of every model;
the novelty readouts come from :mod:`habsom.core.readout`, shared with the other models.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from habsom.core.habituation import habituate
from habsom.core.readout import ST_COUNT, ST_SCALE, readout, record_distance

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

#: Returned by :func:`step` when the input holds a NaN, an infinity or a value beyond the
#: limit (nothing is changed).
BAD_INPUT = -1

# Layout of ``aux``: the readout's state, then the last step's measurements, then the ring.
A_SCALE = ST_SCALE
A_COUNT = ST_COUNT
A_DELTA = 2
A_EFFICACY = 3
A_NOVELTY = 4
A_RING = 5


def work_arrays(units: int, window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fresh ``(work, iwork, aux)`` for a map of ``units`` units and a ring of ``window``."""
    work = np.zeros(3 * units + 1)
    iwork = np.full(units + 1, -1, dtype=np.int64)
    aux = np.zeros(A_RING + window)
    aux[A_SCALE] = np.nan
    return work, iwork, aux


@njit(cache=True, nogil=True, error_model="numpy")
def _distances(wt: np.ndarray, v: np.ndarray, d: np.ndarray) -> int:
    """Fill ``d`` with ``d_j = sum_i (w_ji - v_i)^2``; return the winner (lowest index on ties).

    Four input components are taken per pass over the units (fewer loads and stores of
    ``d``), still added one by one in the order ``i = 0, 1, ...``: the sum is the plain
    sequential one, bit for bit.
    """
    dim, units = wt.shape
    for j in range(units):
        d[j] = 0.0
    i = 0
    while i + 4 <= dim:
        v0 = v[i]
        v1 = v[i + 1]
        v2 = v[i + 2]
        v3 = v[i + 3]
        for j in range(units):
            e0 = wt[i, j] - v0
            e1 = wt[i + 1, j] - v1
            e2 = wt[i + 2, j] - v2
            e3 = wt[i + 3, j] - v3
            d[j] = (((d[j] + e0 * e0) + e1 * e1) + e2 * e2) + e3 * e3
        i += 4
    while i < dim:
        vi = v[i]
        for j in range(units):
            e = wt[i, j] - vi
            d[j] += e * e
        i += 1
    best = 0
    best_d = d[0]
    for j in range(1, units):
        if d[j] < best_d:
            best_d = d[j]
            best = j
    return best


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _learn(
    wt: np.ndarray,
    y: np.ndarray,
    v: np.ndarray,
    c: int,
    cols: int,
    p: np.ndarray,
    forget: bool,
    d: np.ndarray,
    nb: np.ndarray,
    s_nb: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """Apply eq. 2 to ``N(c)`` and one Euler step of eq. 3 to the efficacies.

    ``d`` holds the distances; ``nb`` and ``s_nb`` receive the neighbour list and its
    stimuli, ``scratch`` is the habituation kernel's (each with room for every unit).
    """
    dim, units = wt.shape
    rows = units // cols
    radius = int(p[P_RADIUS])
    literal = p[P_STIMULUS] != 0.0
    cr = c // cols
    cc = c - cr * cols
    r_lo = max(cr - radius, 0)
    r_hi = min(cr + radius, rows - 1)
    c_lo = max(cc - radius, 0)
    c_hi = min(cc + radius, cols - 1)
    # The grid neighbourhood N(c) minus c, as a neighbour list, with its stimuli S_j
    # (1, or d_j for the literal reading); then the one habituation kernel.
    k = 0
    for r in range(r_lo, r_hi + 1):
        for q in range(c_lo, c_hi + 1):
            j = r * cols + q
            if j != c:
                nb[k] = j
                s_nb[k] = d[j] if literal else 1.0
                k += 1
    habituate(
        y,
        c,
        d[c] if literal else 1.0,
        nb,
        s_nb,
        k,
        p[P_TAU_WINNER],
        p[P_TAU_NEIGHBOUR],
        p[P_TAU_RECOVER],
        p[P_ALPHA],
        p[P_Y0],
        forget,
        scratch,
    )
    # Kohonen update of the winner and its neighbours.
    eta = p[P_ETA]
    eta_nb = p[P_ETA_NB]
    for r in range(r_lo, r_hi + 1):
        for q in range(c_lo, c_hi + 1):
            j = r * cols + q
            e = eta if j == c else eta_nb
            for i in range(dim):
                wt[i, j] += e * (v[i] - wt[i, j])


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _present(
    wt: np.ndarray,
    y: np.ndarray,
    v: np.ndarray,
    cols: int,
    p: np.ndarray,
    learn: bool,
    forget: bool,
    d: np.ndarray,
    nb: np.ndarray,
    s_nb: np.ndarray,
    scratch: np.ndarray,
    aux: np.ndarray,
) -> int:
    """One presentation of a valid input: winner, readout (before any update), learning.

    Returns the winner; the novelty, the winner's distance and its efficacy go to ``aux``.
    """
    c = _distances(wt, v, d)
    delta = math.sqrt(d[c])
    yc = y[c]
    novelty = readout(int(p[P_READOUT]), delta, yc, p[P_Y0], p[P_FLOOR], aux[A_SCALE])
    if learn:
        if p[P_AUTO] != 0.0:
            record_distance(aux[A_RING:], aux, delta, p[P_QUANTILE], int(p[P_REFRESH]))
        _learn(wt, y, v, c, cols, p, forget, d, nb, s_nb, scratch)
    aux[A_NOVELTY] = novelty
    aux[A_DELTA] = delta
    aux[A_EFFICACY] = yc
    return c


@njit(cache=True, nogil=True, error_model="numpy")
def _all_valid(v: np.ndarray, limit: float) -> bool:
    """Every entry finite and within ``[-limit, limit]`` (so that eq. 1 cannot overflow)."""
    for i in range(v.shape[0]):
        if not abs(v[i]) <= limit:  # also False for NaN
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def first_invalid(a: np.ndarray, limit: float) -> int:
    """Index of the first entry of the flat array ``a`` that is NaN, infinite or beyond
    ``limit`` in magnitude; -1 when there is none (one pass, no temporaries)."""
    for i in range(a.shape[0]):
        if not abs(a[i]) <= limit:
            return i
    return -1


@njit(cache=True, nogil=True, error_model="numpy")
def step(
    wt: np.ndarray,
    y: np.ndarray,
    v: np.ndarray,
    cols: int,
    p: np.ndarray,
    learn: bool,
    forget: bool,
    work: np.ndarray,
    iwork: np.ndarray,
    aux: np.ndarray,
) -> float:
    """One presentation: the novelty read before any update; ``iwork[0] = c``.

    Returns ``BAD_INPUT`` (and changes nothing) when ``v`` is not finite or exceeds the limit.
    """
    if not _all_valid(v, p[P_LIMIT]):
        return float(BAD_INPUT)
    units = wt.shape[1]
    iwork[0] = _present(
        wt,
        y,
        v,
        cols,
        p,
        learn,
        forget,
        work[:units],
        iwork[1:],
        work[units : 2 * units],
        work[2 * units :],
        aux,
    )
    novelty: float = aux[A_NOVELTY]
    return novelty


@njit(cache=True, nogil=True, error_model="numpy")
def process_learning(
    wt: np.ndarray,
    y: np.ndarray,
    X: np.ndarray,
    cols: int,
    p: np.ndarray,
    forget: bool,
    work: np.ndarray,
    iwork: np.ndarray,
    aux: np.ndarray,
    novelty: np.ndarray,
    winners: np.ndarray,
    delta: np.ndarray,
    efficacy: np.ndarray,
) -> None:
    """Run :func:`step` with learning on every row of ``X`` in order (inputs pre-validated);
    record each row's novelty, winner, winner distance and winner efficacy.

    The scratch arrays are allocated here, not taken from ``work``: arrays the compiler
    knows to be distinct from the weights let it vectorise the distance loop.
    """
    units = wt.shape[1]
    d = np.empty(units)
    nb = np.empty(units, dtype=np.int64)
    s_nb = np.empty(units)
    scratch = np.empty(units + 1)
    c = -1
    for t in range(X.shape[0]):
        c = _present(wt, y, X[t], cols, p, True, forget, d, nb, s_nb, scratch, aux)
        winners[t] = c
        novelty[t] = aux[A_NOVELTY]
        delta[t] = aux[A_DELTA]
        efficacy[t] = aux[A_EFFICACY]
    iwork[0] = c


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def eq1(wt: np.ndarray, X: np.ndarray, t: int, j: int, dim: int) -> float:
    """Eq. 1's sum ``sum_i (w_ji - x_ti)^2`` for row ``t`` and unit ``j``, in the order
    ``i = 0, 1, ...``: the bits :func:`step` compares (``dim``: the input length, a constant
    where the caller's is)."""
    s = 0.0
    for i in range(dim):
        diff = wt[i, j] - X[t, i]
        s += diff * diff
    return s


@njit(cache=True, nogil=True, error_model="numpy")
def winner_distances(wt: np.ndarray, X: np.ndarray, winners: np.ndarray, delta: np.ndarray) -> None:
    """``delta[t] = sqrt(d_c)`` for each row's winner ``c``, with eq. 1's sequential sum
    (the same bits as :func:`_distances`)."""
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
    lowest index among the exact minima wins: the winner :func:`step` picks, bit for bit.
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
