"""ROS 1 bags, ROS 2 bags (SQLite3 or MCAP storage) and bare MCAP files, through ``rosbags``.

No ROS installation is needed. Two message types make scans:

- ``sensor_msgs/Range``: one topic per sonar, or one topic with a ``frame_id`` per sonar;
  readings are assembled into rings by time (:func:`habsom.io.rings.assemble_rings`), one
  channel per ``(topic, frame_id)``. Following REP 117, ``+inf`` (and NaN, and readings
  above ``max_range``) means no echo, ``-inf`` an object closer than ``min_range`` (read as
  0 m). Both type-store variants are read: with ``variance`` (ROS 2 Jazzy on) and without.
- ``sensor_msgs/LaserScan``: each scan reduced to ``options.sectors`` sectors over its field
  of view, the nearest valid return in each (:func:`habsom.io.rings.sectors`).

Each scan carries its bearings (:attr:`habsom.io.stream.Scan.angles`): a LaserScan's
sector centres, from its ``angle_min`` and ``angle_increment``; a Range ring's sensors, from
the mounting of their frames in the bag's transforms (``/tf_static`` or ``/tf``,
``tf2_msgs/TFMessage``: the yaws from each sonar's frame up to the robot's, summed). A ring
whose frames the transforms do not all place has no bearings (``None``: unknown).

A ``nav_msgs/Odometry`` topic, where present, gives the position at each scan (linear
interpolation in time). Scan times are the messages' ``header.stamp`` (the bag's receive
time where a stamp is zero).
"""

from __future__ import annotations

from collections.abc import Hashable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.highlevel import AnyReader
from rosbags.highlevel.anyreader import AnyReaderError
from rosbags.typesys import Stores, get_typestore

from habsom.errors import InputError
from habsom.io._ros1 import TolerantReader
from habsom.io.formats import ReadOptions
from habsom.io.log import ScanLog
from habsom.io.rings import RingAssembler, natural_key, ring_channels, sector_angles, sectors
from habsom.io.sniff import check_magic, looks_like_ros
from habsom.io.stream import OdometryJoin, Scan, ScanStream, collect

__all__ = [
    "LASER",
    "ODOMETRY",
    "RANGE",
    "READER",
    "TRANSFORMS",
    "laser_angles",
    "laser_values",
    "mount_bearings",
    "open_bag",
    "range_value",
    "ring_bearings",
    "stamp_of",
]

RANGE = "sensor_msgs/msg/Range"
LASER = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
TRANSFORMS = "tf2_msgs/msg/TFMessage"
# Where a ROS 2 bag embeds no definitions: try Humble's Range (no variance), then Jazzy's.
_STORES = (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY)


@contextmanager
def open_bag(path: Path) -> Iterator[tuple[AnyReader, list[str]]]:
    """An open :class:`~rosbags.highlevel.AnyReader` and the repairs its reader made.

    ROS 1 bags are opened with :class:`habsom.io._ros1.TolerantReader`.
    """
    try:
        check_magic(path)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    reader = AnyReader([path], default_typestore=get_typestore(_STORES[0]))
    repairs: list[str] = []
    if not reader.is2:
        tolerant = TolerantReader(path)
        reader.readers = [tolerant]
        repairs = tolerant.repairs
    with reader:
        yield reader, repairs


def _stamp(msg: Any, log_ns: int) -> int:
    s = msg.header.stamp
    ns = int(s.sec) * 10**9 + int(s.nanosec)
    return ns if ns > 0 else log_ns


class _Deserialiser:
    """``reader.deserialize``, falling back to the other ROS 2 ``Range`` variant."""

    def __init__(self, reader: AnyReader) -> None:
        self.reader = reader
        self.fallback: list[Any] = [] if not reader.is2 else [get_typestore(s) for s in _STORES]

    def __call__(self, raw: bytes, msgtype: str) -> Any:
        try:
            return self.reader.deserialize(raw, msgtype)
        except AnyReaderError:
            for store in self.fallback:
                try:
                    return store.deserialize_cdr(raw, msgtype)
                except Exception:  # the next variant may fit
                    continue
            raise


def laser_angles(msg: Any, n: int) -> NDArray[np.float64]:
    """Bearing of the centre of each of the ``n`` sectors of a LaserScan (rad)."""
    return sector_angles(
        len(msg.ranges),
        n,
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
    )


def laser_values(msg: Any, n: int) -> NDArray[np.float64]:
    """One LaserScan reduced to ``n`` sectors (:func:`habsom.io.rings.sectors`)."""
    r = np.asarray(msg.ranges, dtype=np.float64)
    return sectors(r, n, range_min=float(msg.range_min), range_max=float(msg.range_max))


def range_value(msg: Any) -> float:
    """One ``sensor_msgs/Range`` reading under REP 117, in metres.

    ``+inf`` (nothing in range) and readings above ``max_range`` are no echo (``+inf``);
    ``-inf`` (too close) reads 0 m; NaN (no valid reading) stays NaN, which the inputs take
    as no echo (:func:`habsom.ranges_to_inputs` with ``nan="no-echo"``).
    """
    r = float(msg.range)
    if r == -np.inf:
        return 0.0
    if np.isnan(r):
        return r
    if r > float(msg.max_range):
        return float("inf")
    return r


