"""The Grow When Required network's numerics, compiled (Marsland, Shapiro & Nehmzow 2002).

The one module that computes the GWR; :class:`~habsom.models.gwr.GrowingNoveltyFilter`
validates its input and calls in here. Symbols follow the paper (docs/gwr.md is the spec):

* input ``x`` (length N), node weights ``w_i``, squared distance
  ``d_i = sum_k (w_ik - x_k)^2`` summed in the order ``k = 0, 1, ..., N-1``;
* the best node ``s`` and the second ``t`` (lowest id on ties), ``D = sqrt(d_s)``;
* the activity ``a = exp(-D)``, the insertion threshold ``a_T``, the firing (habituation)
  threshold ``h_T``, the learning rates ``eps_b`` (winner) and ``eps_n`` (neighbours), the
  edge age limit ``a_max``;
* the firing counters ``h_i``, one Euler step of Stanley's
  ``tau dh/dt = alpha (h0 - h) - S`` per learning step, through
  :func:`habsom.core.habituation.habituate`.

Storage, capacity ``M`` (``max_nodes``) fixed at construction, nothing reallocated:

``wt``
    ``(N, M)`` weights, transposed (``wt[k, i] = w_ik``) so the distance loop runs across
    nodes with unit stride;
``h``
    ``(M,)`` firing counters (``h0`` in free slots);
``alive``
    ``(M,)`` whether slot ``i`` holds a node (a node's id is its slot: stable for its life);
``age``
    ``(M, M)`` symmetric edge ages, ``-1`` where there is no edge;
``deg``
    ``(M,)`` edges per node;
``cnt``
    counters (``C_*``): slots ever used, nodes alive, insertions, removals, insertions
    refused at capacity, scans seen by the ``a_T = "auto"`` calibration;
``p``
    the parameter vector (``P_*``); ``p[P_AT]`` is written once when ``a_T`` is calibrated;
``buf``, ``prev``
    the a_T calibration's scan-to-scan distances and its last scan;
``st``, ``ring``
    the readout's scale and its ring of recent winner distances (:mod:`habsom.core.readout`);
``rs``
    a range-aware readout's per-input scale (:func:`habsom.core.readout.residual_state_size`;
    empty for the other readouts), after everything else (:func:`residual_state`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from habsom.core import readout as R
from habsom.core._nearest import squared_distances
from habsom.core.habituation import habituate

# Indices into the parameter vector ``p``.
P_AT = 0  # insertion (activity) threshold; 0 (never insert) until "auto" is calibrated
P_HT = 1  # firing-counter threshold
P_EPS_B = 2
P_EPS_N = 3
P_ALPHA = 4
P_H0 = 5
P_TAU_B = 6
P_TAU_N = 7
P_TAU_R = 8
P_AMAX = 9
P_WINDOW = 10  # scans of the a_T = "auto" calibration; 0 when a_T is a number
P_CAL_QUANTILE = 11  # quantile of the scan-to-scan distances that calibrates a_T
P_READOUT = 12  # readout code (habsom.core.readout)
P_FLOOR = 13  # h0 - 1/alpha
P_SCALE_AUTO = 14  # 1 when the mismatch scale is learned (habsom.core.readout)
P_SCALE_QUANTILE = 15
P_SCALE_REFRESH = 16
P_LIMIT = 17  # largest |x_k| accepted
N_PARAMS = 18

# Indices into the counters ``cnt``.
C_HI = 0  # slots ever used: every node id is below it
C_ALIVE = 1
C_INSERTED = 2
C_REMOVED = 3
C_REFUSED = 4  # insertions refused because every slot was taken
C_SEEN = 5  # scans seen by the "auto" calibration
N_COUNTERS = 6

#: The network's arrays, ``(wt, h, alive, age, deg, cnt, p, buf, prev, st, ring)`` (module
#: docstring), as :func:`views` makes them.
State = tuple[np.ndarray, ...]

# Layout of the integer state ``ibuf``: a header of sizes, then the integer arrays.
H_DIM = 0
H_M = 1
H_NBUF = 2  # length of ``buf``
H_NRING = 3  # length of ``ring``
H_LEARNED = 4  # learning steps taken (counted here by the step kernel)
N_HEADER = 5
N_ST = 2  # length of ``st``


def new_state(
    dim: int, M: int, nbuf: int, nring: int, residual: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Fresh, zeroed ``(fbuf, ibuf)`` for ``M`` nodes of ``dim`` inputs, a calibration buffer of
    ``nbuf`` distances, a ring of ``nring`` and a per-input scale's state of ``residual``
    floats (see :func:`views`)."""
    fbuf = np.zeros(dim * M + N_PARAMS + N_ST + M + nbuf + dim + nring + 3 * M + 4 + dim + residual)
    ibuf = np.zeros(N_HEADER + N_COUNTERS + M + M + 3 + M * M, dtype=np.int64)
    ibuf[H_DIM], ibuf[H_M], ibuf[H_NBUF], ibuf[H_NRING] = dim, M, nbuf, nring
    return fbuf, ibuf


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def views(
    fbuf: np.ndarray, ibuf: np.ndarray, alive: np.ndarray
) -> tuple[State, np.ndarray, np.ndarray, np.ndarray]:
    """The network's arrays as views of its two flat arrays and ``alive``:
    ``(state, work, iwork, x)`` (``x``: room for one input).

    ``fbuf`` holds, in this order, ``wt`` (first, so it is as aligned as an array of its own),
    ``p``, ``st``, ``h``, ``buf``, ``prev``, ``ring``, ``work`` and ``x``; ``ibuf`` the header
    (``H_*``), ``cnt``, ``deg``, ``iwork`` and ``age``. A kernel call unboxes three arrays,
    not a tuple of eleven (whose type numba works out element by element on every call).
    """
    dim, M, nbuf, nring = ibuf[H_DIM], ibuf[H_M], ibuf[H_NBUF], ibuf[H_NRING]
    # Where each float array ends, in the order above; then each integer array.
    e_wt = dim * M
    e_p = e_wt + N_PARAMS
    e_st = e_p + N_ST
    e_h = e_st + M
    e_buf = e_h + nbuf
    e_prev = e_buf + dim
    e_ring = e_prev + nring
    e_work = e_ring + 3 * M + 4
    wt = fbuf[:e_wt].reshape((dim, M))
    p, st, h, buf = fbuf[e_wt:e_p], fbuf[e_p:e_st], fbuf[e_st:e_h], fbuf[e_h:e_buf]
    prev, ring, work = fbuf[e_buf:e_prev], fbuf[e_prev:e_ring], fbuf[e_ring:e_work]
    x = fbuf[e_work : e_work + dim]
    e_cnt = N_HEADER + N_COUNTERS
    e_deg = e_cnt + M
    e_iwork = e_deg + M + 3
    cnt, deg, iwork = ibuf[N_HEADER:e_cnt], ibuf[e_cnt:e_deg], ibuf[e_deg:e_iwork]
    age = ibuf[e_iwork : e_iwork + M * M].reshape((M, M))
    return (wt, h, alive, age, deg, cnt, p, buf, prev, st, ring), work, iwork, x


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def residual_state(fbuf: np.ndarray, ibuf: np.ndarray) -> np.ndarray:
    """``rs``, the per-input scale's state: what ``fbuf`` holds after :func:`views`' arrays."""
    dim, M, nbuf, nring = ibuf[H_DIM], ibuf[H_M], ibuf[H_NBUF], ibuf[H_NRING]
    return fbuf[dim * M + N_PARAMS + N_ST + M + nbuf + dim + nring + 3 * M + 4 + dim :]


