"""Novelty out as an MCAP file of ROS 2 messages (CDR, ``ros2msg`` schemas, ``rosbags``).

Channels, each message stamped with its scan's own time (log and publish time, ns), so
Foxglove or ``ros2 bag play`` shows the novelty in line with the robot's data:

=========================  ==================================  ==============================
topic                      type                                what
=========================  ==================================  ==============================
``/habsom/novelty``        ``std_msgs/msg/Float32``            novelty of each presented scan
``/habsom/winner``         ``std_msgs/msg/Int32``              the winning unit or node
``/habsom/winner_distance`` ``std_msgs/msg/Float32``           ``|x - w_c|`` to the winner
``/habsom/novel``          ``std_msgs/msg/Bool``               novelty at or above threshold
``/habsom/inputs``         ``std_msgs/msg/Float32MultiArray``  what the model saw
``/habsom/efficacy``       ``sensor_msgs/msg/Image``           the map's efficacies (32FC1)
=========================  ==================================  ==============================

With ``copy`` the input's own messages (a bag's ``/scan``, its odometry) go beside them,
converted to ROS 2 messages (:mod:`habsom.io.bag_copy`), so one file holds the scan and its
novelty together. Without it, ``/scan`` (``sensor_msgs/msg/LaserScan``, :func:`scan_message`)
holds the scans as the model's readers gave them (a laser's sectors, a ring's sensors), at
the bearings the reader measured: a 240-degree laser's 16 sectors span its 240 degrees
(``angle_min`` to ``angle_max``; Foxglove's own ``LaserScan`` schema calls them
``start_angle`` and ``end_angle``). ``habsom live --foxglove`` serves the same channels,
encoded alike.
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Iterable, Iterator
from functools import cache
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from habsom._atomic import atomic_path
from habsom.errors import InputError

__all__ = [
    "CHANNELS",
    "DISTANCE_TOPIC",
    "EFFICACY_TOPIC",
    "INPUTS_TOPIC",
    "NOVELTY_TOPIC",
    "NOVEL_TOPIC",
    "SCAN_TOPIC",
    "WINNER_TOPIC",
    "Record",
    "beam_layout",
    "efficacy_image",
    "msgdef",
    "result_records",
    "ros2_store",
    "scan_message",
    "scan_records",
    "write_mcap",
]

NOVELTY_TOPIC = "/habsom/novelty"
WINNER_TOPIC = "/habsom/winner"
DISTANCE_TOPIC = "/habsom/winner_distance"
NOVEL_TOPIC = "/habsom/novel"
INPUTS_TOPIC = "/habsom/inputs"
EFFICACY_TOPIC = "/habsom/efficacy"
#: The scans, as the model's reader gave them, at their measured bearings.
SCAN_TOPIC = "/scan"
LASER = "sensor_msgs/msg/LaserScan"
#: Beams of :func:`beam_layout`'s grid for bearings that are not evenly spaced (rad).
GRID_STEP = np.pi / 360

#: Every channel habsom writes: topic -> ROS 2 type.
CHANNELS: dict[str, str] = {
    NOVELTY_TOPIC: "std_msgs/msg/Float32",
    WINNER_TOPIC: "std_msgs/msg/Int32",
    DISTANCE_TOPIC: "std_msgs/msg/Float32",
    NOVEL_TOPIC: "std_msgs/msg/Bool",
    INPUTS_TOPIC: "std_msgs/msg/Float32MultiArray",
    EFFICACY_TOPIC: "sensor_msgs/msg/Image",
}


class Record(NamedTuple):
    """One message to write: its time first (records sort by time)."""

    time_ns: int
    topic: str
    msgtype: str
    schema: str
    data: bytes


@cache
def ros2_store() -> Any:
    """The ROS 2 type store habsom writes with (Jazzy)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def msgdef(msgtype: str, store: Any | None = None) -> str:
    """The ``ros2msg`` schema text of ``msgtype`` (its dependencies appended)."""
    text, _ = (store or ros2_store()).generate_msgdef(msgtype, ros_version=2)
    return str(text)


def _record(t: int, topic: str, msgtype: str, msg: Any) -> Record:
    store = ros2_store()
    data = bytes(store.serialize_cdr(msg, msgtype))
    return Record(int(t), topic, msgtype, msgdef(msgtype), data)