def stamp_of(msg: Any, fallback_ns: int) -> int:
    """A message's ``header.stamp`` (ns), or ``fallback_ns`` where the stamp is zero."""
    return _stamp(msg, fallback_ns)


class _RosReader:
    name = "ros"

    def sniff(self, path: Path) -> bool:
        return looks_like_ros(path)

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        stream = self.iter_scans(path, options)
        with stream:
            return collect(stream)

    def iter_scans(self, path: Path, options: ReadOptions) -> ScanStream:
        """The bag's scans one at a time, the bag open until the stream ends or closes."""
        stack = ExitStack()
        reader, repairs = stack.enter_context(open_bag(path))
        try:
            notes = [f"{path.name}: {r}" for r in repairs]
            scan, odom = _select(path, reader, options, notes)
            de = _Deserialiser(reader)
            laser = scan[0].msgtype == LASER
            channels: list[Hashable] = []
            mounts: dict[str, float] = {}
            if not laser:
                channels, strays, median, mounts = _range_channels(reader, scan, de)
                for c, k in strays.items():
                    notes.append(
                        f"{path.name}: {_name(c)} left out of the ring, its {k} reading"
                        f"{'s' if k > 1 else ''} dropped: a sonar of the ring reports "
                        f"{median:g} times"
                    )
        except BaseException:
            stack.close()
            raise
        stream = ScanStream(iter(()), "ranges", notes=notes, _close=stack.close)
        stream.scans = self._scans(reader, scan, odom, de, options, channels, stream, stack)
        if not laser:
            stream.angles = ring_bearings(sorted(channels, key=natural_key), mounts)
        return stream

    @staticmethod
    def _scans(
        reader: AnyReader,
        scan: list[Any],
        odom: list[Any],
        de: _Deserialiser,
        options: ReadOptions,
        channels: list[Hashable],
        stream: ScanStream,
        stack: ExitStack,
    ) -> Iterator[Scan]:
        laser = scan[0].msgtype == LASER
        join = OdometryJoin(wait=True, history=1 << 62) if odom else None
        rings = None if laser else RingAssembler(channels)
        bearings = _Bearings(options.sectors)
        odom_topics = {c.topic for c in odom}
        n = 0
        total = sum(int(getattr(c, "msgcount", 0) or 0) for c in [*scan, *odom])
        every = max(1, total // 200)
        report = options.progress if total else None

        def joined(s: Scan) -> list[Scan]:
            return [s] if join is None else join.scan(s)

        try:
            for k, (conn, t, raw) in enumerate(reader.messages(connections=[*scan, *odom])):
                if report is not None and k % every == 0:
                    report(k, total)
                m = de(raw, conn.msgtype)
                if conn.topic in odom_topics and conn.msgtype == ODOMETRY:
                    assert join is not None
                    p = m.pose.pose.position
                    out = join.odometry(_stamp(m, t), float(p.x), float(p.y))
                elif laser:
                    angles = bearings.of(m)
                    if stream.angles is None:
                        stream.angles = angles
                    out = joined(
                        Scan(laser_values(m, options.sectors), _stamp(m, t), angles=angles)
                    )
                else:
                    assert rings is not None
                    closed = rings.feed(
                        _stamp(m, t), (conn.topic, str(m.header.frame_id)), range_value(m)
                    )
                    out = [s for ring, when in closed for s in joined(Scan(ring, when))]
                for s in out:
                    n += 1
                    yield s
            last = None if rings is None else rings.flush()
            if last is not None:
                for s in joined(Scan(last[0], last[1])):
                    n += 1
                    yield s
            if join is not None:
                for s in join.flush():
                    n += 1
                    yield s
            if report is not None:
                report(total, total)
            if rings is not None:
                stream.notes.extend(f"{note}" for note in rings.stats.notes())
                if not rings.stats.complete:
                    raise InputError(
                        f"no complete ring: {len(rings.channels)} channels never all reported"
                    )
            if not n:
                what = "LaserScan topic" if laser else "Range topics"
                raise InputError(f"the {what} hold{'s' if laser else ''} no messages")
        finally:
            stack.close()


class _Bearings:
    """The sector bearings of each LaserScan, worked out again only where its field of view
    changes (the scans of one laser share one array)."""

    def __init__(self, sectors: int) -> None:
        self.sectors = sectors
        self._key: tuple[float, float, int] | None = None
        self._angles: NDArray[np.float64] | None = None

    def of(self, msg: Any) -> NDArray[np.float64]:
        key = (float(msg.angle_min), float(msg.angle_increment), len(msg.ranges))
        if key != self._key or self._angles is None:
            self._key, self._angles = key, laser_angles(msg, self.sectors)
        return self._angles


def _select(
    path: Path, reader: AnyReader, options: ReadOptions, notes: list[str]
) -> tuple[list[Any], list[Any]]:
    """The scan connections and the odometry connection (or none) to read.

    Several odometry topics and none chosen: no odometry is read (it may not be needed) and
    a note lists them; the one read is named in a note.
    """
    conns = reader.connections
    scan = [c for c in conns if c.msgtype in (RANGE, LASER)]
    if options.topics:
        missing = set(options.topics) - {c.topic for c in conns}
        if missing:
            raise InputError(
                f"{path}: no topic {', '.join(sorted(missing))}; topics are "
                + ", ".join(f"{c.topic} ({c.msgtype})" for c in conns)
            )
        scan = [c for c in scan if c.topic in options.topics]
    kinds = {c.msgtype for c in scan}
    if not scan:
        raise InputError(
            f"{path}: no sensor_msgs/Range or LaserScan topic"
            + (f" among {', '.join(options.topics)}" if options.topics else "")
            + "; topics are "
            + (", ".join(f"{c.topic} ({c.msgtype})" for c in conns) or "none")
        )
    if len(kinds) > 1 or (LASER in kinds and len({c.topic for c in scan}) > 1):
        raise InputError(
            f"{path}: several scan topics ({', '.join(sorted({c.topic for c in scan}))}); "
            "choose one with `topics`"
        )
    odom = [c for c in conns if c.msgtype == ODOMETRY]
    odom_topics = sorted({c.topic for c in odom})
    if options.odom_topic is not None:
        odom = [c for c in odom if c.topic == options.odom_topic]
        if not odom:
            raise InputError(
                f"{path}: no nav_msgs/Odometry topic {options.odom_topic}; odometry topics "
                f"are {', '.join(odom_topics) or 'none'}"
            )
    elif len(odom_topics) > 1:
        notes.append(
            f"{path.name}: several nav_msgs/Odometry topics ({', '.join(odom_topics)}): none "
            "read; choose one with --odom-topic where odometry is needed (--every-m)"
        )
        odom = []
    if odom:
        notes.append(f"{path.name}: odometry from {odom[0].topic}")
    return scan, odom


def _range_channels(
    reader: AnyReader, scan: list[Any], de: _Deserialiser
) -> tuple[list[Hashable], dict[Hashable, int], float, dict[str, float]]:
    """A first pass over the Range messages (and the bag's transforms): the ring's
    channels, the stray ones, the median channel's number of readings, and the bearing of
    each frame the transforms place (:func:`mount_bearings`)."""
    seen: list[Hashable] = []
    tf = [c for c in reader.connections if c.msgtype == TRANSFORMS]
    edges: dict[str, tuple[str, float]] = {}
    moving: set[str] = set()  # frames whose transform changes (the robot in odom): not a mount
    for conn, _t, raw in reader.messages(connections=[*scan, *tf]):
        msg = de(raw, conn.msgtype)
        if conn.msgtype == TRANSFORMS:
            for x in msg.transforms:
                q = x.transform.rotation
                yaw = float(np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2)))
                child, parent = str(x.child_frame_id), str(x.header.frame_id)
                if edges.setdefault(child, (parent, yaw)) != (parent, yaw):
                    moving.add(child)
            continue
        seen.append((conn.topic, str(msg.header.frame_id)))
    if not seen:
        raise InputError("the Range topics hold no messages")
    ring, strays = ring_channels(seen)
    counts = [seen.count(c) for c in ring]
    fixed = {c: e for c, e in edges.items() if c not in moving}
    return ring, strays, float(np.median(counts)), mount_bearings(fixed)


