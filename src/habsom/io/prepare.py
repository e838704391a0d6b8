"""From a read log to the filter's inputs: normalise ranges, resample the ring if asked."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.log import ScanLog
from habsom.io.rings import resample_ring, ring_angles
from habsom.preprocessing import ranges_to_inputs

__all__ = ["to_inputs"]


def to_inputs(log: ScanLog, *, max_range: float, ring: int | None = None) -> NDArray[np.float64]:
    """The log's scans as filter inputs in ``[0, 1]``, optionally resampled onto ``ring``.

    Ranges go through :func:`habsom.ranges_to_inputs` (threshold ``max_range``, normalise,
    invert). With ``ring``, the inputs are resampled by angle onto ``ring`` sensors evenly
    spaced round the circle from the log's first sensor's bearing
    (:func:`habsom.io.rings.resample_ring`); a log without bearings is taken to be an even
    ring in column order.
    """
    X = ranges_to_inputs(log.values, max_range) if log.kind == "ranges" else log.values
    if ring is None or ring == X.shape[1]:
        return np.ascontiguousarray(X, dtype=np.float64)
    if ring < 1:
        raise InputError(f"--ring must be a positive number of sensors, got {ring}")
    angles = log.angles if log.angles is not None else ring_angles(X.shape[1])
    span = float(np.ptp(np.unwrap(np.sort(np.mod(angles, 2 * np.pi)))))
    if span < 2 * np.pi * (1 - 1.5 / len(angles)):
        raise InputError(
            f"the sensors cover {np.degrees(span):.0f} degrees, not a full ring: reduce a "
            "LaserScan with --sectors instead of --ring"
        )
    return resample_ring(X, angles, ring, start=float(angles[0]))
