"""Scans one at a time: what every reader yields, and the pieces that join a stream.

A :class:`ScanStream` is an iterator of :class:`Scan` records with what the source knows
about all of them (the kind of values, the sensors' bearings, notes for the user).
:func:`iter_scans` opens any readable log as a stream; :func:`collect` turns a stream back
into a whole :class:`~habsom.io.log.ScanLog` (the batch readers are built this way, so a
stream and a whole log hold the same numbers). :class:`OdometryJoin` puts the robot's
position beside each scan as odometry messages arrive.
"""

from __future__ import annotations

import bisect
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.log import Kind, ScanLog

__all__ = ["OdometryJoin", "Scan", "ScanStream", "collect", "iter_scans", "log_scans"]


@dataclass(frozen=True)
class Scan:
    """One scan of a sensor ring.

    Attributes
    ----------
    values : ndarray of float64, shape (n_sensors,)
        Ranges (m) or inputs, as the stream's ``kind`` says.
    stamp_ns : int, optional
        Time of the scan (ns).
    xy : tuple of float, optional
        Odometry position (m).
    distance_m : float, optional
        Path length travelled (m), where the source records it directly.
    angles : ndarray of float64, shape (n_sensors,), optional
        Bearing of each value (rad, counter-clockwise from the robot's front): a laser's
        sector centres, a ring's sensors; ``None`` where the source does not know them.
        The scans of one stream share one array where the bearings do not change.
    """

    values: NDArray[np.float64]
    stamp_ns: int | None = None
    xy: tuple[float, float] | None = None
    distance_m: float | None = None
    angles: NDArray[np.float64] | None = None


@dataclass
class ScanStream:
    """Scans of one source, in time order, and what holds for all of them.

    Iterate it once. ``angles`` may be learnt from the first scan (a LaserScan's field of
    view), and ``notes`` grow while it is read: look at them once it is exhausted. Each
    scan of :func:`iter_scans` carries the bearings too (:attr:`Scan.angles`), so a
    consumer that sees only the scans draws them where they were measured.

    Attributes
    ----------
    scans : iterator of Scan
    kind : {"ranges", "inputs"}
    angles : ndarray, optional
        Bearing of each sensor (rad, counter-clockwise from the front).
    notes : list of str
    labels : dict of str to list of str
        Per-scan non-numeric columns, where the source is a table read whole.
    times_checked : bool
        The reader checks the times itself (:mod:`habsom.io.times`), so
        :func:`iter_scans` does not check them again.
    """

    scans: Iterator[Scan]
    kind: Kind
    angles: NDArray[np.float64] | None = None
    notes: list[str] = field(default_factory=list)
    labels: dict[str, list[str]] = field(default_factory=dict)
    times_checked: bool = False
    _close: Callable[[], None] | None = None

    def __iter__(self) -> Iterator[Scan]:
        return self.scans

    def __next__(self) -> Scan:
        return next(self.scans)

    def close(self) -> None:
        """Release the source (an open bag) before the stream is exhausted."""
        if self._close is not None:
            self._close()

    def __enter__(self) -> ScanStream:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def log_scans(log: ScanLog) -> ScanStream:
    """A whole log as a stream of its rows."""

    def rows() -> Iterator[Scan]:
        st, xy, d = log.stamp_ns, log.xy, log.distance_m
        for i in range(len(log.values)):
            yield Scan(
                log.values[i],
                None if st is None else int(st[i]),
                None if xy is None else (float(xy[i, 0]), float(xy[i, 1])),
                None if d is None else float(d[i]),
                log.angles,
            )

    return ScanStream(rows(), log.kind, log.angles, list(log.notes), dict(log.labels))


def collect(stream: ScanStream) -> ScanLog:
    """Read a stream to its end into one :class:`~habsom.io.log.ScanLog`.

    Raises
    ------
    InputError
        The stream holds no scans, or some scans have a time or position and others not.
    """
    scans = list(stream)
    if not scans:
        raise InputError("the log holds no scans")

    def column(get: Callable[[Scan], object], what: str) -> list[object] | None:
        got = [get(s) for s in scans]
        missing = sum(g is None for g in got)
        if missing == len(got):
            return None
        if missing:
            raise InputError(f"{missing} of {len(got)} scans have no {what}")
        return got

    angles = stream.angles if stream.angles is not None else scans[0].angles
    st = column(lambda s: s.stamp_ns, "time")
    xy = column(lambda s: s.xy, "position")
    d = column(lambda s: s.distance_m, "distance")
    return ScanLog(
        np.array([s.values for s in scans], dtype=np.float64),
        stream.kind,
        angles=angles,
        stamp_ns=None if st is None else np.array(st, dtype=np.int64),
        xy=None if xy is None else np.array(xy, dtype=np.float64),
        distance_m=None if d is None else np.array(d, dtype=np.float64),
        labels=stream.labels,
        notes=stream.notes,
    )