def mount_bearings(edges: dict[str, tuple[str, float]]) -> dict[str, float]:
    """The bearing of each frame in its tree's root frame (rad): the yaws of its transforms
    up to the root, summed (``edges``: child frame -> (parent frame, yaw)). Frames whose
    chain loops are left out.

    Examples
    --------
    >>> mount_bearings({"sonar_1": ("ring", 0.5), "ring": ("base_link", 1.0)})
    {'sonar_1': 1.5, 'ring': 1.0}
    """
    out: dict[str, float] = {}
    for frame in edges:
        yaw, at, hops = 0.0, frame, 0
        while at in edges and hops <= len(edges):
            at, step = edges[at]
            yaw, hops = yaw + step, hops + 1
        if hops <= len(edges):
            out[frame] = yaw
    return out


def ring_bearings(channels: list[Hashable], mounts: dict[str, float]) -> NDArray[np.float64] | None:
    """The bearing of each channel of a Range ring from its frame's mounting, in column
    order; ``None`` unless the transforms place every channel's frame."""
    frames = [c[1] if isinstance(c, tuple) else str(c) for c in channels]
    if not frames or any(f not in mounts for f in frames):
        return None
    return np.array([mounts[f] for f in frames], dtype=np.float64)


def _name(channel: Hashable) -> str:
    if isinstance(channel, tuple) and len(channel) == 2:
        topic, frame = channel
        return f"{topic} (frame {frame!r})" if frame else str(topic)
    return str(channel)


READER = _RosReader()