#: Returned by :func:`step` when the input holds a NaN or an infinity (nothing is changed).
BAD_INPUT = -1.0


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _best_two(
    wt: np.ndarray, alive: np.ndarray, hi: int, x: np.ndarray, d: np.ndarray, out: np.ndarray
) -> None:
    """``d_i`` for every slot below ``hi`` (:func:`habsom.core._nearest.squared_distances`);
    ``out[0] = s``, ``out[1] = t`` among live nodes.

    Ties go to the lowest id: ``s`` is the first node in the order (d, id), ``t`` the second.
    """
    squared_distances(wt, x, d, hi)
    # Two passes (each a branch-free select): the first minimum, then the first minimum of
    # the rest; strict "<" keeps the lowest id on ties.
    s = 0
    ds = np.inf
    for j in range(hi):
        dj = d[j] if alive[j] else np.inf
        if dj < ds:
            ds = dj
            s = j
    t = 0
    dt = np.inf
    for j in range(hi):
        dj = d[j] if (alive[j] and j != s) else np.inf
        if dj < dt:
            dt = dj
            t = j
    if ds == np.inf:  # every distance overflowed: the order (d, id) is the order of ids
        s = -1
        for j in range(hi):
            if alive[j]:
                s = j
                break
    if dt == np.inf:
        for j in range(hi):
            if alive[j] and j != s:
                t = j
                break
    out[0] = s
    out[1] = t


