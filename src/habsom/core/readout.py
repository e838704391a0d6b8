"""The novelty readouts every model shares: one definition, compiled, called by each model.

A model finds the winner ``c`` of input ``x`` (its best-matching unit or node) and reads,
before any update, the winner's Euclidean distance ``delta = |x - w_c|`` and its efficacy
``y_c``. The readout turns them into the novelty:

``"efficacy"`` (the paper's)
    ``n = y_c``.
``"mismatch"``
    ``m = 1 - exp(-delta / scale)``: 0 for a perfect match, towards 1 for a poor one
    (``m = 0`` when ``delta = 0``, whatever the scale).
``"combined"``
    ``n = 1 - (1 - m) (1 - e)`` with ``e = clip((y_c - y_floor) / (y0 - y_floor), 0, 1)``
    and ``y_floor = y0 - 1/alpha``: the efficacy rescaled to ``[0, 1]`` (1 for a resting,
    un-habituated winner, 0 for a fully habituated one). High when the input is unmatched
    *or* its winner is not yet habituated; low only when both say "familiar".

``scale`` is a positive distance or ``"auto"``. With ``"auto"`` it is set from the data the
model has learned, without labels: every learning step records the winner's distance (before
the update) in a ring of the last ``scale_window`` distances, and the scale is the
nearest-rank ``scale_quantile`` quantile of the ring (the ``ceil(q m)``-th smallest of its
``m`` entries), recomputed after each of the first ``scale_refresh`` learning steps and then
after every ``scale_refresh``-th. Non-learning steps change nothing. Before the first learning
step the scale is unknown and the mismatch is 1: nothing has been learned, so nothing matches.

The state of an automatic scale is the ring ``buf`` and the pair ``st = [scale, count]``
(``count`` distances recorded so far; ``scale`` NaN while unknown). Everything here is a
compiled function of plain numbers and arrays so that the models' kernels call the same code
in ``step`` and in ``process``, which therefore agree bit for bit.

The range-aware readouts
------------------------
The inputs are inverted, normalised ranges (1: an echo at the sensor, 0: far or none), so
an obstacle that appears in front of a sensor raises its input and one that goes away
lowers it. Per input ``k`` the residual of the scan to its winner ``r_k = x_k - w_ck``
(read before any update) splits into a *nearer* part ``max(r_k, 0)`` and a *farther* part
``max(-r_k, 0)``, each divided by the input's scale ``s_k``, and summed per side in the
order ``k = 0, 1, ..., N-1``::

    A_near = sum_k max(r_k, 0) / s_k / N        A_far = sum_k max(-r_k, 0) / s_k / N

``"nearer"`` reads ``A = A_near``, ``"farther"`` ``A = A_far``, ``"range"``
``A = max(A_near, A_far)`` (the side the change is on: noise on the inputs that did not
change splits between the two sides, a change does not), each as ``m = A / (1 + A)`` (0 for
a perfect match, 1/2 where the scaled parts average 1, never saturating to a tie), and
``"range-combined"`` ``1 - (1 - m)(1 - e)`` with the habituation ``e`` of ``"combined"``.

The per-input scale is learned without labels, like the mismatch's: with ``scale="auto"``
every learning step records ``|r_k|`` of every input in a ring of the last
``scale_window`` steps, and on the mismatch's schedule ``q_k`` is the nearest-rank
``scale_quantile`` quantile of input ``k``'s column and ``s_k = max(q_k, mean_j q_j)``: an
input that is noisier than the average counts in units of its own noise, a quieter one
(a sonar that never echoes, whose residual is nearly nothing) in units of the average,
so that its smallest change is not magnified without bound. A fixed ``scale`` is every
input's scale. An automatic scale starts at 0; while a scale is not positive (nothing
learned yet, or every residual recorded was zero), a non-zero part reads ``m = 1``.

The state of the per-input scale is one flat array ``rs`` (:func:`residual_state_size`):
``rs[0]`` the count of steps recorded, ``rs[1 : 1 + N]`` the scales, then the ring, one
row of ``N`` residuals per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit

from habsom.core.inputs import INPUT_LIMIT
from habsom.core.params import Interval, Options, Param, Table, check
from habsom.core.protocol import NOVELTY_READOUTS, NoveltyReadout

__all__ = [
    "COMBINED",
    "EFFICACY",
    "FARTHER",
    "MISMATCH",
    "NEARER",
    "RANGE",
    "RANGE_COMBINED",
    "READOUT_PARAMS",
    "ST_COUNT",
    "ST_SCALE",
    "ReadoutFields",
    "ReadoutParams",
    "efficacy_novelty",
    "initial_residual_state",
    "is_range",
    "mismatch",
    "range_batch",
    "range_many",
    "range_novelty",
    "range_read",
    "range_sides",
    "readout",
    "readout_many",
    "record_distance",
    "record_residuals",
    "residual_arrays",
    "residual_scales",
    "residual_state_from",
    "residual_state_size",
]

#: Readout codes, as the kernels see them.
EFFICACY = 0
MISMATCH = 1
COMBINED = 2
NEARER = 3
FARTHER = 4
RANGE = 5
RANGE_COMBINED = 6
_CODES: dict[str, int] = {
    "efficacy": EFFICACY,
    "mismatch": MISMATCH,
    "combined": COMBINED,
    "nearer": NEARER,
    "farther": FARTHER,
    "range": RANGE,
    "range-combined": RANGE_COMBINED,
}

#: Indices into the automatic scale's state ``st``.
ST_SCALE = 0
ST_COUNT = 1

Scale = float | Literal["auto"]


#: The readout's parameters, which every model takes (defaults: :class:`ReadoutParams`).
READOUT_PARAMS: Table = (
    Param("novelty", "the readout (efficacy: the paper's)", (Options(NOVELTY_READOUTS),)),
    Param(
        "scale",
        "distance scale of the mismatch ('auto': learned from the data)",
        (Interval(float, 0, None, "neither"), Options(("auto",))),
    ),
    Param(
        "scale_quantile",
        "quantile of recent winner distances an automatic scale takes",
        (Interval(float, 0, 1, "right"),),
    ),
    Param(
        "scale_window",
        "learning steps an automatic scale remembers",
        (Interval(int, 1, 10**7),),
    ),
    Param(
        "scale_refresh",
        "an automatic scale is recomputed every this many learning steps",
        (Interval(int, 1, 10**7),),
    ),
)


@dataclass(frozen=True, kw_only=True)
class ReadoutFields:
    """The readout's parameters as fields, with their defaults (see :class:`ReadoutParams`
    for their meaning): the base of :class:`ReadoutParams` and of every model's parameter
    record, so that each default is declared once."""

    novelty: NoveltyReadout = "efficacy"
    scale: Scale = "auto"
    scale_quantile: float = 0.5
    scale_window: int = 1024
    scale_refresh: int = 1024


@dataclass(frozen=True)
class ReadoutParams(ReadoutFields):
    """How a model turns its winner's match and habituation into a novelty.

    The one declared source of the readout defaults (the fields of
    :class:`ReadoutFields`), shared by every model.

    Parameters
    ----------
    novelty : {"efficacy", "mismatch", "combined", "nearer", "farther", "range", \
"range-combined"}, default="efficacy"
        The readout (module docstring).
    scale : float or "auto", default="auto"
        Distance scale of the mismatch (and every input's scale of the range readouts);
        ``"auto"`` learns it from the data.
    scale_quantile : float, default=0.5
        Quantile of recent winner distances that an automatic scale takes (0.5: the
        median, the most robust), in ``(0, 1]``.
    scale_window : int, default=1024
        Learning steps whose winner distances an automatic scale remembers.
    scale_refresh : int, default=1024
        An automatic scale is recomputed every ``scale_refresh`` learning steps (and after
        each of the first ``scale_refresh``). A selection over the ring costs about ten
        learning steps of a 10 x 10 map, so the default refreshes once a window (powers of two
        spare the ring a division per step).
    """

    def __post_init__(self) -> None:
        check(self, READOUT_PARAMS)

    @property
    def code(self) -> int:
        """The readout's code for the kernels."""
        return _CODES[self.novelty]

    @property
    def auto(self) -> bool:
        """Whether the scale is learned from the data."""
        return self.scale == "auto"

    @property
    def ranged(self) -> bool:
        """Whether the readout is a range-aware one (it keeps a per-input scale)."""
        return self.code >= NEARER

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """``(buf, st)`` of a model that has learned nothing (an empty ring when fixed)."""
        if self.auto:
            return np.zeros(int(self.scale_window)), np.array([np.nan, 0.0])
        return np.zeros(0), np.array([float(self.scale), 0.0])


def residual_state_size(params: ReadoutParams, dim: int) -> int:
    """Length of the per-input scale's state ``rs`` (module docstring): 0 unless the readout
    is a range readout; the count and ``dim`` scales, and with ``scale="auto"`` the ring of
    ``scale_window`` rows of ``dim``."""
    if not params.ranged:
        return 0
    return 1 + dim + (int(params.scale_window) * dim if params.auto else 0)


def initial_residual_state(params: ReadoutParams, dim: int) -> np.ndarray:
    """``rs`` of a model that has learned nothing: scales 0 (none learned), or the fixed one."""
    rs = np.zeros(residual_state_size(params, dim))
    if rs.size and not params.auto:
        rs[1 : 1 + dim] = float(params.scale)
    return rs


def residual_scales(rs: np.ndarray, dim: int) -> np.ndarray | None:
    """A copy of the per-input scales in ``rs``; ``None`` for a readout without them."""
    return rs[1 : 1 + dim].copy() if rs.size else None


def residual_arrays(rs: np.ndarray, dim: int) -> dict[str, np.ndarray]:
    """The state file's arrays of an automatic per-input scale: ``residual_scale`` ``(dim,)``
    and ``residual_ring`` ``(window, dim)`` (copies)."""
    return {
        "residual_scale": rs[1 : 1 + dim].copy(),
        "residual_ring": rs[1 + dim :].reshape(-1, dim).copy(),
    }


def residual_state_from(count: int, scale: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """``rs`` from a state file's count, scales ``(dim,)`` and ring ``(window, dim)`` (float64,
    shapes checked by the caller), or a ``ValueError`` naming the problem: residuals and
    scales finite and non-negative, the scales 0 before anything was recorded."""
    for name, a in (("residual_ring", ring), ("residual_scale", scale)):
        if not ((a >= 0) & (a <= INPUT_LIMIT)).all():
            raise ValueError(f"{name} must hold numbers in [0, {INPUT_LIMIT:g}]")
    if count == 0 and scale.any():
        raise ValueError("residual_scale must be 0 before any residual is recorded")
    return np.concatenate([[float(count)], scale, ring.reshape(-1)])


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def mismatch(delta: float, scale: float) -> float:
    """``1 - exp(-delta / scale)``; 0 for ``delta == 0``; 1 while the scale is unknown (NaN)."""
    if delta == 0.0:
        return 0.0
    if scale != scale:
        return 1.0
    return 1.0 - math.exp(-delta / scale)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def efficacy_novelty(y: float, y0: float, floor: float) -> float:
    """The efficacy rescaled to ``[0, 1]``: ``clip((y - floor) / (y0 - floor), 0, 1)``."""
    e = (y - floor) / (y0 - floor)
    if e < 0.0:
        return 0.0
    if e > 1.0:
        return 1.0
    return e


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def readout(code: int, delta: float, y: float, y0: float, floor: float, scale: float) -> float:
    """The novelty of one input under readout ``code`` (see the module docstring)."""
    if code == EFFICACY:
        return y
    m = mismatch(delta, scale)
    if code == MISMATCH:
        return m
    return 1.0 - (1.0 - m) * (1.0 - efficacy_novelty(y, y0, floor))


@njit(cache=True, nogil=True, error_model="numpy")
def readout_many(
    code: int,
    delta: np.ndarray,
    y: np.ndarray,
    y0: float,
    floor: float,
    scale: float,
    out: np.ndarray,
) -> None:
    """:func:`readout` of every entry (a non-learning batch: one scale for all)."""
    for t in range(delta.shape[0]):
        out[t] = readout(code, delta[t], y[t], y0, floor, scale)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _mod(n: int, m: int) -> int:
    """``n % m`` for ``n >= 0``, a mask when ``m`` is a power of two (no division)."""
    if m & (m - 1) == 0:
        return n & (m - 1)
    return n % m


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def record_distance(
    buf: np.ndarray, st: np.ndarray, delta: float, quantile: float, refresh: int
) -> None:
    """Record one learning step's winner distance in the ring ``buf``; recompute the scale
    ``st[ST_SCALE]`` after each of the first ``refresh`` and then every ``refresh``-th."""
    window = buf.shape[0]
    n = int(st[ST_COUNT])
    buf[_mod(n, window)] = delta
    n += 1
    st[ST_COUNT] = n
    if n <= refresh or _mod(n, refresh) == 0:
        m = min(n, window)
        k = math.ceil(quantile * m) - 1
        k = min(max(k, 0), m - 1)
        st[ST_SCALE] = np.partition(buf[:m], k)[k]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def is_range(code: int) -> bool:
    """Whether readout ``code`` is a range-aware one."""
    return code >= NEARER


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def range_sides(
    X: np.ndarray, t: int, wt: np.ndarray, c: int, scale: np.ndarray, n_in: int
) -> tuple[float, float]:
    """``(sum_k max(r_k, 0) / s_k, sum_k max(-r_k, 0) / s_k)`` with ``r_k = X[t, k] - wt[k, c]``,
    in the order ``k = 0, 1, ...``; a non-zero part over a scale that is not positive (none
    learned yet) makes its side infinite."""
    near = 0.0
    far = 0.0
    for k in range(n_in):
        r = X[t, k] - wt[k, c]
        a = _scaled(r, scale[k])
        # Selects, not branches (which side a residual falls on is a coin toss); adding 0.0
        # leaves a sum of non-negative parts as it was.
        near += a if r > 0.0 else 0.0
        far += a if r < 0.0 else 0.0
    return near, far


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _scaled(r: float, s: float) -> float:
    """``|r| / s``; for a scale that is not positive, infinite unless ``r`` is 0."""
    a = abs(r)
    if s > 0.0:  # always, once a scale is learned: a branch the processor predicts
        return a / s
    return math.inf if a > 0.0 else 0.0


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def range_novelty(
    code: int, near: float, far: float, n_in: int, y: float, y0: float, floor: float
) -> float:
    """The novelty of range readout ``code`` from the sums of :func:`range_sides`."""
    if code == NEARER:
        a = near / n_in
    elif code == FARTHER:
        a = far / n_in
    else:
        a = max(near, far) / n_in
    m = 1.0 if a == math.inf else a / (1.0 + a)
    if code == RANGE_COMBINED:
        return 1.0 - (1.0 - m) * (1.0 - efficacy_novelty(y, y0, floor))
    return m


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def range_read(
    code: int,
    X: np.ndarray,
    t: int,
    wt: np.ndarray,
    c: int,
    rs: np.ndarray,
    y: float,
    y0: float,
    floor: float,
) -> float:
    """Range readout ``code`` of row ``t`` of ``X`` against unit ``c`` of ``wt`` (efficacy
    ``y``), with the scales of the per-input scale's state ``rs``."""
    n_in = X.shape[1]
    near, far = range_sides(X, t, wt, c, rs[1 : 1 + n_in], n_in)
    out: float = range_novelty(code, near, far, n_in, y, y0, floor)
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def range_many(
    code: int,
    X: np.ndarray,
    wt: np.ndarray,
    winners: np.ndarray,
    y: np.ndarray,
    y0: float,
    floor: float,
    rs: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`range_read` of every row of ``X`` against its winner (a non-learning batch:
    one set of scales for all; ``y``: each row's winner's efficacy)."""
    for t in range(X.shape[0]):
        out[t] = range_read(code, X, t, wt, winners[t], rs, y[t], y0, floor)


@njit(cache=True, nogil=True, error_model="numpy")
def range_batch(
    code: int,
    R: np.ndarray,
    y: np.ndarray,
    y0: float,
    floor: float,
    rs: np.ndarray,
    auto: bool,
    quantile: float,
    refresh: int,
    out: np.ndarray,
) -> None:
    """The range readout of a learnt batch from its residuals ``R[t, k] = x_tk - w_ck`` (each
    row's, before its update), in order: row ``t``'s novelty with the scales as they were
    before it, then, with an automatic scale, its residuals recorded
    (:func:`record_residuals`): the numbers of :func:`range_read` and :func:`record_residuals`
    step by step, bit for bit, computed after the learning loop so that the loop stays free
    of calls."""
    n_in = R.shape[1]
    zero = np.zeros((n_in, 1))  # x - 0.0 is x: the residuals read as scans against zeros
    for t in range(R.shape[0]):
        out[t] = range_read(code, R, t, zero, 0, rs, y[t], y0, floor)
        if auto:
            record_residuals(rs, R, t, zero, 0, n_in, quantile, refresh)


@njit(cache=True, nogil=True, error_model="numpy")
def _select(a: np.ndarray, k: int) -> float:
    """The ``k``-th smallest (0-based) of ``a``, which holds no NaN, rearranging ``a`` in place
    (quickselect, Hoare's partition about a median of three): the same value as
    ``np.partition(a, k)[k]``, a few times faster than numba's."""
    lo = 0
    hi = a.shape[0] - 1
    while hi > lo:
        mid = (lo + hi) >> 1
        if a[mid] < a[lo]:
            a[mid], a[lo] = a[lo], a[mid]
        if a[hi] < a[lo]:
            a[hi], a[lo] = a[lo], a[hi]
        if a[hi] < a[mid]:
            a[hi], a[mid] = a[mid], a[hi]
        pivot = a[mid]
        i = lo
        j = hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while a[j] > pivot:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            break
    return float(a[k])


@njit(cache=True, nogil=True, error_model="numpy")
def _refresh_scales(rs: np.ndarray, n_in: int, m: int, quantile: float) -> None:
    """Every input's scale from the first ``m`` rows of the ring (module docstring)."""
    k = math.ceil(quantile * m) - 1
    k = min(max(k, 0), m - 1)
    col = np.empty(m)
    ring = rs[1 + n_in :]
    total = 0.0
    for i in range(n_in):
        for j in range(m):
            col[j] = ring[j * n_in + i]
        q = _select(col, k)
        rs[1 + i] = q
        total += q
    mean = total / n_in
    for i in range(n_in):
        rs[1 + i] = max(rs[1 + i], mean)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def record_residuals(
    rs: np.ndarray,
    X: np.ndarray,
    t: int,
    wt: np.ndarray,
    c: int,
    n_in: int,
    quantile: float,
    refresh: int,
) -> None:
    """Record one learning step's ``|X[t, k] - wt[k, c]|`` in the ring of ``rs``; recompute the
    scales after each of the first ``refresh`` steps and then every ``refresh``-th."""
    window = (rs.shape[0] - 1 - n_in) // n_in
    n = int(rs[0])
    base = 1 + n_in + _mod(n, window) * n_in
    for k in range(n_in):
        rs[base + k] = abs(X[t, k] - wt[k, c])
    n += 1
    rs[0] = n
    if n <= refresh or _mod(n, refresh) == 0:
        _refresh_scales(rs, n_in, min(n, window), quantile)
