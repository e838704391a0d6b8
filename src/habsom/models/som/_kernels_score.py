"""Exact winners of many scans without learning, on every core.

Without learning every scan is independent: :func:`winners` finds each row's winner (the unit
:func:`habsom.models.som._kernels.step` would pick, ties to the lowest index) by one of three exact paths,
and splits a long log into contiguous parts scored at once on :func:`threads` threads.

* **Direct** (small maps with short inputs): the length-specialised kernel of
  :mod:`habsom.models.som._kernels_learn` sums eq. 1 unit by unit in the order ``i = 0, 1, ...``,
  vectorised across units. These are the bits ``step`` compares, so there is nothing to
  re-measure, and each row's squared winner distance comes for free.
* **Screened** (the same maps, long calls, inputs of at least :data:`SCREEN_MIN_DIM`):
  :mod:`habsom.models.som._kernels_screen` ranks the units by a single-precision BLAS product and a
  rigorous bound on its rounding, and sums eq. 1 only for the units the bound cannot separate
  and, when the caller needs the distances, for the winner: the same winners and the same sums
  as the direct kernel, faster. It checks the values as it converts them.
* **Matrix product** (larger maps or longer inputs, where a BLAS product is faster): the
  ranking ``|w_j|^2 - 2 w_j.x`` from one double-precision product per chunk, then the exact
  re-measurement of near ties by :func:`habsom.models.som._kernels.winners_from_products`.

BLAS is pinned to one thread around a small map's products (:mod:`habsom._blas`).

The parts run on plain threads started for the call and joined before it returns (the numba
kernels release the GIL): nothing is left running, so a process that forks afterwards, as a
process pool does, is safe, which numba's own parallel loops under OpenMP are not. The
threads only read the weights and write disjoint parts of the outputs.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from contextlib import nullcontext

import numpy as np
from numpy.typing import NDArray

from habsom._blas import SMALL_MAP, blas_threads
from habsom.models.som import _kernels as K
from habsom.models.som import _kernels_learn as KL
from habsom.models.som import _kernels_screen as KSc

__all__ = [
    "DIRECT_MAX_DIM",
    "DIRECT_MAX_WEIGHTS",
    "MIN_PARALLEL",
    "SCREEN_MIN_DIM",
    "SCREEN_MIN_ROWS",
    "THREADS_ENV",
    "threads",
    "uses_direct",
    "winners",
]

#: Longest input scored by the direct kernel (measured: beyond about 32 inputs a BLAS product
#: and the re-measurement of near ties is faster).
DIRECT_MAX_DIM = 32
#: Largest map (units x inputs) scored by the direct kernel (a 30x30 map of 16 inputs is).
DIRECT_MAX_WEIGHTS = 16_384
#: Fewer rows than this are scored on the calling thread alone (a thread costs ~0.1 ms).
MIN_PARALLEL = 16_384
#: Calls with at least this many rows, of inputs at least :data:`SCREEN_MIN_DIM` long, are
#: screened in single precision (:mod:`habsom.models.som._kernels_screen`): ``benchmarks/bench_screen.py``
#: measures both against the direct kernel (on short calls the screen's set-up costs more than
#: it saves, and on short inputs with few units the direct kernel is faster).
SCREEN_MIN_ROWS = 8192
SCREEN_MIN_DIM = 8
#: Environment variable that sets the number of threads (a positive integer).
THREADS_ENV = "HABSOM_THREADS"

_CHUNK = 1024
_EPS = float(np.finfo(np.float64).eps)


def threads() -> int:
    """Threads for scoring one long log: ``$HABSOM_THREADS``, else every core this process may use.

    Raises
    ------
    ValueError
        If ``HABSOM_THREADS`` is set to anything but a positive integer.
    """
    raw = os.environ.get(THREADS_ENV, "").strip()
    if raw:
        try:
            n = int(raw)
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(f"{THREADS_ENV} must be a positive integer, got {raw!r}")
        return n
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def uses_direct(dim: int, units: int) -> bool:
    """Whether a map of ``units`` units and ``dim`` inputs is scored by the direct kernel."""
    return dim <= min(DIRECT_MAX_DIM, KL.MAX_DIM) and dim * units <= DIRECT_MAX_WEIGHTS


def winners(
    wt: NDArray[np.float64],
    y: NDArray[np.float64],
    X: NDArray[np.float64],
    out: NDArray[np.int64],
    sqd: NDArray[np.float64],
    eff: NDArray[np.float64],
    *,
    limit: float | None = None,
    n_threads: int | None = None,
    distances: bool = True,
) -> tuple[int, bool]:
    """Each row's exact winner into ``out`` and its efficacy ``y[winner]`` into ``eff``.

    Parameters
    ----------
    wt : ndarray, shape (dim, units)
        The weights, one unit per column (C-contiguous).
    y : ndarray, shape (units,)
        The efficacies.
    X : ndarray, shape (n, dim)
        The scans (C-contiguous); finite unless ``limit`` is given.
    out : ndarray of int64, shape (n,)
        Receives each row's winner (row-major unit index).
    sqd : ndarray of float64, shape (n,)
        Receives each row's squared winner distance when the direct kernel is used (and,
        screened, with ``distances``).
    eff : ndarray of float64, shape (n,)
        Receives each row's winner's efficacy.
    limit : float, optional
        Check every value of ``X`` (each part its own rows, on its own thread): NaN,
        infinite or beyond ``limit`` in magnitude stops the call.
    n_threads : int, optional
        Threads to use; default :func:`threads`. Short logs use one.
    distances : bool, default=True
        Whether ``sqd`` is needed: without it, the screened path sums eq. 1 only where it
        decides a winner.

    Returns
    -------
    bad : int
        The first row with an invalid value (with ``limit``), else -1; the outputs are then
        undefined.
    filled : bool
        ``True`` if ``sqd`` holds ``sum_i (w_ci - x_i)^2`` (eq. 1's sum) for every row.
    """
    dim, units = wt.shape
    n = X.shape[0]
    direct = uses_direct(dim, units)
    bounds = _bounds(n, n_threads, direct=direct, pinned=wt.size <= SMALL_MAP)
    screen_it = direct and n >= SCREEN_MIN_ROWS and dim >= SCREEN_MIN_DIM
    sc = KSc.screen(wt) if screen_it else None
    if limit is not None and n and sc is None:  # the screen checks as it converts
        first = _first_invalid(X, limit, bounds)
        if first >= 0:
            return first, direct
    bad = [-1] * (len(bounds) - 1)
    part = _part(wt, y, X, (out, sqd, eff), bounds, bad, sc, limit=limit, distances=distances)
    with nullcontext() if direct and sc is None else blas_threads(n, wt.size):
        _run_parts(part, len(bounds) - 1)
    found = [b for b in bad if b >= 0]
    if found:
        return min(found), direct
    return -1, direct and (sc is None or distances)  # the screen sums eq. 1 where asked to


def _bounds(n: int, n_threads: int | None, *, direct: bool, pinned: bool) -> list[int]:
    """The rows each thread takes, ``bounds[i]:bounds[i + 1]``: short logs on one thread, a
    large map's products on one (they keep BLAS's own threads instead)."""
    k = threads() if n_threads is None else n_threads
    if k < 1:
        raise ValueError(f"n_threads must be at least 1, got {k}")
    if not direct and not pinned:
        k = 1
    k = max(1, min(k, n // (MIN_PARALLEL // 2))) if n >= MIN_PARALLEL else 1
    return [n * i // k for i in range(k + 1)]


def _first_invalid(X: NDArray[np.float64], limit: float, bounds: list[int]) -> int:
    """The first row of ``X`` holding NaN, an infinity or a value beyond ``limit``, else -1
    (each thread checks its own rows)."""
    dim = X.shape[1]
    bad = [-1] * (len(bounds) - 1)

    def check(i: int) -> None:
        lo, hi = bounds[i], bounds[i + 1]
        first = K.first_invalid(X[lo:hi].reshape(-1), limit)
        if first >= 0:
            bad[i] = lo + first // dim

    _run_parts(check, len(bad))
    found = [b for b in bad if b >= 0]
    return min(found) if found else -1


def _part(
    wt: NDArray[np.float64],
    y: NDArray[np.float64],
    X: NDArray[np.float64],
    outputs: tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]],
    bounds: list[int],
    bad: list[int],
    sc: KSc.Screen | None,
    *,
    limit: float | None,
    distances: bool,
) -> Callable[[int], None]:
    """What thread ``i`` runs on its rows: the screen (recording a bad row in ``bad[i]``),
    the direct kernel, or the matrix products of a long input."""
    out, sqd, eff = outputs
    dim = wt.shape[0]
    if sc is not None:
        screened = sc
        top = np.inf if limit is None else limit

        def screen_part(i: int) -> None:
            s = slice(bounds[i], bounds[i + 1])
            first, _ = KSc.winners(
                wt, y, screened, X[s], out[s], sqd[s], eff[s], limit=top, distances=distances
            )
            if first >= 0:
                bad[i] = bounds[i] + first

        return screen_part
    if uses_direct(*wt.shape):
        kern = KL.kernels(dim)
        assert kern is not None

        def direct_part(i: int) -> None:
            s = slice(bounds[i], bounds[i + 1])
            kern.winners(wt, y, X[s], out[s], sqd[s], eff[s])

        return direct_part
    w2 = np.einsum("ij,ij->j", wt, wt)
    w2max = float(w2.max())

    def product_part(i: int) -> None:
        for a in range(bounds[i], bounds[i + 1], _CHUNK):
            b = min(a + _CHUNK, bounds[i + 1])
            Xc = X[a:b]
            x2 = np.einsum("ij,ij->i", Xc, Xc)
            # Rounding bound of |w|^2 - 2 w.x for two units compared (generous factor).
            tol = 16.0 * (dim + 4) * _EPS * (w2max + x2) + 1e-300
            K.winners_from_products(wt, Xc, Xc @ wt, w2, tol, out[a:b])
            np.take(y, out[a:b], out=eff[a:b], mode="clip")  # winners are in range

    return product_part


def _run_parts(part: Callable[[int], None], k: int) -> None:
    """``part(i)`` for ``i`` in ``range(k)``, each on its own thread, the first on this one."""
    if k == 1:
        part(0)
        return
    errors: list[BaseException] = []

    def run(i: int) -> None:
        try:
            part(i)
        except BaseException as exc:  # re-raised on the calling thread
            errors.append(exc)

    pool = [threading.Thread(target=run, args=(i,), daemon=True) for i in range(1, k)]
    for t in pool:
        t.start()
    try:
        run(0)
    finally:
        for t in pool:
            t.join()
    if errors:
        raise errors[0]
