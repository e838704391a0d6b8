"""Broken time in a log: counted as it is read, said in one warning line per kind.

Real logs have times that a robot's clock or a logger broke: steps backwards, runs of equal
times (a clock that stopped, a driver that stamps with a coarse clock), the jump of a
wrapped counter (a CARMEN log whose times run from -0.45 s to 4.29e9 s: 32-bit seconds read
once signed and once unsigned), and, in text logs, times that are not numbers. Every reader
passes its times through one :class:`TimeCheck` (the whole-log readers through
:func:`habsom.io.read_log`, the streams through :func:`habsom.io.stream.iter_scans` and
:func:`habsom.io.csvlog.iter_blocks`), which counts them with flat memory and issues one
:class:`~habsom.errors.TimeWarning` per kind found.

The kinds, over the steps ``dt`` between consecutive scans:

- ``wrapped``: ``|dt|`` within 1% of a 32-bit counter's period (``2**31`` or ``2**32`` seconds,
  milliseconds or microseconds), either way;
- ``backwards``: ``dt < 0``, not a wrap;
- ``constant``: ``dt == 0`` in a run of at least :data:`REPEAT_RUN` scans with one time
  (all the scans of a log at one time included); shorter repeats (two scans stamped alike)
  are common and not reported;
- ``non-finite``: a time that is NaN or infinite, as a reader found it (the reader has
  already given the scan a time: see :func:`fill_non_finite`).

The times are kept as they are (see ``docs/io.md``): the scores do not depend on them, and
what does (a plot's time axis, a rate measured from the steps) checks :attr:`TimeCheck.clean`
or uses the median step, which a few broken steps do not move.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from habsom.errors import TimeWarning

__all__ = [
    "KINDS",
    "REPEAT_RUN",
    "WRAP_PERIODS_NS",
    "TimeCheck",
    "check_times",
    "fill_missing_ns",
    "fill_non_finite",
]

#: The kinds of broken time, in the order they are said.
KINDS = ("wrapped", "backwards", "constant", "non-finite")
#: Scans with one time in a row, at least, for the run to be reported as constant time.
REPEAT_RUN = 5
#: Periods of the 32-bit counters whose wrap is recognised (ns): 2**31 and 2**32 s, ms, us.
WRAP_PERIODS_NS = tuple(float(2**b) * unit for unit in (1e9, 1e6, 1e3) for b in (31, 32))
_WRAP_TOLERANCE = 0.01
_BUFFER = 4096
_T = TypeVar("_T", bound=np.generic)


@dataclass
class TimeCheck:
    """Count broken times over a log fed in order, in blocks (:meth:`extend`) or one time at
    a time (:meth:`add`); :meth:`warn` says what it found, one line per kind.

    Examples
    --------
    >>> c = TimeCheck()
    >>> c.extend(np.array([0, 10, 20, 15, 30]))
    >>> c.add(30)
    >>> c.counts()
    {'wrapped': 0, 'backwards': 1, 'constant': 0, 'non-finite': 0}
    >>> c.clean
    False
    """

    n: int = 0
    backwards: int = 0
    wrapped: int = 0
    repeated: int = 0  # steps inside runs of REPEAT_RUN or more equal times
    non_finite: int = 0
    longest_run: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    low_ns: int | None = None
    high_ns: int | None = None
    _run: int = 0
    _pending: list[int] = field(default_factory=list, repr=False)

    def add(self, stamp_ns: int) -> None:
        """Count one more time (ns)."""
        self._pending.append(stamp_ns)
        if len(self._pending) >= _BUFFER:
            self._flush()

    def extend(self, stamp_ns: NDArray[np.int64], *, non_finite: int = 0) -> None:
        """Count the next times (ns) of the log, in order; ``non_finite``: how many of them
        the reader found not finite (and filled)."""
        self._flush()
        self._count(np.asarray(stamp_ns, dtype=np.int64))
        self.non_finite += int(non_finite)

    def counts(self) -> dict[str, int]:
        """How many steps (scans, for ``non-finite``) of each kind were found so far."""
        self._flush()
        return {
            "wrapped": self.wrapped,
            "backwards": self.backwards,
            "constant": self.repeated,
            "non-finite": self.non_finite,
        }

    @property
    def ordered(self) -> bool:
        """Whether the times so far never step back (no wrap, no backward step) and advance
        overall: usable as an axis."""
        c = self.counts()
        span = (self.high_ns or 0) - (self.low_ns or 0)
        return not c["wrapped"] and not c["backwards"] and span > 0

    @property
    def clean(self) -> bool:
        """Whether no kind of broken time was found (so far)."""
        return not any(self.counts().values())

    def messages(self, source: str = "log") -> list[str]:
        """One line per kind found, naming ``source``."""
        self._flush()
        steps = max(self.n - 1, 0)
        out: list[str] = []
        if self.wrapped:
            out.append(
                f"{source}: wrapped time: {self.wrapped} of {steps} time steps jump by a "
                "32-bit counter's period (times from "
                f"{_s(self.low_ns)} to {_s(self.high_ns)}); times kept as they are"
            )
        if self.backwards:
            out.append(
                f"{source}: time runs backwards at {self.backwards} of {steps} time steps; "
                "times kept as they are"
            )
        if self.repeated:
            whole = self.longest_run == self.n
            out.append(
                f"{source}: constant time: "
                + (
                    f"all {self.n} scans have one time ({_s(self.first_ns)})"
                    if whole
                    else f"{self.repeated} of {steps} time steps do not advance "
                    f"(runs of {REPEAT_RUN} or more scans with one time, the longest "
                    f"{self.longest_run})"
                )
            )
        if self.non_finite:
            out.append(
                f"{source}: {self.non_finite} of {self.n} times are not finite (NaN or "
                "infinite); each such scan takes the time of the scan before it"
            )
        return out

    def warn(self, source: str = "log", *, stacklevel: int = 2) -> None:
        """Issue one :class:`~habsom.errors.TimeWarning` per kind found."""
        for line in self.messages(source):
            warnings.warn(line, TimeWarning, stacklevel=stacklevel + 1)

    def _flush(self) -> None:
        if self._pending:
            pending, self._pending = self._pending, []
            self._count(np.array(pending, dtype=np.int64))

    def _count(self, t: NDArray[np.int64]) -> None:
        if not len(t):
            return
        lo, hi = int(t.min()), int(t.max())
        self.low_ns = lo if self.low_ns is None else min(self.low_ns, lo)
        self.high_ns = hi if self.high_ns is None else max(self.high_ns, hi)
        if self.first_ns is None:
            self.first_ns = int(t[0])
        joined = t if self.last_ns is None else np.concatenate([[self.last_ns], t])
        self.n += len(t)
        self.last_ns = int(t[-1])
        if len(joined) < 2:
            self._runs(np.zeros(0, dtype=bool))
            return
        dt = np.diff(joined)  # exact in int64 for any two times within +-146 years of each other
        size = np.abs(dt.astype(np.float64))
        wrap = np.zeros(len(dt), dtype=bool)
        for period in WRAP_PERIODS_NS:
            wrap |= np.abs(size - period) <= _WRAP_TOLERANCE * period
        self.wrapped += int(np.count_nonzero(wrap))
        self.backwards += int(np.count_nonzero((dt < 0) & ~wrap))
        self._runs(dt == 0)

    def _runs(self, same: NDArray[np.bool_]) -> None:
        """Carry the run of equal times over ``same`` (whether each step does not advance)."""
        if self._run == 0:
            self._run = 1  # the log's first time opens a run
        for flag, k in _stretches(same):
            if not flag:
                self._run = 1
                continue
            before, self._run = self._run, self._run + k
            self.longest_run = max(self.longest_run, self._run)
            if self._run >= REPEAT_RUN:  # a run's steps count once it is long enough
                self.repeated += k if before >= REPEAT_RUN else self._run - 1
        self.longest_run = max(self.longest_run, self._run, 1)


def _stretches(flags: NDArray[np.bool_]) -> list[tuple[bool, int]]:
    """``flags`` as (value, length) stretches (run-length encoding)."""
    if not len(flags):
        return []
    edges = np.flatnonzero(np.diff(flags.astype(np.int8))) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(flags)]])
    return [(bool(flags[a]), int(b - a)) for a, b in zip(starts, ends, strict=True)]


def _s(ns: int | None) -> str:
    return "?" if ns is None else f"{ns / 1e9:.3f} s"


def check_times(
    stamp_ns: NDArray[np.int64] | None, source: str = "log", *, non_finite: int = 0
) -> TimeCheck:
    """Check a whole log's times (ns) and warn, one line per kind found; the counts.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     c = check_times(np.zeros(6, dtype=np.int64), "a.csv")
    >>> [str(x.message) for x in w]
    ['a.csv: constant time: all 6 scans have one time (0.000 s)']
    """
    check = TimeCheck()
    if stamp_ns is not None:
        check.extend(stamp_ns, non_finite=non_finite)
        check.warn(source, stacklevel=2)
    return check


def fill_non_finite(
    t_s: NDArray[np.float64], previous: float | None = None
) -> tuple[NDArray[np.float64], int]:
    """Times (s) with each non-finite one replaced by the time before it; how many were.

    A non-finite time at the start takes ``previous`` (the time before this block), else the
    first finite time after it, else 0.

    >>> fill_non_finite(np.array([np.nan, 1.0, np.inf, 3.0]))
    (array([1., 1., 1., 3.]), 2)
    """
    t = np.array(t_s, dtype=np.float64)
    return _hold(t, ~np.isfinite(t), previous)


def fill_missing_ns(stamps_ns: list[int | None]) -> tuple[NDArray[np.int64], int]:
    """Times (ns), each missing one (``None``: a time that was not a number) replaced as
    :func:`fill_non_finite` replaces a non-finite one, exactly in integers; how many were.

    >>> fill_missing_ns([None, 5, None, 7])
    (array([5, 5, 5, 7]), 2)
    """
    bad = np.array([s is None for s in stamps_ns], dtype=bool)
    t = np.array([0 if s is None else s for s in stamps_ns], dtype=np.int64)
    return _hold(t, bad, None)


def _hold(
    t: NDArray[_T], bad: NDArray[np.bool_], previous: float | None
) -> tuple[NDArray[_T], int]:
    k = int(np.count_nonzero(bad))
    if not k:
        return t, 0
    good = np.flatnonzero(~bad)
    start = previous if previous is not None else (t[good[0]] if len(good) else 0)
    last = np.maximum.accumulate(np.where(bad, -1, np.arange(len(t))))
    filled = np.where(last < 0, start, t[np.maximum(last, 0)]).astype(t.dtype)
    return filled, k
