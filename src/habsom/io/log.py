"""The one thing every reader returns: a :class:`ScanLog`, scans in time order."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError

__all__ = ["Kind", "ScanLog"]

#: ``"ranges"``: metres, ``+inf`` for no echo; ``"inputs"``: the filter's inputs in ``[0, 1]``.
Kind = Literal["ranges", "inputs"]


@dataclass
class ScanLog:
    """Scans of one sensor ring, in time order, with what the source knows besides.

    Attributes
    ----------
    values : ndarray of float64, shape (n_scans, n_sensors)
        Ranges in metres (``+inf`` = no echo) or normalised inputs, as ``kind`` says.
    kind : {"ranges", "inputs"}
    angles : ndarray of float64, shape (n_sensors,), optional
        Bearing of each sensor or sector (rad, counter-clockwise from the robot's front).
    stamp_ns : ndarray of int64, shape (n_scans,), optional
        Time of each scan (ns since the epoch for ROS data; ns of the log's clock otherwise).
    xy : ndarray of float64, shape (n_scans, 2), optional
        Odometry position at each scan (m).
    distance_m : ndarray of float64, shape (n_scans,), optional
        Path length travelled at each scan (m), where the source records it directly.
    labels : dict of str to list of str
        Non-numeric per-scan columns (a class label, say).
    notes : list of str
        What the reader had to assume or repair, for the user to see.
    non_finite_times : int
        Times the reader found not finite (NaN, infinite) and filled in (each such scan
        takes the time before it: :func:`habsom.io.times.fill_non_finite`).
    """

    values: NDArray[np.float64]
    kind: Kind
    angles: NDArray[np.float64] | None = None
    stamp_ns: NDArray[np.int64] | None = None
    xy: NDArray[np.float64] | None = None
    distance_m: NDArray[np.float64] | None = None
    labels: dict[str, list[str]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    non_finite_times: int = 0

    def __post_init__(self) -> None:
        if self.values.ndim != 2:
            raise InputError(f"scans must form a 2-d array, got shape {self.values.shape}")
        n, k = self.values.shape
        if n == 0 or k == 0:
            raise InputError(f"the log holds no scans (shape {self.values.shape})")
        for name in ("stamp_ns", "xy", "distance_m"):
            a = getattr(self, name)
            if a is not None and len(a) != n:
                raise InputError(f"{name} has {len(a)} rows for {n} scans")
        if self.angles is not None and len(self.angles) != k:
            raise InputError(f"{len(self.angles)} angles for {k} sensors")

    @property
    def time_s(self) -> NDArray[np.float64] | None:
        """Time of each scan in seconds, or ``None`` where the source has no time."""
        return None if self.stamp_ns is None else self.stamp_ns.astype(np.float64) / 1e9

    def path_length(self) -> NDArray[np.float64] | None:
        """Distance travelled at each scan (m): ``distance_m``, else summed from ``xy``."""
        if self.distance_m is not None:
            return self.distance_m
        if self.xy is None:
            return None
        steps = np.hypot(*np.diff(self.xy, axis=0).T)
        return np.concatenate([[0.0], np.cumsum(steps)])