@njit(cache=True, nogil=True, error_model="numpy")
def _nearest_rank(a: np.ndarray, q: float) -> float:
    """The nearest-rank ``q`` quantile: the ``ceil(q n)``-th smallest of the ``n`` values."""
    b = np.sort(a)
    n = b.shape[0]
    k = min(max(int(np.ceil(q * n)) - 1, 0), n - 1)
    return float(b[k])


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _calibrate(
    x: np.ndarray, p: np.ndarray, cnt: np.ndarray, buf: np.ndarray, prev: np.ndarray
) -> None:
    """One scan of the a_T calibration: with ``m`` the nearest-rank quantile of the distances
    ``|x_t - x_{t-1}|`` between consecutive scans of the first ``window`` learning scans,
    ``a_T = exp(-m)``, set when the window is complete."""
    seen = cnt[C_SEEN]
    if seen > 0:
        acc = 0.0
        for k in range(x.shape[0]):
            e = x[k] - prev[k]
            acc += e * e
        buf[seen - 1] = np.sqrt(acc)
    for k in range(x.shape[0]):
        prev[k] = x[k]
    seen += 1
    cnt[C_SEEN] = seen
    if seen == int(p[P_WINDOW]):
        p[P_AT] = np.exp(-_nearest_rank(buf[: seen - 1], p[P_CAL_QUANTILE]))


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _neighbours_age(age: np.ndarray, s: int, hi: int, nb: np.ndarray) -> int:
    """Step 6: every edge of ``s`` ages by one; ``nb[:n]`` gets ``s``'s neighbours in id order
    and ``n`` is returned.

    Branch-free (a select and a conditional count per slot): whether a slot is a neighbour
    is close to a coin toss on a dense graph, which a branch would mispredict.
    """
    row = age[s]
    n = 0
    for j in range(hi):
        linked = row[j] >= 0
        row[j] += linked
        nb[n] = j
        n += linked
    for q in range(n):
        j = nb[q]
        age[j, s] = row[j]
    return n


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _learn(
    wt: np.ndarray,
    h: np.ndarray,
    alive: np.ndarray,
    age: np.ndarray,
    deg: np.ndarray,
    cnt: np.ndarray,
    p: np.ndarray,
    buf: np.ndarray,
    prev: np.ndarray,
    x: np.ndarray,
    s: int,
    t: int,
    distance: float,
    forget: bool,
    nb: np.ndarray,
    ones: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """One learning step after the winners are known (docs/gwr.md, steps 4-9)."""
    dim = wt.shape[0]
    M = h.shape[0]
    h0 = p[P_H0]
    # 4. the edge s-t: made, or its age reset.
    if age[s, t] < 0:
        deg[s] += 1
        deg[t] += 1
    age[s, t] = 0
    age[t, s] = 0
    # 5. insertion or adaptation.
    if cnt[C_SEEN] < int(p[P_WINDOW]):
        _calibrate(x, p, cnt, buf, prev)
    a = np.exp(-distance)
    r = -1
    if a < p[P_AT] and h[s] < p[P_HT]:
        if cnt[C_ALIVE] < M:  # the lowest free slot (none when every slot is taken)
            for j in range(M):
                if not alive[j]:
                    r = j
                    break
        else:
            cnt[C_REFUSED] += 1
    if r >= 0:
        for k in range(dim):
            wt[k, r] = (wt[k, s] + x[k]) / 2.0
        h[r] = h0
        alive[r] = True
        age[r, s] = 0
        age[s, r] = 0
        age[r, t] = 0
        age[t, r] = 0
        age[s, t] = -1
        age[t, s] = -1
        deg[r] = 2
        if r >= cnt[C_HI]:
            cnt[C_HI] = r + 1
        cnt[C_ALIVE] += 1
        cnt[C_INSERTED] += 1
    n = _neighbours_age(age, s, cnt[C_HI], nb)
    if r < 0:
        e = p[P_EPS_B] * h[s]
        for k in range(dim):
            wt[k, s] += e * (x[k] - wt[k, s])
        eps_n = p[P_EPS_N]
        for q in range(n):
            j = nb[q]
            e = eps_n * h[j]
            for k in range(dim):
                wt[k, j] += e * (x[k] - wt[k, j])
    hi = cnt[C_HI]
    # 7. habituation of the winner and its neighbours (and recovery of the rest).
    habituate(
        h[:hi],
        s,
        1.0,
        nb,
        ones,
        n,
        p[P_TAU_B],
        p[P_TAU_N],
        p[P_TAU_R],
        p[P_ALPHA],
        h0,
        forget,
        scratch,
    )
    # 8. edges older than a_max go, then nodes left without edges.
    amax = int(p[P_AMAX])
    for q in range(n):
        j = nb[q]
        if age[s, j] > amax:
            age[s, j] = -1
            age[j, s] = -1
            deg[s] -= 1
            deg[j] -= 1
            if deg[j] == 0:
                alive[j] = False
                h[j] = h0
                cnt[C_ALIVE] -= 1
                cnt[C_REMOVED] += 1


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _read(
    p: np.ndarray,
    scales: tuple[np.ndarray, np.ndarray, np.ndarray],
    X: np.ndarray,
    i: int,
    wt: np.ndarray,
    s: int,
    distance: float,
    hs: float,
    learn: bool,
) -> float:
    """Row ``i``'s novelty against its best node ``s`` (before any update); when learning, the
    winner distance and, for a range readout, the residuals recorded after it. ``scales``:
    the distance scale ``st``, its ``ring`` and the per-input scale's state ``rs``."""
    st, ring, rs = scales
    code = int(p[P_READOUT])
    if R.is_range(code):
        out: float = R.range_read(code, X, i, wt, s, rs, hs, p[P_H0], p[P_FLOOR])
    else:
        out = R.readout(code, distance, hs, p[P_H0], p[P_FLOOR], st[R.ST_SCALE])
    if learn and p[P_SCALE_AUTO] != 0.0:
        q, refresh = p[P_SCALE_QUANTILE], int(p[P_SCALE_REFRESH])
        R.record_distance(ring, st, distance, q, refresh)
        if R.is_range(code):
            R.record_residuals(rs, X, i, wt, s, wt.shape[0], q, refresh)
    return out


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _present(
    state: State,
    rs: np.ndarray,
    X: np.ndarray,
    learn: bool,
    forget: bool,
    work: np.ndarray,
    iwork: np.ndarray,
    novelty: np.ndarray,
    winners: np.ndarray,
    distance: np.ndarray,
    efficacy: np.ndarray,
) -> None:
    """Present every row of ``X`` in order: its novelty, winner ``s``, distance ``D`` and
    ``h_s``, read before any update, go to the four outputs; the last row's winner and
    distance also to ``iwork[M+2]`` and ``work[3M+2]``."""
    wt, h, alive, age, deg, cnt, p, buf, prev, st, ring = state
    M = h.shape[0]
    d, ones, scratch = work[:M], work[M : 2 * M], work[2 * M : 3 * M + 1]
    nb, stw = iwork[:M], iwork[M : M + 2]
    for i in range(X.shape[0]):
        x = X[i]
        _best_two(wt, alive, cnt[C_HI], x, d, stw)
        s = stw[0]
        dist = np.sqrt(d[s])
        hs = h[s]
        novelty[i] = _read(p, (st, ring, rs), X, i, wt, s, dist, hs, learn)
        winners[i] = s
        distance[i] = dist
        efficacy[i] = hs
        if learn:
            t = stw[1]
            _learn(
                wt, h, alive, age, deg, cnt, p, buf, prev, x, s, t, dist, forget, nb, ones, scratch
            )
    n = X.shape[0]
    if n > 0:
        iwork[M + 2] = winners[n - 1]
        work[3 * M + 2] = distance[n - 1]


@njit(cache=True, nogil=True, error_model="numpy")
def process(
    fbuf: np.ndarray,
    ibuf: np.ndarray,
    alive: np.ndarray,
    X: np.ndarray,
    learn: bool,
    forget: bool,
    novelty: np.ndarray,
    winners: np.ndarray,
    distance: np.ndarray,
    efficacy: np.ndarray,
) -> None:
    """Present every row of ``X`` in order (rows pre-validated): its novelty, winner ``s``,
    distance ``D`` and ``h_s``, read before any update, go to the four outputs.

    The network is ``(fbuf, ibuf, alive)`` (:func:`views`). ``work`` holds ``3 M + 4``
    floats: distances ``[0, M)``, ones ``[M, 2M)`` (set once by the caller), scratch
    ``[2M, 3M+1)`` and the last novelty, distance and ``h_s``; ``iwork`` holds ``M + 3`` ints
    (neighbour list, ``s`` and ``t``, the last winner, ``-1`` before any). Nothing is
    allocated.
    """
    state, work, iwork, _ = views(fbuf, ibuf, alive)
    rs = residual_state(fbuf, ibuf)
    _present(state, rs, X, learn, forget, work, iwork, novelty, winners, distance, efficacy)


@njit(cache=True, nogil=True, error_model="numpy")
def step(
    fbuf: np.ndarray, ibuf: np.ndarray, alive: np.ndarray, v: np.ndarray, learn: bool, forget: bool
) -> float:
    """One presentation (:func:`process` on one input ``v`` of any strides), counted in
    ``ibuf[H_LEARNED]`` when learning; returns the novelty.

    The novelty, distance and ``h_s`` are left at ``work[3M+1 : 3M+4]``, the winner at
    ``iwork[M+2]``. Returns :data:`BAD_INPUT` and changes nothing when ``v`` is not finite
    or beyond the limit.
    """
    state, work, iwork, x = views(fbuf, ibuf, alive)
    limit = state[6][P_LIMIT]
    for k in range(x.shape[0]):  # copied, so that ``v`` may have any strides
        vk = v[k]
        if not abs(vk) <= limit:
            return BAD_INPUT
        x[k] = vk
    M = state[1].shape[0]
    o = 3 * M + 1
    X = x.reshape((1, x.shape[0]))
    out = work[o : o + 1], iwork[M + 2 :], work[o + 1 : o + 2], work[o + 2 : o + 3]
    rs = residual_state(fbuf, ibuf)
    _present(state, rs, X, learn, forget, work, iwork, out[0], out[1], out[2], out[3])
    if learn:
        ibuf[H_LEARNED] += 1
    return float(work[o])
