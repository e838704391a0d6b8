"""Exact winners without learning, from a single-precision screen: eq. 1 only where it decides.

A scan's winner is the unit with the smallest eq. 1 sum ``d_j = sum_i (w_ji - x_i)^2`` summed
in double precision in the order ``i = 0, 1, ...`` (the bits :func:`habsom.models.som._kernels.step`
compares), ties to the lowest index. :func:`winners` finds that winner with most of the
arithmetic left to one BLAS float32 product per block of scans:

1. **Keys.** ``e_j = |x|^2 - 2 w_j.x + |w_j|^2``, the squared distance written as a product,
   ``[-2x, 1, |x|^2] @ [w; |w|^2; 1]`` in single precision, :data:`BLOCK` scans at a time
   (eight lanes a vector instead of four, and BLAS's register-blocked product). The same pass
   over the scans that writes ``[-2x, 1, |x|^2]`` checks every value against the caller's limit.
2. **Bound.** Rounding the inputs, the weights, ``|w_j|^2`` and ``|x|^2`` to single precision
   and summing the product's ``dim + 2`` terms (in any order, fused or not) cost at most
   ``(dim + 4) u`` of ``|w_j|^2 + 2 sum_i |w_ji x_i| + |x|^2 <= (W + |x|)^2`` (``u = 2^-24``,
   ``W`` an upper bound on every ``|w_j|``, Cauchy-Schwarz), so every key is within
   ``B = (dim + 10) u (W + |x|)^2`` (with a margin, plus ``2^-100`` for underflow while every
   value is within :data:`SCREEN_MAX`) of its exact value over the double-precision inputs.
   Eq. 1's double sums are within ``(dim + 3) 2^-53 (W + |x|)^2`` of the exact squared
   distances.
3. **Decide.** Any unit's key ``e_a`` can anchor a band: with ``T`` twice both bounds, a unit
   whose key lies more than ``T`` above ``e_a`` has a larger eq. 1 sum than the unit holding
   the smallest key, so the winner is among the units within ``T`` of ``e_a``. When that is one
   unit, it is the winner; otherwise each of them is measured by eq. 1 and the lowest index
   among the exact minima wins. The anchor is the key with the smallest bit pattern once the
   unit's index replaces the pattern's low bits: the smallest key up to those bits when no key
   is negative (non-negative floats order as their patterns), a key near zero when rounding
   made some negative. That is one integer minimum over the row and one count of the units
   in its band, both vectorised, two rows at a time; the bits given to the index cost only
   width of the band, never exactness. With ``distances`` the winner's own eq. 1 sum is
   computed too: the caller gets the bits ``step`` would.

A scan with a value beyond :data:`SCREEN_MAX` in magnitude (single precision would overflow)
is measured by eq. 1 against every unit; a map with such a weight is not screened
(:func:`screen` returns ``None``). The product needs BLAS on one thread per calling thread
(:mod:`habsom._blas`); the kernels are specialised on the input length and cached on disk like
:mod:`habsom.models.som._kernels_learn`'s (they close over ``D`` alone).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple, cast

import numpy as np
from numba import njit
from numpy.typing import NDArray

from habsom.models.som._kernels import eq1

__all__ = [
    "BLOCK",
    "MAX_DIM",
    "MAX_UNITS",
    "SCREEN_MAX",
    "Screen",
    "Work",
    "buffers",
    "keys",
    "screen",
    "winners",
]

#: Longest input screened.
MAX_DIM = 64
#: Largest map screened (the winner's index is summed in 32-bit integers).
MAX_UNITS = 1 << 16
#: Largest magnitude of a weight or an input that the screen takes (``2^40``).
SCREEN_MAX = 2.0**40
#: Scans per product (``benchmarks/bench_screen.py`` times 1,024 to 16,384).
BLOCK = 4096

_U32 = 2.0**-24
_U64 = 2.0**-53


class Screen(NamedTuple):
    """What :func:`winners` screens a map's units with (see :func:`screen`)."""

    weights: NDArray[np.float32]  # (dim + 2, units): the weights, |w_j|^2 and ones, in float32
    wnorm: float  # an upper bound on every |w_j|


class Work(NamedTuple):
    """Work arrays of :func:`keys` for up to ``len(inputs)`` rows at a time (see :func:`buffers`)."""

    inputs: NDArray[np.float32]  # (rows, dim + 2): -2x, 1 and |x|^2 in float32
    keys: NDArray[np.float32]  # (rows, units)
    slack: NDArray[np.float64]  # (rows,): T, the width of each row's undecided band
    xmax: NDArray[np.float64]  # (rows,): the largest magnitude in each row