def _header(store: Any, t: int, frame: str = "habsom") -> Any:
    T = store.types
    stamp = T["builtin_interfaces/msg/Time"](sec=int(t) // 10**9, nanosec=int(t) % 10**9)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def efficacy_image(efficacy: NDArray[np.float64], t: int) -> Any:
    """The map's efficacies as a ``sensor_msgs/Image`` (``32FC1``): a SOM's grid row by row,
    a GWR's nodes as one row."""
    T = ros2_store().types
    e = np.asarray(efficacy, dtype="<f4")
    e = e.reshape(1, -1) if e.ndim != 2 else e
    rows, cols = e.shape
    return T["sensor_msgs/msg/Image"](
        header=_header(ros2_store(), t),
        height=rows,
        width=cols,
        encoding="32FC1",
        is_bigendian=0,
        step=4 * cols,
        data=np.frombuffer(np.ascontiguousarray(e).tobytes(), dtype=np.uint8),
    )


def beam_layout(
    angles: NDArray[np.float64] | None, n: int
) -> tuple[float, float, NDArray[np.int64]]:
    """Where ``n`` bearings go in a LaserScan: its ``angle_min``, ``angle_increment``, and
    the beam of each bearing.

    Evenly spaced bearings (a laser's sectors, an even ring, either way round) are the
    beams themselves. Others (a ring of uneven sensors) are put on the nearest beams of a
    grid :data:`GRID_STEP` apart over their span, the beams between them empty. Without
    bearings (``None``): an even ring from straight ahead, counter-clockwise.

    Examples
    --------
    >>> a0, da, beam = beam_layout(np.radians([-120.0, -105.0, -90.0]), 3)
    >>> round(float(np.degrees(a0))), round(float(np.degrees(da))), beam.tolist()
    (-120, 15, [0, 1, 2])
    >>> a0, da, beam = beam_layout(np.radians([0.0, 90.0, 270.0, 180.0]), 4)
    >>> beam.tolist()
    [0, 180, 540, 360]
    """
    if angles is None or len(angles) != n:
        return 0.0, 2 * np.pi / max(n, 1), np.arange(n, dtype=np.int64)
    a = np.unwrap(np.asarray(angles, dtype=np.float64))
    if n == 1:
        return float(a[0]), 0.0, np.zeros(1, dtype=np.int64)
    step = np.diff(a)
    da = float(step.mean())
    if da != 0 and np.allclose(step, da, rtol=1e-6, atol=1e-9):
        return float(a[0]), da, np.arange(n, dtype=np.int64)
    rel = np.mod(a - a[0], 2 * np.pi)
    gaps = np.diff(np.concatenate([np.sort(rel), [2 * np.pi]]))
    k = n - 1 - int(np.argmax(gaps[::-1]))  # the widest gap (the one back to the first in a tie)
    lo = float(a[0] + np.sort(rel)[(k + 1) % n])  # the span starts after it
    beam = np.rint(np.mod(a - lo, 2 * np.pi) / GRID_STEP).astype(np.int64)
    return lo, GRID_STEP, beam


def scan_message(
    ranges: NDArray[np.float64],
    angles: NDArray[np.float64] | None,
    t: int,
    max_range: float,
    *,
    frame: str = "laser",
) -> Any:
    """A ``sensor_msgs/LaserScan`` of one scan's ranges (m) at their bearings (rad).

    The beams are laid out by :func:`beam_layout`: a laser's sectors span its measured field
    of view; without bearings, the ranges are taken as an even ring from straight ahead. No
    echo (``inf``) is ``+inf``; a beam between uneven sensors, or a reading that is not
    valid, is NaN (REP 117).
    """
    store = ros2_store()
    T = store.types
    r = np.asarray(ranges, dtype=np.float64)
    n = r.size
    a0, da, beam = beam_layout(angles, n)
    out = np.full(int(beam.max()) + 1 if n else 0, np.nan, dtype=np.float32)
    # where two share a beam, the nearer wins: written last (no valid reading first)
    order = np.argsort(-np.where(np.isnan(r), np.inf, r), kind="stable")
    out[beam[order]] = r[order]
    stamp = T["builtin_interfaces/msg/Time"](sec=int(t) // 10**9, nanosec=int(t) % 10**9)
    return T[LASER](
        header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame),
        angle_min=a0,
        angle_max=a0 + da * max(len(out) - 1, 0),
        angle_increment=da,
        time_increment=0.0,
        scan_time=0.0,
        range_min=0.0,
        range_max=float(max_range),
        ranges=out,
        intensities=np.zeros(0, dtype=np.float32),
    )


def scan_records(scans: Iterable[Any], max_range: float) -> Iterator[Record]:
    """The ``/scan`` message of each scan (:class:`~habsom.io.stream.Scan`) that has a time,
    at the bearings it carries."""
    for s in scans:
        if s.stamp_ns is None or s.stamp_ns < 0:
            continue
        msg = scan_message(s.values, s.angles, s.stamp_ns, max_range)
        yield _record(s.stamp_ns, SCAN_TOPIC, LASER, msg)


def result_records(
    t: int,
    novelty: float,
    *,
    winner: int | None = None,
    distance: float | None = None,
    novel: bool | None = None,
    inputs: NDArray[np.float64] | None = None,
    efficacy: NDArray[np.float64] | None = None,
) -> list[Record]:
    """The messages of one presented scan, serialised (what is not given is left out)."""
    T = ros2_store().types
    out = [
        _record(t, NOVELTY_TOPIC, CHANNELS[NOVELTY_TOPIC], T["std_msgs/msg/Float32"](data=novelty))
    ]
    if winner is not None:
        out.append(
            _record(
                t, WINNER_TOPIC, CHANNELS[WINNER_TOPIC], T["std_msgs/msg/Int32"](data=int(winner))
            )
        )
    if distance is not None:
        msg = T["std_msgs/msg/Float32"](data=float(distance))
        out.append(_record(t, DISTANCE_TOPIC, CHANNELS[DISTANCE_TOPIC], msg))
    if novel is not None:
        out.append(
            _record(t, NOVEL_TOPIC, CHANNELS[NOVEL_TOPIC], T["std_msgs/msg/Bool"](data=bool(novel)))
        )
    if inputs is not None:
        layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        arr = T["std_msgs/msg/Float32MultiArray"](
            layout=layout, data=np.asarray(inputs, dtype=np.float32)
        )
        out.append(_record(t, INPUTS_TOPIC, CHANNELS[INPUTS_TOPIC], arr))
    if efficacy is not None:
        out.append(
            _record(t, EFFICACY_TOPIC, CHANNELS[EFFICACY_TOPIC], efficacy_image(efficacy, t))
        )
    return out


def write_mcap(
    path: str | os.PathLike[str],
    stamp_ns: NDArray[np.int64],
    novelty: NDArray[np.float64],
    inputs: NDArray[np.float64] | None = None,
    *,
    winners: NDArray[np.int64] | None = None,
    winner_distance: NDArray[np.float64] | None = None,
    threshold: float | None = None,
    efficacy: NDArray[np.float64] | None = None,
    copy: Iterable[Record] = (),
) -> None:
    """Write novelty (and what is given beside it) to ``path`` atomically.

    Parameters
    ----------
    stamp_ns, novelty : ndarray
        Time and novelty of each presented scan.
    inputs : ndarray of shape (n, dim), optional
    winners, winner_distance : ndarray, optional
    threshold : float, optional
        Write ``/habsom/novel``: ``novelty >= threshold``.
    efficacy : ndarray, optional
        The map's efficacies after the run, written once at the last scan's time.
    copy : iterable of Record
        Messages of the input to copy beside the outputs, in time order.

    Raises
    ------
    InputError
        A time before 0 ns (MCAP times are unsigned nanoseconds since 1970).
    """
    from mcap.writer import CompressionType, Writer

    if len(stamp_ns) and int(np.min(stamp_ns)) < 0:
        raise InputError(
            f"cannot write {path}: MCAP times are nanoseconds from 0 (1970), and this log's "
            f"times start at {int(np.min(stamp_ns)) / 1e9:.6g} s: write a .csv instead"
        )

    def outputs() -> Iterator[Record]:
        n = len(novelty)
        for k, (t, v) in enumerate(zip(stamp_ns.tolist(), novelty.tolist(), strict=True)):
            yield from result_records(
                t,
                v,
                winner=None if winners is None else int(winners[k]),
                distance=None if winner_distance is None else float(winner_distance[k]),
                novel=None if threshold is None else bool(v >= threshold),
                inputs=None if inputs is None else inputs[k],
                efficacy=efficacy if (efficacy is not None and k == n - 1) else None,
            )

    with atomic_path(path) as tmp, tmp.open("wb") as fh:
        w = Writer(fh, compression=CompressionType.NONE)
        w.start(profile="ros2", library="habsom")
        schemas: dict[tuple[str, str], int] = {}
        channels: dict[tuple[str, int], int] = {}
        seq: dict[int, int] = {}
        for rec in heapq.merge(outputs(), copy, key=lambda r: r.time_ns):
            sid = schemas.get((rec.msgtype, rec.schema))
            if sid is None:
                sid = w.register_schema(rec.msgtype, "ros2msg", rec.schema.encode())
                schemas[(rec.msgtype, rec.schema)] = sid
            cid = channels.get((rec.topic, sid))
            if cid is None:
                cid = w.register_channel(rec.topic, "cdr", sid)
                channels[(rec.topic, sid)] = cid
            seq[cid] = seq.get(cid, -1) + 1
            w.add_message(
                cid,
                log_time=rec.time_ns,
                data=rec.data,
                publish_time=rec.time_ns,
                sequence=seq[cid],
            )
        w.finish()  # type: ignore[no-untyped-call]  # mcap ships no annotation here
