"""Sensor rings: LaserScans reduced to sectors, Range readings assembled by time, resampling.

Pure NumPy, no I/O; the readers call these.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.errors import InputError

__all__ = ["assemble_rings", "resample_ring", "ring_angles", "sector_angles", "sectors"]


def sectors(
    ranges: ArrayLike, n: int, *, range_min: float, range_max: float
) -> NDArray[np.float64]:
    """Reduce one laser scan to ``n`` sectors: the nearest valid return in each.

    The beams split into ``n`` groups of consecutive beams (equal shares of the field of view,
    ``angle_min`` first); beam ``i`` of ``m`` falls in sector ``i * n // m``. A reading of 0,
    ``inf``, NaN or outside ``range_min..range_max`` is no echo; a sector without an echo
    reads ``+inf``.

    Examples
    --------
    >>> sectors([0.0, 1.0, 2.0, float("nan"), 9.0, 3.0], 3, range_min=0.1, range_max=5.0).tolist()
    [1.0, 2.0, 3.0]
    >>> sectors([0.0, 7.0], 2, range_min=0.1, range_max=5.0).tolist()
    [inf, inf]
    """
    r = np.asarray(ranges, dtype=np.float64)
    m = r.shape[-1]
    if m < n:
        raise InputError(f"a scan of {m} beams cannot fill {n} sectors")
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(r) & (r > 0) & (r >= range_min) & (r <= range_max)
    r = np.where(valid, r, np.inf)
    edges = (np.arange(n + 1) * m + n - 1) // n  # first beam of each sector
    return np.asarray(np.minimum.reduceat(r, edges[:-1], axis=-1), dtype=np.float64)


def sector_angles(
    n_beams: int, n: int, *, angle_min: float, angle_increment: float
) -> NDArray[np.float64]:
    """Bearing of the middle of each of the ``n`` sectors of :func:`sectors` (rad).

    For a scan of ``n_beams`` beams from ``angle_min``, ``angle_increment`` apart.

    Examples
    --------
    >>> sector_angles(4, 2, angle_min=0.0, angle_increment=1.0).tolist()
    [0.5, 2.5]
    """
    edges = np.arange(n + 1) * n_beams / n
    return np.asarray(angle_min + (edges[:-1] + edges[1:] - 1) / 2 * angle_increment)


def ring_angles(n: int, *, start: float = 0.0, clockwise: bool = False) -> NDArray[np.float64]:
    """Bearings of ``n`` sensors evenly spaced round a full circle (rad, in ``[0, 2 pi)``)."""
    step = -2 * np.pi / n if clockwise else 2 * np.pi / n
    return np.asarray(np.mod(start + step * np.arange(n), 2 * np.pi), dtype=np.float64)


def resample_ring(
    inputs: ArrayLike, angles: ArrayLike, n: int, *, start: float = 0.0
) -> NDArray[np.float64]:
    """Resample a ring of inputs by angle onto ``n`` sensors evenly spaced from ``start``.

    Each new sensor reads the circular linear interpolation between the two old sensors on
    either side of its bearing. The new ring runs the same way round as the old one (its
    first two sensors tell), so resampling a ring onto its own size changes nothing. It works on the filter's inputs in ``[0, 1]`` (not on ranges),
    so "no echo" (input 0) blends smoothly with near readings.

    Examples
    --------
    >>> old = ring_angles(4)                      # 0, 90, 180, 270 degrees
    >>> resample_ring([[1.0, 0.0, 0.5, 0.0]], old, 8).round(3).tolist()
    [[1.0, 0.5, 0.0, 0.25, 0.5, 0.25, 0.0, 0.5]]
    """
    x = np.asarray(inputs, dtype=np.float64)
    a = np.mod(np.asarray(angles, dtype=np.float64), 2 * np.pi)
    if x.ndim != 2 or x.shape[1] != a.shape[0]:
        raise InputError(f"inputs of shape {x.shape} do not match {a.shape[0]} angles")
    step = np.mod(a[1] - a[0], 2 * np.pi) if a.size > 1 else 0.0
    sense = -1.0 if step > np.pi else 1.0  # clockwise source: clockwise target
    order = np.argsort(a)
    a, x = a[order], x[:, order]
    # Wrap one sensor round each end so that interpolation is circular.
    ap = np.concatenate([a[-1:] - 2 * np.pi, a, a[:1] + 2 * np.pi])
    xp = np.concatenate([x[:, -1:], x, x[:, :1]], axis=1)
    target = np.mod(start + sense * 2 * np.pi * np.arange(n) / n, 2 * np.pi)
    out = np.empty((x.shape[0], n))
    for k, t in enumerate(target):
        j = int(np.searchsorted(ap, t, side="right"))
        w = (t - ap[j - 1]) / (ap[j] - ap[j - 1])
        out[:, k] = (1 - w) * xp[:, j - 1] + w * xp[:, j]
    return out


def assemble_rings(
    stamps_ns: Sequence[int], channels: Sequence[Hashable], values: Sequence[float]
) -> tuple[NDArray[np.float64], NDArray[np.int64], list[Hashable]]:
    """Assemble single-sensor readings, in time order, into complete rings.

    A ring is complete once every channel has reported since the last ring; it takes the
    time of the reading that completed it. A channel that reports twice before then keeps
    its latest reading. Channels are ordered by their sort order (natural for ``"sonar_10"``
    after ``"sonar_9"``).

    Returns
    -------
    rings : ndarray, shape (n_rings, n_channels)
    stamps : ndarray of int64, shape (n_rings,)
    channels : list
        The channel of each column.

    Examples
    --------
    >>> rings, t, ch = assemble_rings([1, 2, 3, 4, 5], ["a", "b", "a", "a", "b"], [1, 2, 3, 4, 5])
    >>> rings.tolist(), t.tolist(), ch
    ([[1.0, 2.0], [4.0, 5.0]], [2, 5], ['a', 'b'])
    """
    order = sorted(set(channels), key=_natural)
    col = {c: j for j, c in enumerate(order)}
    current = np.full(len(order), np.nan)
    seen = np.zeros(len(order), dtype=bool)
    rings: list[NDArray[np.float64]] = []
    times: list[int] = []
    for t, c, v in zip(stamps_ns, channels, values, strict=True):
        j = col[c]
        current[j] = v
        seen[j] = True
        if seen.all():
            rings.append(current.copy())
            times.append(int(t))
            seen[:] = False
    if not rings:
        raise InputError(f"no complete ring: {len(order)} channels never all reported")
    return np.array(rings), np.array(times, dtype=np.int64), order


def _natural(key: Hashable) -> tuple[object, ...]:
    import re

    parts = re.split(r"(\d+)", str(key))
    return tuple(int(p) if p.isdigit() else p for p in parts)
