"""Exact winners without learning, from a single-precision screen: eq. 1 only where it decides.

A scan's winner is the unit with the smallest eq. 1 sum ``d_j = sum_i (w_ji - x_i)^2`` summed
in double precision in the order ``i = 0, 1, ...`` (the bits :func:`habsom._kernels.step`
compares), ties to the lowest index. :func:`winners` finds that winner with most of the
arithmetic left to one BLAS float32 product per block of scans:

1. **Keys.** ``e_j = |w_j|^2 - 2 w_j.x``, which differs from the squared distance by ``|x|^2``,
   the same for every unit: ``[-2x, 1] @ [w; |w|^2]`` in single precision, :data:`BLOCK` scans
   at a time (eight lanes a vector instead of four, and BLAS's register-blocked product).
2. **Bound.** Rounding the inputs, the weights and ``|w_j|^2`` to single precision and summing
   the product's ``dim + 1`` terms (in any order, fused or not) cost at most ``(dim + 4) u`` of
   ``|w_j|^2 + 2 sum_i |w_ji x_i| <= (W + |x|)^2`` (``u = 2^-24``, ``W`` an upper bound on
   every ``|w_j|``, Cauchy-Schwarz), so every key is within ``B = (dim + 10) u (W + |x|)^2``
   (with a margin, plus ``2^-100`` for underflow while every value is within
   :data:`SCREEN_MAX`) of its exact value over the double-precision inputs. Eq. 1's double sums
   are within ``(dim + 3) 2^-53 (W + |x|)^2`` of the exact squared distances.
3. **Decide.** With ``T`` twice both bounds, a unit whose key lies more than ``T`` above the
   smallest key has a larger eq. 1 sum than the unit holding it, so the winner is among the
   units within ``T`` of the smallest key. When that is one unit, it is the winner; otherwise
   each of them is measured by eq. 1 and the lowest index among the exact minima wins. Either
   way the winner's own eq. 1 sum is computed: the caller gets the bits ``step`` would.

A scan with a value beyond :data:`SCREEN_MAX` in magnitude (single precision would overflow)
is measured by eq. 1 against every unit; a map with such a weight is not screened
(:func:`screen` returns ``None``). The smallest key is found as an integer minimum over the
keys' sign-folded bit patterns (IEEE floats order as those integers do), so it vectorises
without ``fastmath``; nothing here is computed with it. The product needs BLAS on one thread
per calling thread (:mod:`habsom._blas`); the decision kernel is specialised on the input
length and cached on disk like :mod:`habsom._kernels_learn`'s (it closes over ``D`` alone).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from habsom._kernels import eq1

__all__ = [
    "BLOCK",
    "MAX_DIM",
    "MAX_UNITS",
    "SCREEN_MAX",
    "Screen",
    "buffers",
    "keys",
    "screen",
    "winners",
]

#: Longest input screened.
MAX_DIM = 64
#: Largest map screened (the unit's index shares an integer with its key).
MAX_UNITS = 1 << 16
#: Largest magnitude of a weight or an input that the screen takes (``2^40``).
SCREEN_MAX = 2.0**40
#: Scans per product (measured: 4,096 beat 512 to 16,384 on one and two threads).
BLOCK = 4096

_U32 = 2.0**-24
_U64 = 2.0**-53
_I32_MAX = 2**31 - 1


class Screen(NamedTuple):
    """What :func:`winners` screens a map's units with (see :func:`screen`)."""

    weights: NDArray[np.float32]  # (dim + 1, units): the weights and |w_j|^2, in float32
    wnorm: float  # an upper bound on every |w_j|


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
    return Screen(np.ascontiguousarray(np.vstack([w32, k32[None]])), wnorm)