def iter_scans(
    path: str | os.PathLike[str], fmt: str = "auto", options: object | None = None
) -> ScanStream:
    """Open a log in any known format as a stream of scans.

    A format module with an ``iter_scans(path, options)`` streams from the file (ROS bags
    and MCAP: one message at a time); the others are read whole and then yielded row by
    row. Errors are those of :func:`habsom.io.read_log`, and so are the warnings of broken
    time (:mod:`habsom.io.times`); a streamed log's come once it is read to its end.
    """
    from habsom.io.files import check_input
    from habsom.io.formats import ReadOptions, _reader, detect_format, guarded, read_checked
    from habsom.io.times import TimeCheck

    p = check_input(path)  # a stream is refused before anything is opened
    name = detect_format(p) if fmt == "auto" else fmt
    opts = options if isinstance(options, ReadOptions) else ReadOptions()
    reader = _reader(name)
    streaming = getattr(reader, "iter_scans", None)
    if streaming is None:
        return log_scans(read_checked(p, name, opts))
    stream: ScanStream = guarded(p, name, lambda: streaming(p, opts))
    inner = stream.scans
    times = TimeCheck()

    def checked() -> Iterator[Scan]:
        it = iter(inner)
        while True:
            got = guarded(p, name, lambda: next(it, None))
            if got is None:
                if not stream.times_checked:
                    times.warn(p.name)  # once the whole log is read
                return
            if got.stamp_ns is not None and not stream.times_checked:
                times.add(got.stamp_ns)
            if got.angles is None and stream.angles is not None:
                got = replace(got, angles=stream.angles)  # a reader that knows them once
            yield got

    stream.scans = checked()  # the same object: the reader fills in angles and notes
    return stream


class OdometryJoin:
    """Put the odometry position beside each scan, by linear interpolation in time.

    Positions are interpolated with :func:`numpy.interp` over the recent odometry (the last
    ``history`` messages, in stamp order), held at the ends. With ``wait=True`` (logs) a
    scan waits for the first odometry message at or after its time, so every scan gets the
    value a whole-log interpolation gives; with ``wait=False`` (a live robot) it is released
    at once, with the latest position where none is newer.

    Examples
    --------
    >>> j = OdometryJoin()
    >>> j.scan(Scan(np.zeros(1), 15))
    []
    >>> j.odometry(10, 0.0, 0.0), [s.xy for s in j.odometry(20, 1.0, 0.0)]
    ([], [(0.5, 0.0)])
    """

    def __init__(self, *, wait: bool = True, history: int = 256) -> None:
        self.wait = wait
        self.history = history
        self._t: list[int] = []
        self._x: list[float] = []
        self._y: list[float] = []
        self._pending: list[Scan] = []

    def odometry(self, stamp_ns: int, x: float, y: float) -> list[Scan]:
        """Add one odometry position; the scans it releases."""
        k = bisect.bisect_right(self._t, stamp_ns)
        self._t.insert(k, stamp_ns)
        self._x.insert(k, x)
        self._y.insert(k, y)
        if len(self._t) > self.history:
            del self._t[0], self._x[0], self._y[0]
        last = self._t[-1]
        n = 0  # release the waiting scans in order, up to the first one still ahead
        while n < len(self._pending) and self._pending[n].stamp_ns <= last:  # type: ignore[operator]
            n += 1
        ready, self._pending = self._pending[:n], self._pending[n:]
        return [self._placed(s) for s in ready]

    def scan(self, scan: Scan) -> list[Scan]:
        """Add one scan; the scans released (this one, unless it waits)."""
        if scan.stamp_ns is None:
            raise InputError("a scan without a time cannot be joined with odometry")
        if self.wait and (not self._t or scan.stamp_ns > self._t[-1] or self._pending):
            self._pending.append(scan)
            return []
        return [self._placed(scan)] if self._t else [scan]

    def flush(self) -> list[Scan]:
        """The scans still waiting, placed at the latest position (none if no odometry came)."""
        pending, self._pending = self._pending, []
        return [self._placed(s) if self._t else s for s in pending]

    def _placed(self, scan: Scan) -> Scan:
        t = np.array(self._t, dtype=np.float64)
        ts = float(scan.stamp_ns)  # type: ignore[arg-type]  # checked in scan()
        x = float(np.interp(ts, t, np.array(self._x)))
        y = float(np.interp(ts, t, np.array(self._y)))
        return replace(scan, xy=(x, y))
