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

__all__ = ["Presented", "present"]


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


def present(
    inputs: NDArray[np.float64],
    log: ScanLog,
    *,
    every_m: float | None = None,
    every_k: int = 1,
) -> Presented:
    """Choose (and, by distance, average) the scans to present.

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
    if every_m is not None:
        if not every_m > 0:
            raise InputError(f"--every-m must be a positive distance in metres, got {every_m}")
        if s is None:
            raise InputError(
                "--every-m needs odometry (x, y or distance_m columns, or a nav_msgs/Odometry "
                "topic) and this log has none; use --every-k to present every k-th scan"
            )
        marks = np.floor(s / every_m + 1e-9).astype(np.int64)
        keep = [0]
        rows = [inputs[0]]
        last = 0
        for i in range(1, len(s)):
            if marks[i] > marks[last]:
                rows.append(inputs[last + 1 : i + 1].mean(axis=0))
                keep.append(i)
                last = i
        idx = np.array(keep, dtype=np.int64)
        X = np.array(rows)
    else:
        if every_k < 1:
            raise InputError(f"--every-k must be >= 1, got {every_k}")
        idx = np.arange(0, len(inputs), every_k, dtype=np.int64)
        X = inputs[idx]
    stamp = None if log.stamp_ns is None else log.stamp_ns[idx]
    dist = None if s is None else s[idx]
    return Presented(np.ascontiguousarray(X), idx, stamp, dist)
