"""Which scans the filter sees: every k-th, or one per ``every_m`` metres of travel.

The paper presented "every 10 cm along the route [...] the smoothed sonar readings". With
odometry, :func:`present` does the same causally: the first scan is presented, then each
time the path length crosses the next multiple of ``every_m`` the mean of the inputs since
the last presentation (the crossing scan included) is presented, with that scan's time and
distance. A robot standing still presents nothing; one that jumps further than ``every_m``
between two scans presents once per scan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.log import ScanLog

__all__ = ["PathLength", "Presentation", "Presented", "Presenter", "present"]


@dataclass
class Presented:
    """The presentations made from a log.

    Attributes
    ----------
    inputs : ndarray of float64, shape (n_presented, dim)
    index : ndarray of int64, shape (n_presented,)
        The log row each presentation was made at (its last scan).
    stamp_ns : ndarray of int64, optional
    distance_m : ndarray of float64, optional
    """

    inputs: NDArray[np.float64]
    index: NDArray[np.int64]
    stamp_ns: NDArray[np.int64] | None
    distance_m: NDArray[np.float64] | None


@dataclass(frozen=True)
class Presentation:
    """One presentation: the input the model sees, and where it was made.

    Attributes
    ----------
    inputs : ndarray of float64, shape (dim,)
    index : int
        The scan it was made at (its last scan), counted from 0.
    stamp_ns : int, optional
    distance_m : float, optional
        Path length at that scan.
    """

    inputs: NDArray[np.float64]
    index: int
    stamp_ns: int | None
    distance_m: float | None


class Presenter:
    """Choose (and, by distance, average) the scans to present, one scan at a time.

    The streaming form of :func:`present`, with the same numbers: the first scan is
    presented, then by distance each scan that crosses the next multiple of ``every_m``
    presents the mean of the inputs since the last presentation; else every
    ``every_k``-th scan.

    Parameters
    ----------
    every_m : float, optional
        Metres of travel per presentation; every scan must then bring odometry (a position
        or a path length).
    every_k : int, default=1

    Examples
    --------
    >>> p = Presenter(every_m=0.1)
    >>> [p.feed(np.array([float(i)]), distance_m=d) is not None
    ...  for i, d in enumerate([0, .04, .08, .12, .25])]
    [True, False, False, True, True]
    """

    def __init__(self, *, every_m: float | None = None, every_k: int = 1) -> None:
        if every_m is not None and not every_m > 0:
            raise InputError(f"every_m={every_m}: a positive distance in metres")
        if every_k < 1:
            raise InputError(f"every_k={every_k}: 1 or more")
        self.every_m = every_m
        self.every_k = every_k
        self.n_scans = 0
        self._s = 0.0
        self._xy: tuple[float, float] | None = None
        self._mark = 0
        self._rows: list[NDArray[np.float64]] = []

    def path_length(
        self, *, xy: tuple[float, float] | None = None, distance_m: float | None = None
    ) -> float | None:
        """The path length at the next scan: ``distance_m``, else summed from ``xy``."""
        if distance_m is not None:
            return float(distance_m)
        if xy is None:
            return None
        if self._xy is not None:
            return self._s + float(np.hypot(xy[0] - self._xy[0], xy[1] - self._xy[1]))
        return 0.0

    def feed(
        self,
        x: NDArray[np.float64],
        *,
        stamp_ns: int | None = None,
        xy: tuple[float, float] | None = None,
        distance_m: float | None = None,
    ) -> Presentation | None:
        """Add one scan's inputs; the presentation it makes, or ``None``."""
        s = self.path_length(xy=xy, distance_m=distance_m)
        i = self.n_scans
        if self.every_m is not None and s is None:
            raise InputError(
                "`every_m` needs odometry (x, y or distance_m columns, or a nav_msgs/Odometry "
                "topic) and this log has none; use `every_k` to present every k-th scan"
            )
        if s is not None:
            self._s = s
        if xy is not None:
            self._xy = (float(xy[0]), float(xy[1]))
        self.n_scans += 1
        if self.every_m is None:
            if i % self.every_k:
                return None
            return Presentation(x, i, stamp_ns, s)
        assert s is not None
        mark = int(np.floor(s / self.every_m + 1e-9))
        if i == 0:
            self._mark = mark
            return Presentation(x, i, stamp_ns, s)
        self._rows.append(x)
        if mark <= self._mark:
            return None
        mean = np.array(self._rows).mean(axis=0)
        self._rows = []
        self._mark = mark
        return Presentation(mean, i, stamp_ns, s)

    def block(
        self, inputs: NDArray[np.float64], distance_m: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Present consecutive scans at once: the rows presented (within the block) and the
        inputs presented, the same as :meth:`feed` row by row.

        Parameters
        ----------
        inputs : ndarray, shape (n, dim)
        distance_m : ndarray, shape (n,), optional
            The path length at each scan (see :class:`PathLength`); needed by ``every_m``.
        """
        lo, n = self.n_scans, len(inputs)
        if self.every_m is None:  # every k-th scan, counted over the blocks, without a loop
            idx = np.arange((-lo) % self.every_k, n, self.every_k, dtype=np.int64)
            self.n_scans += n
            return idx, inputs[idx]
        if distance_m is None:
            self.feed(inputs[0])  # refuses with the way out named
        assert distance_m is not None
        keep: list[int] = []
        rows: list[NDArray[np.float64]] = []
        for i in range(n):
            got = self.feed(inputs[i], distance_m=float(distance_m[i]))
            if got is not None:
                keep.append(i)
                rows.append(got.inputs)
        shown = np.array(rows) if rows else np.empty((0, inputs.shape[1]))
        return np.array(keep, dtype=np.int64), shown


class PathLength:
    """The path length of consecutive blocks of a log, as :meth:`ScanLog.path_length` gives
    it for the whole log (the same sums, in the same order)."""

    def __init__(self) -> None:
        self._s: float | None = None
        self._xy: NDArray[np.float64] | None = None

    def of(self, log: ScanLog) -> NDArray[np.float64] | None:
        """The path length at each scan of the next block (``None``: no odometry)."""
        if log.distance_m is not None:
            return log.distance_m
        if log.xy is None:
            return None
        xy = log.xy if self._xy is None else np.vstack([self._xy, log.xy])
        steps = np.hypot(*np.diff(xy, axis=0).T)
        start = [0.0] if self._s is None else [self._s]
        s = np.cumsum(np.concatenate([start, steps]))  # sequential: the whole log's sums
        s = s if self._s is None else s[1:]
        self._s, self._xy = float(s[-1]), log.xy[-1:]
        out: NDArray[np.float64] = s
        return out


def present(
    inputs: NDArray[np.float64],
    log: ScanLog,
    *,
    every_m: float | None = None,
    every_k: int = 1,
) -> Presented:
    """Choose (and, by distance, average) the scans of a whole log to present: one
    :meth:`Presenter.block` (see :class:`Presenter`).

    Parameters
    ----------
    inputs : ndarray, shape (n_scans, dim)
        The log's scans as filter inputs.
    log : ScanLog
        Supplies times and the path length.
    every_m : float, optional
        Metres of travel per presentation; needs odometry (``xy`` or ``distance_m``).
    every_k : int, default=1
        Without ``every_m``: present every ``every_k``-th scan (1: all).

    Examples
    --------
    >>> import numpy as np
    >>> log = ScanLog(np.zeros((5, 1)), "inputs", distance_m=np.array([0, .04, .08, .12, .25]))
    >>> p = present(np.arange(5.0)[:, None], log, every_m=0.1)
    >>> p.inputs[:, 0].tolist(), p.index.tolist()
    ([0.0, 2.0, 4.0], [0, 3, 4])
    """
    s = log.path_length()
    idx, X = Presenter(every_m=every_m, every_k=every_k).block(inputs, s)
    stamp = None if log.stamp_ns is None else log.stamp_ns[idx]
    dist = None if s is None else s[idx]
    return Presented(np.ascontiguousarray(X), idx, stamp, dist)
