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
Python unboxes one object instead of ten.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from habsom.habituation import stanley_step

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
N_PARAMS = 9

#: Returned by :func:`step` when the input holds a NaN or an infinity (nothing is changed).
BAD_INPUT = -1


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


@njit(cache=True, nogil=True, error_model="numpy")
def _learn(
    wt: np.ndarray,
    y: np.ndarray,
    v: np.ndarray,
    c: int,
    cols: int,
    p: np.ndarray,
    forget: bool,
    d: np.ndarray,
) -> None:
    """Apply eq. 2 to ``N(c)`` and one Euler step of eq. 3 to the efficacies."""
    dim, units = wt.shape
    rows = units // cols
    radius = int(p[P_RADIUS])
    alpha = p[P_ALPHA]
    y0 = p[P_Y0]
    literal = p[P_STIMULUS] != 0.0
    cr = c // cols
    cc = c - cr * cols
    r_lo = max(cr - radius, 0)
    r_hi = min(cr + radius, rows - 1)
    c_lo = max(cc - radius, 0)
    c_hi = min(cc + radius, cols - 1)
    # Habituation (Stanley): winner (S=1, tau_winner), neighbours (S=1, tau_neighbour),
    # everyone else recovers (S=0, tau_recover) when forgetting is on. The neighbourhood's
    # new values are computed first (into ``d``, whose entries in N(c) are not needed after),
    # so that the recovery of all units runs as one branch-free, vectorisable loop.
    tau_w = p[P_TAU_WINNER]
    tau_n = p[P_TAU_NEIGHBOUR]
    for r in range(r_lo, r_hi + 1):
        for q in range(c_lo, c_hi + 1):
            j = r * cols + q
            s = d[j] if literal else 1.0
            d[j] = stanley_step(y[j], s, tau_w if j == c else tau_n, alpha, y0)
    if forget:
        tau_r = p[P_TAU_RECOVER]
        for j in range(units):
            y[j] = stanley_step(y[j], 0.0, tau_r, alpha, y0)
    for r in range(r_lo, r_hi + 1):
        for q in range(c_lo, c_hi + 1):
            j = r * cols + q
            y[j] = d[j]
    # Kohonen update of the winner and its neighbours.
    eta = p[P_ETA]
    eta_nb = p[P_ETA_NB]
    for r in range(r_lo, r_hi + 1):
        for q in range(c_lo, c_hi + 1):
            j = r * cols + q
            e = eta if j == c else eta_nb
            for i in range(dim):
                wt[i, j] += e * (v[i] - wt[i, j])


@njit(cache=True, nogil=True, error_model="numpy")
def _all_finite(v: np.ndarray) -> bool:
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def step(
    wt: np.ndarray,
    y: np.ndarray,
    v: np.ndarray,
    cols: int,
    p: np.ndarray,
    learn: bool,
    forget: bool,
    d: np.ndarray,
    out_winner: np.ndarray,
) -> float:
    """One presentation: the novelty ``y_c`` read before any update; ``out_winner[0] = c``.

    Returns ``BAD_INPUT`` (and changes nothing) when ``v`` is not finite.
    """
    if not _all_finite(v):
        return float(BAD_INPUT)
    c = _distances(wt, v, d)
    novelty: float = y[c]
    if learn:
        _learn(wt, y, v, c, cols, p, forget, d)
    out_winner[0] = c
    return novelty


@njit(cache=True, nogil=True, error_model="numpy")
def process_learning(
    wt: np.ndarray,
    y: np.ndarray,
    X: np.ndarray,
    cols: int,
    p: np.ndarray,
    forget: bool,
    novelty: np.ndarray,
    winners: np.ndarray,
) -> None:
    """Run :func:`step` with learning on every row of ``X`` in order (inputs pre-validated)."""
    d = np.empty(wt.shape[1])
    for t in range(X.shape[0]):
        v = X[t]
        c = _distances(wt, v, d)
        novelty[t] = y[c]
        winners[t] = c
        _learn(wt, y, v, c, cols, p, forget, d)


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
        best = -1
        best_d = np.inf
        for j in range(units):
            if w2[j] - 2.0 * G[t, j] <= limit:
                s = 0.0
                for i in range(dim):
                    diff = wt[i, j] - X[t, i]
                    s += diff * diff
                if s < best_d:
                    best_d = s
                    best = j
        winners[t] = best
