"""Sensor rings: LaserScans reduced to sectors, Range readings assembled by time, resampling.

Pure NumPy, no I/O; the readers call these.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.errors import InputError

__all__ = [
    "RingAssembler",
    "RingStats",
    "assemble_rings",
    "assemble_rings_with_stats",
    "natural_key",
    "resample_ring",
    "ring_angles",
    "ring_channels",
    "sector_angles",
    "sectors",
]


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


@dataclass
class RingStats:
    """What a :class:`RingAssembler` had to do besides assembling complete rings.

    Attributes
    ----------
    complete : int
        Rings in which every channel reported.
    incomplete : int
        Rings closed with some channel missing (its reading is NaN: no valid reading).
    missing : dict
        Per channel, the rings it was missing from.
    dropped : dict
        Per unknown channel, readings dropped (a frame or topic not in the ring).
    """

    complete: int = 0
    incomplete: int = 0
    missing: dict[Hashable, int] = field(default_factory=dict)
    dropped: dict[Hashable, int] = field(default_factory=dict)

    def notes(self) -> list[str]:
        """One line per thing a user should know, empty when every ring was whole."""
        out = []
        if self.dropped:
            out.append(
                "dropped readings of channels outside the ring: "
                + ", ".join(f"{c} ({n})" for c, n in sorted(self.dropped.items(), key=_nat_item))
            )
        if self.incomplete:
            total = self.complete + self.incomplete
            out.append(
                f"{self.incomplete} of {total} rings incomplete, their missing readings taken "
                "as no valid reading (REP 117 NaN, input 0): "
                + ", ".join(
                    f"{c} missing from {n}" for c, n in sorted(self.missing.items(), key=_nat_item)
                )
            )
        return out


class RingAssembler:
    """Assemble single-sensor readings, in time order, into rings, one reading at a time.

    A ring is one cycle of the sensors: it closes complete once every channel has reported,
    and it closes incomplete when a channel reports a second time before the others have
    (a new cycle has begun): the missing channels read NaN (REP 117: no valid reading).
    A ring takes the time of the reading that closed it, or, when incomplete, of its last
    reading. Readings of a channel outside the ring are dropped and counted.

    Parameters
    ----------
    channels : sequence of hashable, optional
        The ring's channels. Without them, the first cycle tells: every channel that reports
        before one of them repeats. Columns follow the channels' natural sort order
        (``"sonar_10"`` after ``"sonar_9"``).

    Examples
    --------
    >>> a = RingAssembler(["a", "b"])
    >>> [a.feed(t, c, v) for t, c, v in [(1, "a", 1.0), (2, "b", 2.0), (3, "a", 3.0)]]
    [[], [(array([1., 2.]), 2)], []]
    >>> a.feed(4, "a", 4.0)  # "a" again: the ring of t=3 closes without "b"
    [(array([ 3., nan]), 3)]
    """

    def __init__(self, channels: Sequence[Hashable] | None = None) -> None:
        self.stats = RingStats()
        self.channels: list[Hashable] = []
        self._col: dict[Hashable, int] = {}
        self._pending: list[tuple[int, Hashable, float]] = []
        if channels is not None:
            self._set_channels(channels)

    def _set_channels(self, channels: Sequence[Hashable]) -> None:
        self.channels = sorted(set(channels), key=natural_key)
        if not self.channels:
            raise InputError("a ring needs at least one channel")
        self._col = {c: j for j, c in enumerate(self.channels)}
        self._current = np.full(len(self.channels), np.nan)
        self._seen = np.zeros(len(self.channels), dtype=bool)
        self._had = np.ones(len(self.channels), dtype=bool)  # who reported in the last ring
        self._last_t = 0

    def feed(
        self, stamp_ns: int, channel: Hashable, value: float
    ) -> list[tuple[NDArray[np.float64], int]]:
        """Add one reading; the rings it closes (none, one, or two), each with its time.

        Learning the channels from the first cycle, the readings of that cycle wait until
        it ends. Call :meth:`flush` at the end of a stream for the last ring.
        """
        if not self._col:
            if not any(c == channel for _, c, _ in self._pending):
                self._pending.append((stamp_ns, channel, value))
                return []
            pending, self._pending = self._pending, []
            self._set_channels([c for _, c, _ in pending])
            out: list[tuple[NDArray[np.float64], int]] = []
            for t, c, v in [*pending, (stamp_ns, channel, value)]:
                out += self.feed(t, c, v)
            return out
        j = self._col.get(channel)
        if j is None:
            self.stats.dropped[channel] = self.stats.dropped.get(channel, 0) + 1
            return []
        out = []
        if self._seen[j]:
            out.append(self._close())
        self._current[j] = value
        self._seen[j] = True
        self._last_t = int(stamp_ns)
        if self._seen.all():
            out.append(self._close())
        return out

    def flush(self) -> tuple[NDArray[np.float64], int] | None:
        """The last ring of a stream, if any channel reported since the last one closed.

        A ring cut off by the end of the stream is given only where it lacks no channel
        that reported in the ring before it (a sonar that had stopped); otherwise it is
        partial because the log ends, and is left out.
        """
        if not self._col and self._pending:  # the stream ended within its first cycle
            pending, self._pending = self._pending, []
            self._set_channels([c for _, c, _ in pending])
            rings = [r for t, c, v in pending for r in self.feed(t, c, v)]
            return rings[-1] if rings else None
        if not self._col or not self._seen.any():
            return None
        if (~self._seen & self._had).any():
            self._current[:] = np.nan
            self._seen[:] = False
            return None
        return self._close()

    def _close(self) -> tuple[NDArray[np.float64], int]:
        ring = self._current.copy()
        self._had = self._seen.copy()
        if self._seen.all():
            self.stats.complete += 1
        else:
            self.stats.incomplete += 1
            for j in np.flatnonzero(~self._seen):
                c = self.channels[j]
                self.stats.missing[c] = self.stats.missing.get(c, 0) + 1
        self._current[:] = np.nan
        self._seen[:] = False
        return ring, self._last_t


def ring_channels(
    channels: Sequence[Hashable], *, share: float = 0.1
) -> tuple[list[Hashable], dict[Hashable, int]]:
    """The channels that make a ring, and the stray ones, from every reading's channel.

    A channel with fewer than ``share`` times the median channel's readings is a stray
    (an extra frame that reported a few times) and is left out of the ring, so that it
    cannot hold every ring open.

    Returns
    -------
    ring : list
        The ring's channels.
    strays : dict
        Each stray channel and its number of readings.
    """
    counts: dict[Hashable, int] = {}
    for c in channels:
        counts[c] = counts.get(c, 0) + 1
    if not counts:
        return [], {}
    median = float(np.median(list(counts.values())))
    strays = {c: n for c, n in counts.items() if n < share * median}
    return [c for c in counts if c not in strays], strays


def assemble_rings(
    stamps_ns: Sequence[int], channels: Sequence[Hashable], values: Sequence[float]
) -> tuple[NDArray[np.float64], NDArray[np.int64], list[Hashable]]:
    """Assemble single-sensor readings, in time order, into rings (see :class:`RingAssembler`).

    The ring's channels are those of :func:`ring_channels` (strays left out). The last ring
    of the log is kept only if complete.

    Returns
    -------
    rings : ndarray, shape (n_rings, n_channels)
        NaN where an incomplete ring lacks a channel.
    stamps : ndarray of int64, shape (n_rings,)
    channels : list
        The channel of each column.

    Examples
    --------
    >>> rings, t, ch = assemble_rings([1, 2, 3, 4, 5], ["a", "b", "a", "a", "b"], [1, 2, 3, 4, 5])
    >>> rings.tolist(), t.tolist(), ch
    ([[1.0, 2.0], [3.0, nan], [4.0, 5.0]], [2, 3, 5], ['a', 'b'])
    """
    rings, times, order, _ = assemble_rings_with_stats(stamps_ns, channels, values)
    return rings, times, order


def assemble_rings_with_stats(
    stamps_ns: Sequence[int], channels: Sequence[Hashable], values: Sequence[float]
) -> tuple[NDArray[np.float64], NDArray[np.int64], list[Hashable], RingStats]:
    """As :func:`assemble_rings`, with the :class:`RingStats` of the assembly."""
    ring, _ = ring_channels(channels)
    if not ring:
        raise InputError("no complete ring: no channel reported")
    asm = RingAssembler(ring)
    rings: list[NDArray[np.float64]] = []
    times: list[int] = []
    for t, c, v in zip(stamps_ns, channels, values, strict=True):
        for closed, when in asm.feed(int(t), c, float(v)):
            rings.append(closed)
            times.append(when)
    if not asm.stats.complete:
        raise InputError(f"no complete ring: {len(asm.channels)} channels never all reported")
    return np.array(rings), np.array(times, dtype=np.int64), asm.channels, asm.stats


def _nat_item(item: tuple[Hashable, int]) -> tuple[object, ...]:
    return natural_key(item[0])


def natural_key(key: Hashable) -> tuple[object, ...]:
    """Sort key of a channel: its digits as numbers (``"sonar_10"`` after ``"sonar_9"``)."""
    import re

    parts = re.split(r"(\d+)", str(key))
    return tuple(int(p) if p.isdigit() else p for p in parts)
