"""From a read log to the filter's inputs: normalise ranges, resample the ring if asked."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.log import ScanLog
from habsom.io.rings import resample_ring, ring_angles
from habsom.preprocessing import ranges_to_inputs

__all__ = ["check_full_ring", "to_inputs"]


def to_inputs(log: ScanLog, *, max_range: float, ring: int | None = None) -> NDArray[np.float64]:
    """The log's scans as filter inputs in ``[0, 1]``, optionally resampled onto ``ring``.

    Ranges go through :func:`habsom.ranges_to_inputs` (threshold ``max_range``, normalise,
    invert). With ``ring``, the inputs are resampled by angle onto ``ring`` sensors evenly
    spaced round the circle from the log's first sensor's bearing
    (:func:`habsom.io.rings.resample_ring`); a log without bearings is taken to be an even
    ring in column order.
    """
    X = (
        ranges_to_inputs(log.values, max_range, nan="no-echo")
        if log.kind == "ranges"
        else log.values
    )
    if ring is None or ring == X.shape[1]:
        return np.ascontiguousarray(X, dtype=np.float64)
    if ring < 1:
        raise InputError(f"ring={ring} must be a positive number of sensors")
    angles = log.angles if log.angles is not None else ring_angles(X.shape[1])
    check_full_ring(angles)
    return resample_ring(X, angles, ring, start=float(angles[0]))


def check_full_ring(angles: NDArray[np.float64]) -> None:
    """Refuse bearings that do not go round the circle (a gap wider than 1.5 sensors).

    The span is the circle less its widest gap between neighbouring bearings, so a scan of
    270 degrees that straddles 0 rad is seen as 270 degrees, not as a full ring.

    Examples
    --------
    >>> check_full_ring(np.radians(np.arange(0, 360, 45.0)))
    >>> check_full_ring(np.radians(np.arange(-135, 136, 15.0)))
    Traceback (most recent call last):
    ...
    habsom.errors.InputError: the sensors cover 270 degrees, not a full ring: reduce a LaserScan with `sectors` instead of `ring`
    """
    a = np.sort(np.mod(np.asarray(angles, dtype=np.float64), 2 * np.pi))
    gaps = np.diff(np.concatenate([a, a[:1] + 2 * np.pi]))
    span = 2 * np.pi - float(gaps.max())
    if gaps.max() > 1.5 * 2 * np.pi / len(a):
        raise InputError(
            f"the sensors cover {np.degrees(span):.0f} degrees, not a full ring: reduce a "
            "LaserScan with `sectors` instead of `ring`"
        )
