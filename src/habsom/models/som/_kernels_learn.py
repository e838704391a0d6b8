"""The SOM's learning kernels: eqs. 1-3 while learning, written once, generated per input length.

:func:`kernels` makes one set of kernels (``process``, ``step``, ``winners``) per input length
``N`` up to :data:`MAX_DIM`, and one set for any length (:func:`generic`), which longer inputs
use; every set is generated from the same source below and gives the same numbers (novelty,
winners, weights and efficacies bit for bit, exact ties included); only the schedule differs:

* With ``N`` a compile-time constant, each unit's distance ``d_j = sum_i (w_ji - v_i)^2`` is
  summed in a register in the order ``i = 0, 1, ..., N-1``, and LLVM vectorises across units,
  one unit per vector lane. For any length, the distances come from the loop shared with the
  other models, :func:`habsom.core._nearest.squared_distances`, which streams each input
  component across the units (the same sums, in the same order).
* With ``N`` constant, the winner's search is folded into the distance loop as an integer
  minimum of the distances' bit patterns: for non-negative floats ``a < b`` exactly when
  ``bits(a) < bits(b)``, and a distance is never ``-0.0`` or NaN (inputs are finite), so the
  minimum vectorises where a float minimum without ``fastmath`` does not. A second,
  branch-free pass takes the lowest index holding that minimum (the tie rule).
* In ``process``, the recovery of step ``t`` (every unit but the
  neighbourhood takes ``stanley_step(y, 0, tau_recover)``) runs inside the distance loop of
  step ``t + 1``, where the divisions overlap the distance arithmetic; the stimulated units'
  new values, computed by :func:`habsom.core.habituation.habituate` from the old ones, are then
  written back over their recovered values, as :func:`~habsom.core.habituation.habituate` itself
  does. Nothing reads an efficacy in between, and the last step's recovery is applied before
  returning, so every step sees, and the caller gets, the same numbers.
* The hot loop takes no array views and calls only inlined helpers. The readouts are
  computed after it, from the distances and efficacies it recorded; an automatic scale that
  the readout reads is kept step by step inside it, one that it does not read (the
  efficacy readout) is brought up to date once, after it (:func:`_record_batch`). The
  range-aware readouts need the winner's weights before its update, so the loop keeps each
  row's residual to its winner and the readouts, and their per-input scale, follow the loop
  (:func:`habsom.core.readout.range_batch`); ``step`` reads them as it goes
  (:func:`_range_step`), with the same numbers.

The habituation arithmetic is :mod:`habsom.core.habituation`'s: the stimulated units go through
its :func:`~habsom.core.habituation.habituate` and the recovery through its
:func:`~habsom.core.habituation.stanley_step`; the novelty readouts are
:mod:`habsom.core.readout`'s. The symbols and the state's layout are
:mod:`habsom.models.som._kernels`'s.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, NamedTuple, cast

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import njit, types
from numba.extending import intrinsic

from habsom.core._nearest import nearest, squared_distances
from habsom.core.habituation import habituate, stanley_step
from habsom.core.readout import (
    EFFICACY,
    ST_COUNT,
    ST_SCALE,
    is_range,
    range_batch,
    range_read,
    readout,
    record_distance,
    record_residuals,
)
from habsom.models.som import _kernels as K

__all__ = ["MAX_DIM", "Kernels", "generic", "kernels"]

#: Longest input with kernels of its own; longer inputs use :func:`generic` (the unrolled sum,
#: and its compile time, grow with the length; long inputs are memory-bound).
MAX_DIM = 64


@intrinsic
def _bits_intrinsic(typingctx: Any, x: Any) -> Any:
    sig = types.int64(types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


#: The IEEE-754 bit pattern of a float64 as an int64 (a register move, inside kernels).
_bits = cast(Callable[[float], int], _bits_intrinsic)


class Kernels(NamedTuple):
    """The compiled kernels for one input length, ``dim`` (0: any length; see :func:`kernels`).

    The filter's state is the two flat arrays of :func:`habsom.models.som._kernels.new_state`,
    ``fbuf`` and ``ibuf``. ``process(fbuf, ibuf, X, forget, novelty, winners, delta,
    efficacy)`` learns every row of ``X`` (pre-validated) in order and records each row's
    novelty, winner, winner distance and winner efficacy; ``step(fbuf, ibuf, v, learn,
    forget)`` presents one input of length ``N`` (any strides), counts a learning step in
    ``ibuf`` and returns the novelty (``BAD_INPUT``, changing nothing, for a value that is not
    finite or beyond the limit);
    ``winners(wt, y, X, out, sqd, eff)`` finds each row's winner, its squared distance and
    efficacy without any update.
    """

    dim: int
    process: Callable[..., None]
    step: Callable[..., float]
    winners: Callable[..., None]


def kernels(dim: int) -> Kernels:
    """The kernels for inputs of length ``dim``: its own up to :data:`MAX_DIM`, else
    :func:`generic`.

    Compiled on first use (a few seconds), then loaded from numba's on-disk cache. That
    cache names its index after a function's qualified name and source line and keys each
    entry on the pickled values the function closes over; so each length's kernels get their
    own names and close over ``D`` alone (the helpers they inline are module globals: a
    compiled function held in a closure pickles differently in every process, which would
    make every lookup miss).
    """
    if dim < 1:
        raise ValueError(f"dim={dim} must be positive")
    return _make(dim if dim <= MAX_DIM else 0)


def generic() -> Kernels:
    """The kernels for inputs of any length (the input length read at run time)."""
    return _make(0)


_P_ETA, _P_ETA_NB, _P_ALPHA, _P_Y0 = K.P_ETA, K.P_ETA_NB, K.P_ALPHA, K.P_Y0
_P_TW, _P_TN, _P_TR = K.P_TAU_WINNER, K.P_TAU_NEIGHBOUR, K.P_TAU_RECOVER
_P_RADIUS, _P_STIMULUS = K.P_RADIUS, K.P_STIMULUS
_P_READOUT, _P_AUTO, _P_QUANTILE, _P_REFRESH = K.P_READOUT, K.P_AUTO, K.P_QUANTILE, K.P_REFRESH
_P_FLOOR, _P_LIMIT = K.P_FLOOR, K.P_LIMIT
_A_SCALE, _A_DELTA, _A_EFFICACY, _A_RING = K.A_SCALE, K.A_DELTA, K.A_EFFICACY, K.A_RING
_A_NOVELTY = K.A_NOVELTY
_H_COLS, _H_LEARNED = K.H_COLS, K.H_LEARNED
_I64_MAX = np.iinfo(np.int64).max
_BAD = float(K.BAD_INPUT)


# The helpers take the input length D as an argument: the generated kernels pass their
# compile-time constant (0: any length), and since the helpers are inlined (numba IR), LLVM
# sees a constant and keeps one branch of each ``if D == 0``.
@njit(inline="always", nogil=True, error_model="numpy")
def _distances(
    wt: np.ndarray,
    y: np.ndarray,
    X: np.ndarray,
    t: int,
    d: np.ndarray,
    recover: bool,
    tau_r: float,
    alpha: float,
    y0: float,
    D: int,
) -> int:
    """Fill ``d`` for row ``t`` of ``X``; return the winner. With ``recover`` (a constant
    where it is inlined), every efficacy takes one recovery step on the way."""
    units = wt.shape[1]
    if D == 0:
        squared_distances(wt, X[t], d, units)
        if recover:
            for j in range(units):
                y[j] = stanley_step(y[j], 0.0, tau_r, alpha, y0)
        return nearest(d, units)
    m = _I64_MAX
    for j in range(units):
        s = 0.0
        for i in range(D):
            e = wt[i, j] - X[t, i]
            s += e * e
        d[j] = s
        m = min(m, _bits(s))
        if recover:
            y[j] = stanley_step(y[j], 0.0, tau_r, alpha, y0)
    return _lowest_at(d, m, units)


@njit(inline="always", nogil=True, error_model="numpy")
def _lowest_at(d: np.ndarray, m: int, units: int) -> int:
    """The lowest index whose distance has the bit pattern ``m`` (the tie rule), branch-free."""
    c: int = units
    for j in range(units):
        c = min(c, j if _bits(d[j]) == m else units)
    return c


@njit(inline="always", nogil=True, error_model="numpy")
def _learn(
    wt: np.ndarray,
    y: np.ndarray,
    X: np.ndarray,
    t: int,
    c: int,
    cols: int,
    p: np.ndarray,
    forget: bool,
    d: np.ndarray,
    nb: np.ndarray,
    snb: np.ndarray,
    scratch: np.ndarray,
    D: int,
) -> int:
    """Eq. 2 on N(c) and the stimulated units' habituation; return the neighbour count."""
    dim, units = wt.shape
    n_in = dim if D == 0 else D
    rows = units // cols
    radius = int(p[_P_RADIUS])
    literal = p[_P_STIMULUS] != 0.0
    cr = c // cols
    cc = c - cr * cols
    r_lo = max(cr - radius, 0)
    r_hi = min(cr + radius, rows - 1)
    c_lo = max(cc - radius, 0)
    c_hi = min(cc + radius, cols - 1)
    eta = p[_P_ETA]
    eta_nb = p[_P_ETA_NB]
    n = 0
    for r in range(r_lo, r_hi + 1):
        for q in range(c_lo, c_hi + 1):
            j = r * cols + q
            e = eta
            if j != c:
                nb[n] = j
                snb[n] = d[j] if literal else 1.0
                n += 1
                e = eta_nb
            for i in range(n_in):
                wt[i, j] += e * (X[t, i] - wt[i, j])
    habituate(
        y,
        c,
        d[c] if literal else 1.0,
        nb,
        snb,
        n,
        p[_P_TW],
        p[_P_TN],
        p[_P_TR],
        p[_P_ALPHA],
        p[_P_Y0],
        forget,
        scratch,
    )
    return n


