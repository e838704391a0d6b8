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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit

from habsom.core.params import Interval, Options, Param, Table, check
from habsom.core.protocol import NOVELTY_READOUTS, NoveltyReadout

__all__ = [
    "COMBINED",
    "EFFICACY",
    "MISMATCH",
    "READOUT_PARAMS",
    "ST_COUNT",
    "ST_SCALE",
    "ReadoutParams",
    "efficacy_novelty",
    "mismatch",
    "readout",
    "readout_many",
    "record_distance",
]

#: Readout codes, as the kernels see them.
EFFICACY = 0
MISMATCH = 1
COMBINED = 2
_CODES: dict[str, int] = {"efficacy": EFFICACY, "mismatch": MISMATCH, "combined": COMBINED}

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


@dataclass(frozen=True)
class ReadoutParams:
    """How a model turns its winner's match and habituation into a novelty.

    The one declared source of the readout defaults, shared by every model.

    Parameters
    ----------
    novelty : {"efficacy", "mismatch", "combined"}, default="efficacy"
        The readout (module docstring).
    scale : float or "auto", default="auto"
        Distance scale of the mismatch; ``"auto"`` learns it from the data.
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

    novelty: NoveltyReadout = "efficacy"
    scale: Scale = "auto"
    scale_quantile: float = 0.5
    scale_window: int = 1024
    scale_refresh: int = 1024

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

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """``(buf, st)`` of a model that has learned nothing (an empty ring when fixed)."""
        if self.auto:
            return np.zeros(int(self.scale_window)), np.array([np.nan, 0.0])
        return np.zeros(0), np.array([float(self.scale), 0.0])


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