def screen(wt: NDArray[np.float64]) -> Screen | None:
    """The screen of a map with finite weights ``wt`` (shape ``(dim, units)``); ``None`` when
    the map is outside what the screen takes (too long an input, too many units, or a weight
    beyond :data:`SCREEN_MAX`)."""
    dim, units = wt.shape
    if not (1 <= dim <= MAX_DIM and 1 <= units <= MAX_UNITS):
        return None
    if float(np.abs(wt).max()) > SCREEN_MAX:
        return None
    w32 = wt.astype(np.float32)
    w64 = w32.astype(np.float64)  # float32 values: their squares are exact in float64
    k32 = np.einsum("ij,ij->j", w64, w64).astype(np.float32)
    wnorm = float(np.sqrt(np.einsum("ij,ij->j", wt, wt).max())) * (1.0 + 1e-6)
    ones = np.ones((1, units), dtype=np.float32)
    return Screen(np.ascontiguousarray(np.vstack([w32, k32[None], ones])), wnorm)


def winners(
    wt: NDArray[np.float64],
    y: NDArray[np.float64],
    sc: Screen,
    X: NDArray[np.float64],
    out: NDArray[np.int64],
    sqd: NDArray[np.float64],
    eff: NDArray[np.float64],
    *,
    limit: float = np.inf,
    distances: bool = True,
) -> tuple[int, int]:
    """Each row's exact winner into ``out``, its efficacy into ``eff`` and, with
    ``distances``, its eq. 1 sum into ``sqd`` (else ``sqd`` is left as it is for rows the
    screen decides).

    ``X`` (C-contiguous) is screened :data:`BLOCK` rows at a time; the caller holds BLAS to
    one thread (:func:`habsom._blas.blas_threads`).

    Returns
    -------
    bad : int
        The first row with a value that is NaN or beyond ``limit`` in magnitude, else -1; the
        outputs are then written only for some of the rows before it.
    undecided : int
        How many rows needed eq. 1 for more than one unit.
    """
    decide = _kernels(wt.shape[0])[1]
    work = buffers(sc, len(X))
    undecided = 0
    with np.errstate(over="ignore", invalid="ignore"):  # rows beyond SCREEN_MAX: not used
        for lo in range(0, len(X), BLOCK):
            hi = min(lo + BLOCK, len(X))
            bad = keys(sc, X[lo:hi], work, limit)
            if bad >= 0:
                return lo + bad, undecided
            undecided += decide(
                wt, y, X[lo:hi], work.keys, work.slack, work.xmax,
                out[lo:hi], sqd[lo:hi], eff[lo:hi], distances,
            )  # fmt: skip
    return -1, undecided


def buffers(sc: Screen, n: int) -> Work:
    """Work arrays for :func:`keys` of up to ``min(BLOCK, n)`` rows at a time."""
    dim, units = sc.weights.shape[0] - 2, sc.weights.shape[1]
    rows = min(BLOCK, n)
    inputs = np.empty((rows, dim + 2), dtype=np.float32)
    inputs[:, dim] = 1.0
    keys = np.empty((rows, units), dtype=np.float32)
    return Work(inputs, keys, np.empty(rows), np.empty(rows))


def keys(sc: Screen, X: NDArray[np.float64], work: Work, limit: float = np.inf) -> int:
    """The keys of the rows of ``X`` (at most ``len(work.inputs)``) into ``work``: each row's
    values checked against ``limit``, its band and largest magnitude, then one float32 product.

    Returns the first row with a NaN or a value beyond ``limit`` in magnitude (nothing is
    multiplied then), else -1.
    """
    r = len(X)
    if r > len(work.inputs) or X.shape[1] != work.inputs.shape[1] - 2:
        raise ValueError(f"{X.shape} rows do not fit work arrays of {work.inputs.shape}")
    bad = _kernels(X.shape[1])[0](X, sc.wnorm, limit, work.inputs, work.slack, work.xmax)
    if bad < 0:
        np.matmul(work.inputs[:r], sc.weights, out=work.keys[:r])
    return int(bad)


@njit(cache=True, inline="always", nogil=True, error_model="numpy")
def _level(key: float, slack: float) -> np.float32:
    """The top of a row's band, ``key + slack`` rounded up to single precision."""
    top = float(key) + slack
    return np.float32(top + abs(top) * 2.0**-23 + 2.0**-140)


@njit(cache=True, nogil=True, error_model="numpy")
def _measure(
    wt: np.ndarray,
    y: np.ndarray,
    X: np.ndarray,
    G: np.ndarray,
    t: int,
    count: int,
    level: np.float32,
    xmax: np.ndarray,
    out: np.ndarray,
    sqd: np.ndarray,
    eff: np.ndarray,
) -> int:
    """Row ``t``'s winner by eq. 1 over the units in its band (every unit if the row was not
    screened), the lowest index among the exact minima; returns 1 if the row was screened."""
    screened = xmax[t] <= SCREEN_MAX
    every = not screened or count == 0  # count is 0 only if a key is NaN
    best = -1
    best_d = np.inf
    for j in range(wt.shape[1]):
        if every or G[t, j] <= level:
            s = eq1(wt, X, t, j, wt.shape[0])
            if best < 0 or s < best_d:
                best_d = s
                best = j
    out[t] = best
    sqd[t] = best_d
    eff[t] = y[best]
    return 1 if screened else 0


@functools.cache
def _kernels(dim: int) -> tuple[Callable[..., int], Callable[..., int]]:
    return _make(dim)


_jit = njit(cache=True, nogil=True, error_model="numpy")