def winners(
    wt: NDArray[np.float64],
    y: NDArray[np.float64],
    sc: Screen,
    X: NDArray[np.float64],
    out: NDArray[np.int64],
    sqd: NDArray[np.float64],
    eff: NDArray[np.float64],
) -> int:
    """Each row's exact winner into ``out``, its eq. 1 sum into ``sqd``, its efficacy into
    ``eff``; returns how many rows needed eq. 1 for more than one unit.

    ``X`` (C-contiguous, finite) is screened :data:`BLOCK` rows at a time; the caller holds
    BLAS to one thread (:func:`habsom._blas.blas_threads`).
    """
    decide = _kernel(wt.shape[0])
    Xa, G = buffers(sc, len(X))
    undecided = 0
    with np.errstate(over="ignore", invalid="ignore"):  # rows beyond SCREEN_MAX: not used
        for lo in range(0, len(X), BLOCK):
            hi = min(lo + BLOCK, len(X))
            K = keys(sc, X[lo:hi], Xa, G)
            undecided += decide(wt, y, sc.wnorm, X[lo:hi], K, out[lo:hi], sqd[lo:hi], eff[lo:hi])
    return undecided


def buffers(sc: Screen, n: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Work arrays for :func:`keys` of up to ``min(BLOCK, n)`` rows at a time."""
    dim, units = sc.weights.shape[0] - 1, sc.weights.shape[1]
    Xa = np.empty((min(BLOCK, n), dim + 1), dtype=np.float32)
    Xa[:, dim] = 1.0
    return Xa, np.empty((len(Xa), units), dtype=np.float32)


def keys(
    sc: Screen, X: NDArray[np.float64], Xa: NDArray[np.float32], G: NDArray[np.float32]
) -> NDArray[np.float32]:
    """The keys ``|w_j|^2 - 2 w_j.x`` of the rows of ``X`` (at most ``len(Xa)``, from
    :func:`buffers`): one float32 product, written into ``G``; returns its first rows."""
    r, dim = X.shape
    np.multiply(X, -2.0, out=Xa[:r, :dim], casting="same_kind")
    np.matmul(Xa[:r], sc.weights, out=G[:r])
    return G[:r]


@njit(inline="always", nogil=True, error_model="numpy")
def _fold(b: int) -> int:
    """The sign-folded bit pattern of a float32: integers that order as the floats do."""
    return b ^ ((b >> 31) & _I32_MAX)


@functools.cache
def _kernel(dim: int) -> Callable[..., int]:
    return _make(dim)


def _make(D: int) -> Callable[..., int]:
    """The decision kernel for input length ``D``: a closure over ``D`` alone (numba's cache
    key)."""

    def decide(
        wt: np.ndarray,
        y: np.ndarray,
        wnorm: float,
        X: np.ndarray,
        G: np.ndarray,
        out: np.ndarray,
        sqd: np.ndarray,
        eff: np.ndarray,
    ) -> int:
        units = wt.shape[1]
        Gi = G.view(np.int32)
        lim = np.empty(1, dtype=np.float32)
        undecided = 0
        for t in range(X.shape[0]):
            x2 = 0.0
            xmax = 0.0
            for i in range(D):
                v = X[t, i]
                x2 += v * v
                xmax = max(xmax, abs(v))
            lo, hi = 0, units  # the units measured by eq. 1
            level = np.float32(np.inf)
            if xmax <= SCREEN_MAX:
                # The smallest key, and the lowest unit holding it, in one integer minimum.
                packed = 2**62
                for j in range(units):
                    packed = min(packed, (_fold(int(Gi[t, j])) << 17) | j)
                c = packed & 0x1FFFF
                xn = np.sqrt(x2) * (1.0 + 1e-6)
                big = (wnorm + xn) ** 2
                b = (D + 10) * _U32 * 1.001 * big + 2.0**-100
                top = float(G[t, c]) + 2.0 * b + 2.0 * (D + 3) * _U64 * big
                lim[0] = np.float32(top + abs(top) * 2.0**-23 + 2.0**-140)  # rounded up
                level = lim[0]
                count = 0
                for j in range(units):
                    count += G[t, j] <= level
                if count == 1:
                    lo, hi = c, c + 1
                else:
                    undecided += 1
            best = -1
            best_d = np.inf
            for j in range(lo, hi):
                if G[t, j] <= level or xmax > SCREEN_MAX:
                    s = eq1(wt, X, t, j, D)
                    if best < 0 or s < best_d:  # the lowest index among the exact minima
                        best_d = s
                        best = j
            out[t] = best
            sqd[t] = best_d
            eff[t] = y[best]
        return undecided

    decide.__qualname__ = f"screened_winners_dim{D}"
    return njit(cache=True, nogil=True, error_model="numpy")(decide)
