"""ROS 1 bags, ROS 2 bags (SQLite3 or MCAP storage) and bare MCAP files, through ``rosbags``.

No ROS installation is needed. Two message types make scans:

- ``sensor_msgs/Range``: one topic per sonar, or one topic with a ``frame_id`` per sonar;
  readings are assembled into rings by time (:func:`habsom.io.rings.assemble_rings`), one
  channel per ``(topic, frame_id)``. Following REP 117, ``+inf`` (and NaN, and readings
  above ``max_range``) means no echo, ``-inf`` an object closer than ``min_range`` (read as
  0 m). Both type-store variants are read: with ``variance`` (ROS 2 Jazzy on) and without.
- ``sensor_msgs/LaserScan``: each scan reduced to ``options.sectors`` sectors over its field
  of view, the nearest valid return in each (:func:`habsom.io.rings.sectors`).

A ``nav_msgs/Odometry`` topic, where present, gives the position at each scan (linear
interpolation in time). Scan times are the messages' ``header.stamp`` (the bag's receive
time where a stamp is zero).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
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
from habsom.io.rings import assemble_rings, sector_angles, sectors
from habsom.io.sniff import check_magic, looks_like_ros

__all__ = ["LASER", "ODOMETRY", "RANGE", "READER", "open_bag"]

RANGE = "sensor_msgs/msg/Range"
LASER = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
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


def _range_value(msg: Any) -> float:
    r = float(msg.range)
    if r == -np.inf:
        return 0.0  # REP 117: closer than min_range
    if not np.isfinite(r) or r > float(msg.max_range):
        return float("inf")
    return r


class _RosReader:
    name = "ros"

    def sniff(self, path: Path) -> bool:
        return looks_like_ros(path)

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        with open_bag(path) as (reader, repairs):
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
                    "choose with --topic"
                )
            odom = [c for c in conns if c.msgtype == ODOMETRY]
            if options.odom_topic is not None:
                odom = [c for c in odom if c.topic == options.odom_topic]
                if not odom:
                    raise InputError(f"{path}: no nav_msgs/Odometry topic {options.odom_topic}")
            if len(odom) > 1:
                raise InputError(f"{path}: several odometry topics; choose with --odom-topic")
            de = _Deserialiser(reader)
            if LASER in kinds:
                values, stamps, angles = self._laser(reader, scan, de, options.sectors)
            else:
                values, stamps = self._ranges(reader, scan, de)
                angles = None
            xy = self._odometry(reader, odom[0], de, stamps) if odom else None
        notes = [f"{path.name}: {r}" for r in repairs]
        return ScanLog(values, "ranges", angles=angles, stamp_ns=stamps, xy=xy, notes=notes)

    @staticmethod
    def _laser(
        reader: AnyReader, conns: list[Any], de: _Deserialiser, n: int
    ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        rows: list[NDArray[np.float64]] = []
        stamps: list[int] = []
        angles: NDArray[np.float64] | None = None
        for conn, t, raw in reader.messages(connections=conns):
            m = de(raw, conn.msgtype)
            r = np.asarray(m.ranges, dtype=np.float64)
            rows.append(sectors(r, n, range_min=float(m.range_min), range_max=float(m.range_max)))
            stamps.append(_stamp(m, t))
            if angles is None:
                angles = sector_angles(
                    r.size,
                    n,
                    angle_min=float(m.angle_min),
                    angle_increment=float(m.angle_increment),
                )
        if not rows or angles is None:
            raise InputError("the LaserScan topic holds no messages")
        return np.array(rows), np.array(stamps, dtype=np.int64), angles

    @staticmethod
    def _ranges(
        reader: AnyReader, conns: list[Any], de: _Deserialiser
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        stamps: list[int] = []
        channels: list[tuple[str, str]] = []
        values: list[float] = []
        for conn, t, raw in reader.messages(connections=conns):
            m = de(raw, conn.msgtype)
            stamps.append(_stamp(m, t))
            channels.append((conn.topic, str(m.header.frame_id)))
            values.append(_range_value(m))
        if not values:
            raise InputError("the Range topics hold no messages")
        rings, times, _ = assemble_rings(stamps, channels, values)
        return rings, times

    @staticmethod
    def _odometry(
        reader: AnyReader, conn: Any, de: _Deserialiser, stamps: NDArray[np.int64]
    ) -> NDArray[np.float64] | None:
        t: list[int] = []
        xy: list[tuple[float, float]] = []
        for c, log_ns, raw in reader.messages(connections=[conn]):
            m = de(raw, c.msgtype)
            t.append(_stamp(m, log_ns))
            p = m.pose.pose.position
            xy.append((float(p.x), float(p.y)))
        if not t:
            return None
        ta = np.array(t, dtype=np.float64)
        a = np.array(xy)
        order = np.argsort(ta, kind="stable")
        ts = stamps.astype(np.float64)
        return np.column_stack(
            [np.interp(ts, ta[order], a[order, 0]), np.interp(ts, ta[order], a[order, 1])]
        )


READER = _RosReader()