def _make(D: int) -> tuple[Callable[..., int], Callable[..., int]]:
    """The two kernels for input length ``D``, each from a factory of its own: closures over
    ``D`` alone (numba's cache key)."""
    return _make_prepare(D), _make_decide(D)


def _make_prepare(D: int) -> Callable[..., int]:
    """The kernel of :func:`keys` for input length ``D``: each row's check against the limit,
    its float32 ``[-2x, 1, |x|^2]``, its band and its largest magnitude."""

    D4 = D - D % 4

    def prepare(
        X: np.ndarray,
        wnorm: float,
        limit: float,
        inputs: np.ndarray,
        slack: np.ndarray,
        xmax: np.ndarray,
    ) -> int:
        r = X.shape[0]
        bad = 0
        for t in range(r):  # four partial sums: |x|^2 serves the bound, in any order
            s0, s1, s2, s3 = 0.0, 0.0, 0.0, 0.0
            m0, m1 = 0.0, 0.0
            for i in range(0, D4, 4):
                a, b, c, d = X[t, i], X[t, i + 1], X[t, i + 2], X[t, i + 3]
                s0 += a * a
                s1 += b * b
                s2 += c * c
                s3 += d * d
                m0 = max(m0, max(abs(a), abs(b)))
                m1 = max(m1, max(abs(c), abs(d)))
                inputs[t, i] = np.float32(-2.0 * a)
                inputs[t, i + 1] = np.float32(-2.0 * b)
                inputs[t, i + 2] = np.float32(-2.0 * c)
                inputs[t, i + 3] = np.float32(-2.0 * d)
            for i in range(D4, D):
                a = X[t, i]
                s0 += a * a
                m0 = max(m0, abs(a))
                inputs[t, i] = np.float32(-2.0 * a)
            x2 = (s0 + s1) + (s2 + s3)  # NaN if a value is
            top = max(m0, m1)
            bad += not (top <= limit and x2 == x2)
            slack[t] = x2
            xmax[t] = top
        if bad:
            for t in range(r):
                if not (xmax[t] <= limit and slack[t] == slack[t]):
                    return t
        for t in range(r):
            inputs[t, D + 1] = np.float32(slack[t])
        for t in range(r):  # across rows, so that it vectorises
            big = wnorm + np.sqrt(slack[t]) * (1.0 + 1e-6)
            big *= big
            slack[t] = (
                2.0 * ((D + 10) * _U32 * 1.001 * big + 2.0**-100) + 2.0 * (D + 3) * _U64 * big
            )
        return -1

    prepare.__qualname__ = f"screen_inputs_dim{D}"
    return cast(Callable[..., int], _jit(prepare))


def _make_decide(D: int) -> Callable[..., int]:
    """The kernel of :func:`winners` for input length ``D``: each row's winner from its keys
    (eq. 1 where its band holds more than one unit); returns how many screened rows needed eq. 1
    for more than one unit."""

    def decide(
        wt: np.ndarray,
        y: np.ndarray,
        X: np.ndarray,
        G: np.ndarray,
        slack: np.ndarray,
        xmax: np.ndarray,
        out: np.ndarray,
        sqd: np.ndarray,
        eff: np.ndarray,
        distances: bool,
    ) -> int:
        units = wt.shape[1]
        r = X.shape[0]
        Gi = G.view(np.int32)
        low = np.int32(1)  # the low bits of a key's pattern that hold its unit
        while low < units:
            low = np.int32(low << 1)
        high = np.int32(-low)
        undecided = 0
        for a in range(0, r, 2):  # two rows at a time: two independent chains of work
            b = min(a + 1, r - 1)
            # The smallest pattern of each row (a key), its unit in the low bits.
            ma = np.int32(Gi[a, 0] & high)
            mb = np.int32(Gi[b, 0] & high)
            for j in range(1, units):
                u = np.int32(j)
                va = np.int32((Gi[a, j] & high) | u)
                vb = np.int32((Gi[b, j] & high) | u)
                ma = va if va < ma else ma
                mb = vb if vb < mb else mb
            ca = int(ma & (low - 1))
            cb = int(mb & (low - 1))
            la = _level(G[a, ca], slack[a])
            lb = _level(G[b, cb], slack[b])
            na = np.int32(0)  # the units within each band: 32-bit sums, so that they vectorise
            nb = np.int32(0)
            for j in range(units):
                na = np.int32(na + np.int32(G[a, j] <= la))
                nb = np.int32(nb + np.int32(G[b, j] <= lb))
            # Each row's outcome inline: a call with arrays costs more than the row's work.
            for t, c, count, level in ((a, ca, na, la), (b, cb, nb, lb)):
                if count == 1 and xmax[t] <= SCREEN_MAX:  # unit c alone in its band
                    out[t] = c
                    eff[t] = y[c]
                    if distances:
                        sqd[t] = eq1(wt, X, t, c, D)
                else:
                    undecided += _measure(wt, y, X, G, t, int(count), level, xmax, out, sqd, eff)
                if b == a:  # an odd row count's last row: once
                    break
        return undecided

    decide.__qualname__ = f"screened_winners_dim{D}"
    return cast(Callable[..., int], _jit(decide))