@njit(nogil=True, error_model="numpy")
def _record_batch(
    buf: np.ndarray, st: np.ndarray, delta: np.ndarray, quantile: float, refresh: int
) -> None:
    """:func:`~habsom.core.readout.record_distance` of every entry of ``delta`` in turn,
    done at once: the ring, the count and the scale come out the same.

    The scale is recomputed at each count ``n`` with ``n <= refresh`` or
    ``n % refresh == 0``; only the last such recomputation in the batch survives, and it is
    the ``ceil(q m)``-th smallest of the last ``m = min(n, window)`` distances recorded by
    then, a value that depends on those distances alone, not on their order in the ring.
    """
    window = buf.shape[0]
    n0 = int(st[ST_COUNT])
    T = delta.shape[0]
    n1 = n0 + T
    r = n1 if n1 <= refresh else (n1 // refresh) * refresh  # the last recomputation
    if r > n0:
        m = min(r, window)
        last = np.empty(m)
        for k in range(r - m + 1, r + 1):  # counts; count k sits at buf[(k - 1) % window]
            last[k - (r - m + 1)] = delta[k - n0 - 1] if k > n0 else buf[(k - 1) % window]
        q = math.ceil(quantile * m) - 1
        q = min(max(q, 0), m - 1)
        st[ST_SCALE] = np.partition(last, q)[q]
    for k in range(max(n0 + 1, n1 - window + 1), n1 + 1):
        buf[(k - 1) % window] = delta[k - n0 - 1]
    st[ST_COUNT] = n1


@njit(inline="always", nogil=True, error_model="numpy")
def _keep_last(
    iwork: np.ndarray, aux: np.ndarray, c: int, novelty: float, delta: float, efficacy: float
) -> None:
    """Keep the last step's winner, novelty, winner distance and efficacy in the state."""
    iwork[0] = c
    aux[_A_NOVELTY] = novelty
    aux[_A_DELTA] = delta
    aux[_A_EFFICACY] = efficacy


@njit(inline="always", nogil=True, error_model="numpy")
def _range_step(
    p: np.ndarray,
    rs: np.ndarray,
    X: np.ndarray,
    t: int,
    wt: np.ndarray,
    c: int,
    yc: float,
    learn: bool,
    n_in: int,
) -> float:
    """A range readout's novelty of row ``t`` against its winner ``c`` (before any update);
    with ``learn`` and an automatic scale, the row's residuals are then recorded."""
    out: float = range_read(int(p[_P_READOUT]), X, t, wt, c, rs, yc, p[_P_Y0], p[_P_FLOOR])
    if learn and p[_P_AUTO] != 0.0:
        record_residuals(rs, X, t, wt, c, n_in, p[_P_QUANTILE], int(p[_P_REFRESH]))
    return out


@njit(inline="always", nogil=True, error_model="numpy")
def _read_out(
    p: np.ndarray,
    aux: np.ndarray,
    eager: bool,
    novelty: np.ndarray,
    delta: np.ndarray,
    efficacy: np.ndarray,
) -> None:
    """The readouts of a learnt batch, after its loop (the same numbers; the loop stays free of
    calls): ``delta`` (squared distances) to distances, an automatic scale that the loop did
    not keep (not ``eager``) brought up to date, then each row's novelty; with ``eager``,
    ``novelty`` holds the scale each step read (a range readout's, already its novelty, is
    left as it is)."""
    T = delta.shape[0]
    for t in range(T):
        delta[t] = math.sqrt(delta[t])
    if p[_P_AUTO] != 0.0 and not eager:
        _record_batch(aux[_A_RING:], aux, delta, p[_P_QUANTILE], int(p[_P_REFRESH]))
    code = int(p[_P_READOUT])
    if is_range(code):
        return
    y0 = p[_P_Y0]
    floor = p[_P_FLOOR]
    scale = aux[_A_SCALE]
    for t in range(T):
        novelty[t] = readout(code, delta[t], efficacy[t], y0, floor, novelty[t] if eager else scale)


_jit = njit(cache=True, nogil=True, error_model="numpy")


@functools.cache
def _make(D: int) -> Kernels:
    """The kernels for input length ``D`` (0: any), each compiled from a factory of its own:
    closures over ``D`` alone (numba's cache key), named after the length."""
    name = f"dim{D}" if D else "any"
    return Kernels(D, _make_process(D, name), _make_step(D, name), _make_winners(D, name))


def _make_process(D: int, name: str) -> Callable[..., None]:
    """The ``process`` kernel of :class:`Kernels` for input length ``D``."""

    def process(
        fbuf: np.ndarray,
        ibuf: np.ndarray,
        X: np.ndarray,
        forget: bool,
        novelty: np.ndarray,
        winners: np.ndarray,
        delta: np.ndarray,
        efficacy: np.ndarray,
    ) -> None:
        T = X.shape[0]
        if T == 0:
            return
        wt, y, p, work, iwork, aux, _ = K.views(fbuf, ibuf)
        rs = K.residual_state(fbuf, ibuf)
        n_in = wt.shape[0] if D == 0 else D
        cols = ibuf[_H_COLS]
        units = wt.shape[1]
        # The distances in an array of its own, which the compiler knows to be distinct from
        # the weights (so the distance loop vectorises without overlap checks).
        d = np.empty(units)
        snb = work[units : 2 * units]
        scratch = work[2 * units :]
        nb = iwork[1:]
        ring = aux[_A_RING:]
        quantile = p[_P_QUANTILE]
        refresh = int(p[_P_REFRESH])
        tau_r = p[_P_TR]
        alpha = p[_P_ALPHA]
        y0 = p[_P_Y0]
        # An automatic scale that the readout reads is updated step by step; one that it does
        # not read (the efficacy readout) is brought up to date once, after the loop.
        code = int(p[_P_READOUT])
        eager = p[_P_AUTO] != 0.0 and code != EFFICACY and not is_range(code)
        ranged = is_range(code)
        res = np.empty((T if ranged else 0, n_in))
        c = 0
        n = 0
        for t in range(T):
            if forget and t > 0:  # step t - 1's recovery, then its stimulated units' values
                c_new = _distances(wt, y, X, t, d, True, tau_r, alpha, y0, D)
                y[c] = scratch[0]
                for k in range(n):
                    y[nb[k]] = scratch[k + 1]
            else:
                c_new = _distances(wt, y, X, t, d, False, tau_r, alpha, y0, D)
            c = c_new
            winners[t] = c
            delta[t] = d[c]  # squared for now
            efficacy[t] = y[c]
            if eager:  # the scale this step reads, then this step's distance recorded
                novelty[t] = aux[_A_SCALE]
                record_distance(ring, aux, math.sqrt(d[c]), quantile, refresh)
            if ranged:  # the residuals to the winner before its update, read after the loop
                for k in range(n_in):
                    res[t, k] = X[t, k] - wt[k, c]
            n = _learn(wt, y, X, t, c, cols, p, False, d, nb, snb, scratch, D)
        if forget:  # the last step's recovery
            for j in range(units):
                y[j] = stanley_step(y[j], 0.0, tau_r, alpha, y0)
            y[c] = scratch[0]
            for k in range(n):
                y[nb[k]] = scratch[k + 1]
        if ranged:
            auto = p[_P_AUTO] != 0.0
            y0, floor = p[_P_Y0], p[_P_FLOOR]
            range_batch(code, res, efficacy, y0, floor, rs, auto, quantile, refresh, novelty)
        _read_out(p, aux, eager, novelty, delta, efficacy)
        _keep_last(iwork, aux, c, novelty[T - 1], delta[T - 1], efficacy[T - 1])

    process.__qualname__ = f"process_{name}"
    return cast(Callable[..., None], _jit(process))


def _make_step(D: int, name: str) -> Callable[..., float]:
    """The ``step`` kernel of :class:`Kernels` for input length ``D``."""

    def step(fbuf: np.ndarray, ibuf: np.ndarray, v: np.ndarray, learn: bool, forget: bool) -> float:
        wt, y, p, work, iwork, aux, x = K.views(fbuf, ibuf)
        n_in = wt.shape[0] if D == 0 else D
        limit = p[_P_LIMIT]
        for k in range(n_in):  # copied, so that ``v`` may have any strides
            vk = v[k]
            if not abs(vk) <= limit:  # also for NaN
                return _BAD
            x[k] = vk
        cols = ibuf[_H_COLS]
        units = wt.shape[1]
        d = work[:units]
        X = x.reshape((1, n_in))
        c = _distances(wt, y, X, 0, d, False, 0.0, 0.0, 0.0, D)
        dc = math.sqrt(d[c])
        yc = y[c]
        code = int(p[_P_READOUT])
        if is_range(code):
            rs = K.residual_state(fbuf, ibuf)
            novelty: float = _range_step(p, rs, X, 0, wt, c, yc, learn, n_in)
        else:
            novelty = readout(code, dc, yc, p[_P_Y0], p[_P_FLOOR], aux[_A_SCALE])
        if learn:
            if p[_P_AUTO] != 0.0:
                record_distance(aux[_A_RING:], aux, dc, p[_P_QUANTILE], int(p[_P_REFRESH]))
            snb = work[units : 2 * units]
            scratch = work[2 * units :]
            _learn(wt, y, X, 0, c, cols, p, forget, d, iwork[1:], snb, scratch, D)
            ibuf[_H_LEARNED] += 1
        _keep_last(iwork, aux, c, novelty, dc, yc)
        return novelty

    step.__qualname__ = f"step_{name}"
    return cast(Callable[..., float], _jit(step))


def _make_winners(D: int, name: str) -> Callable[..., None]:
    """The ``winners`` kernel of :class:`Kernels` for input length ``D``."""

    def winners(
        wt: np.ndarray,
        y: np.ndarray,
        X: np.ndarray,
        out: np.ndarray,
        sqd: np.ndarray,
        eff: np.ndarray,
    ) -> None:
        # No update: each row's winner, its squared distance (eq. 1's sequential sum) and
        # the winner's efficacy.
        d = np.empty(wt.shape[1])
        for t in range(X.shape[0]):
            c = _distances(wt, y, X, t, d, False, 0.0, 0.0, 0.0, D)
            out[t] = c
            sqd[t] = d[c]
            eff[t] = y[c]

    winners.__qualname__ = f"winners_{name}"
    return cast(Callable[..., None], _jit(winners))
