"""A stand-in robot: a log's scans published on ROS 2 topics, as a robot's drivers send them.

:class:`ScanPublisher` turns the scans a reader yields (:func:`habsom.io.stream.iter_scans`)
into ROS 2 messages and publishes them on a transport (:func:`habsom.transports.open_transport`):
a ``sensor_msgs/msg/LaserScan`` per scan, or, for a sonar ring, one ``sensor_msgs/msg/Range``
per sonar (frame ``sonar_<i>``, all on one topic, all stamped with the ring's time), and a
``nav_msgs/msg/Odometry`` before each scan where the log has positions (no odometry topic
at all for a log without). The transports give them ROS 2's topic names, types and type
hashes, so ``habsom live --source dds|zenoh`` (or any ROS 2 node) reads them as it reads a
robot.

:func:`replay` paces them at the log's rate (times ``speed``, or as fast as possible),
after waiting for a subscriber to the scan topic, so that a listener started second does
not miss the first scans. Scans keep the log's times in their headers; a log whose clock
starts at 0 is stamped from this computer's clock (ROS 2 reads a stamp of 0 as none).

What crosses the wire is what ``habsom live`` reads back: the log's readings as the reader
gives them (a LaserScan already reduced to its sectors, one beam per sector from the
first sector's bearing), as ``float32`` (ROS 2's type for ranges; a log of ``float32``
readings, a ROS bag's, goes through unchanged). ``range_min`` is 0 and ``range_max`` the
largest ``float32``, since a log does not say its sensor's limits: every reading arrives as
the reader gave it, ``+inf`` (no echo) and NaN (no valid reading) included. A reading of
0 m (too close) arrives as 0 in a Range, but a LaserScan consumer reads 0 as an invalid
beam: replay a sonar log with ``scan_type="range"``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np

from habsom import defaults
from habsom.errors import ParameterError
from habsom.io.stream import Scan, ScanStream
from habsom.transports._ros import resolve_topic, typestore
from habsom.transports.base import Transport, TransportError

__all__ = [
    "Publishing",
    "ReplayStats",
    "ScanPublisher",
    "check_pace",
    "matched_subscribers",
    "open_robot_transport",
    "replay",
    "replay_log",
]

LASER = "sensor_msgs/msg/LaserScan"
RANGE = "sensor_msgs/msg/Range"
ODOMETRY = "nav_msgs/msg/Odometry"
ScanType = Literal["laser", "range"]
SCAN_TYPES: dict[str, str] = {"laser": LASER, "range": RANGE}

_FLOAT32_MAX = float(np.finfo(np.float32).max)
#: After a subscriber has matched, the time given to the other side to match us too
#: (discovery runs both ways; a best-effort reader drops samples of a writer it has not
#: matched yet).
SETTLE_S = 0.5
#: How long the odometry topic may take to be matched after the scan topic was.
ODOM_GRACE_S = 2.0


class Publishing(Protocol):
    """The side of a transport (:class:`~habsom.transports.base.Transport`) that publishes."""

    def advertise(self, topic: str, msgtype: str) -> None:
        """Announce that ``msgtype`` messages will be published on ``topic``."""
        ...

    def publish(self, topic: str, msgtype: str, msg: Any) -> None:
        """Publish ``msg`` (a ``rosbags`` message object) on ``topic``."""
        ...


def matched_subscribers(transport: Any, topic: str) -> int:
    """How many subscriptions our publisher of ``topic`` is matched with now (0 when unknown).

    DDS: the writer's matched readers. Zenoh: 1 while some subscriber's key expression
    matches the publisher's, else 0 (Zenoh does not count them).
    """
    name = resolve_topic(topic)
    writer = getattr(transport, "_writers", {}).get(name)  # DdsTransport
    if writer is not None:
        return len(writer.get_matched_subscriptions())
    entry = getattr(transport, "_publishers", {}).get(name)  # ZenohTransport
    if entry is not None:
        return int(bool(entry[0].matching_status.matching))
    return 0


class ScanPublisher:
    """Publish scans as ROS 2 messages on a transport.

    Parameters
    ----------
    transport : Publishing
        An open transport (its publishers are declared here), or anything that has its
        ``advertise`` and ``publish``.
    scan_type : {"laser", "range"}
        ``sensor_msgs/msg/LaserScan`` per scan, or one ``sensor_msgs/msg/Range`` per sensor.
    scan_topic : str
        Where the scans go (default ``/scan``, as ``habsom live`` listens).
    odom_topic : str, optional
        Where ``nav_msgs/msg/Odometry`` goes for scans with a position (``None``: nowhere).
    angles : ndarray, optional
        The sensors' bearings (rad); a LaserScan starts at the first and steps by the mean
        step. Without them, an even full ring from 0.
    distro : str
        ROS 2 distribution whose message definitions to build with (the transport's).
    frame_id : str
        Frame of the LaserScan (``laser``); Range frames are ``sonar_<i>``.
    """

    def __init__(
        self,
        transport: Publishing,
        *,
        scan_type: ScanType = "laser",
        scan_topic: str = "/scan",
        odom_topic: str | None = "/odom",
        angles: Any = None,
        distro: str = defaults.DISTRO,
        frame_id: str = "laser",
    ) -> None:
        if scan_type not in SCAN_TYPES:
            raise ParameterError(f"scan_type={scan_type!r}: 'laser' or 'range'")
        self.transport = transport
        self.scan_type = scan_type
        self.msgtype = SCAN_TYPES[scan_type]
        self.scan_topic = resolve_topic(scan_topic)
        self.odom_topic = None if odom_topic is None else resolve_topic(odom_topic)
        self.angles = None if angles is None else np.asarray(angles, dtype=np.float64)
        self.frame_id = frame_id
        self._types = typestore(distro).types
        self.scans = 0
        self.odometry = 0
        self.too_close = 0  # 0 m readings in LaserScans (read as invalid beams)
        transport.advertise(self.scan_topic, self.msgtype)
        if self.odom_topic is not None:
            transport.advertise(self.odom_topic, ODOMETRY)

    # -- messages ---------------------------------------------------------------------------

    def _header(self, stamp_ns: int, frame: str) -> Any:
        t = self._types
        stamp = t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        return t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def laser_scan(self, scan: Scan, stamp_ns: int) -> Any:
        """The LaserScan of one scan: one beam per reading."""
        r = np.asarray(scan.values, dtype=np.float32)
        n = r.size
        a = self.angles
        if a is not None and a.size == n:
            a0, da = float(a[0]), float(a[-1] - a[0]) / max(n - 1, 1)
        else:
            a0, da = 0.0, 2 * math.pi / max(n, 1)
        self.too_close += int(np.count_nonzero(r == 0))
        return self._types[LASER](
            header=self._header(stamp_ns, self.frame_id),
            angle_min=np.float32(a0),
            angle_max=np.float32(a0 + da * (n - 1)),
            angle_increment=np.float32(da),
            time_increment=np.float32(0.0),
            scan_time=np.float32(0.0),
            range_min=np.float32(0.0),
            range_max=np.float32(_FLOAT32_MAX),
            ranges=r,
            intensities=np.zeros(0, dtype=np.float32),
        )

    def ranges(self, scan: Scan, stamp_ns: int) -> list[Any]:
        """The Range messages of one ring: one per sensor, frame ``sonar_<i>``."""
        t = self._types[RANGE]
        n = scan.values.size
        fov = np.float32(2 * math.pi / max(n, 1))
        return [
            t(
                header=self._header(stamp_ns, f"sonar_{i}"),
                radiation_type=t.ULTRASOUND,
                field_of_view=fov,
                min_range=np.float32(0.0),
                max_range=np.float32(_FLOAT32_MAX),
                range=np.float32(v),
                variance=np.float32(0.0),
            )
            for i, v in enumerate(np.asarray(scan.values, dtype=np.float64))
        ]

    def odometry_msg(self, xy: tuple[float, float], stamp_ns: int) -> Any:
        """The Odometry of one position (no heading in a log: facing +x)."""
        t, g = self._types, "geometry_msgs/msg/"
        zero = t[g + "Vector3"](x=0.0, y=0.0, z=0.0)
        return t[ODOMETRY](
            header=self._header(stamp_ns, "odom"),
            child_frame_id="base_link",
            pose=t[g + "PoseWithCovariance"](
                pose=t[g + "Pose"](
                    position=t[g + "Point"](x=float(xy[0]), y=float(xy[1]), z=0.0),
                    orientation=t[g + "Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                ),
                covariance=np.zeros(36),
            ),
            twist=t[g + "TwistWithCovariance"](
                twist=t[g + "Twist"](linear=zero, angular=zero), covariance=np.zeros(36)
            ),
        )

    # -- publishing -------------------------------------------------------------------------

    def publish(self, scan: Scan, stamp_ns: int | None = None) -> None:
        """Publish one scan (its odometry first), stamped with its time (or ``stamp_ns``)."""
        stamp = scan.stamp_ns if stamp_ns is None else stamp_ns
        if stamp is None:
            stamp = time.time_ns()
        if stamp < 0:
            raise TransportError(f"a scan stamped {stamp} ns cannot be sent (before 1970)")
        if self.odom_topic is not None and scan.xy is not None:
            self.transport.publish(self.odom_topic, ODOMETRY, self.odometry_msg(scan.xy, stamp))
            self.odometry += 1
        if self.scan_type == "laser":
            self.transport.publish(self.scan_topic, LASER, self.laser_scan(scan, stamp))
        else:
            for msg in self.ranges(scan, stamp):
                self.transport.publish(self.scan_topic, RANGE, msg)
        self.scans += 1

    def wait_for_subscriber(
        self, timeout_s: float, stop: threading.Event | None = None, poll_s: float = 0.05
    ) -> bool:
        """Wait up to ``timeout_s`` for a subscription to the scan topic; whether one came.

        Once it has come, the odometry topic is given up to :data:`ODOM_GRACE_S` more to be
        matched too (a listener that wants odometry subscribes both at once; one that does
        not is not waited for longer), then :data:`SETTLE_S`.
        """
        stop = stop or threading.Event()

        def matched(topic: str, within: float) -> bool:
            deadline = time.monotonic() + within
            while not stop.is_set():
                if matched_subscribers(self.transport, topic) > 0:
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                stop.wait(min(poll_s, left))
            return False

        if not matched(self.scan_topic, timeout_s):
            return False
        if self.odom_topic is not None:
            matched(self.odom_topic, ODOM_GRACE_S)
        stop.wait(SETTLE_S)
        return not stop.is_set()


@dataclass
class ReplayStats:
    """What :func:`replay` did.

    Attributes
    ----------
    scans, odometry : int
        Scans (each a LaserScan, or a ring of Ranges) and Odometry messages published.
    matched : bool
        Whether a subscriber to the scan topic was there before the first scan.
    wall_s : float
        Seconds from the first scan to the last.
    shortened : int
        Pauses of the log longer than ``max_pause_s`` (after ``speed``), cut to it.
    too_close : int
        Readings of 0 m sent in LaserScans (which a consumer reads as invalid beams).
    shift_ns : int
        Added to the log's times: a log whose clock starts at 0 or before (ROS 2 reads a
        stamp of 0 as none) is stamped from this computer's clock at its first scan, the
        times between its scans kept; 0 for a log of absolute times.
    """

    scans: int = 0
    odometry: int = 0
    matched: bool = False
    wall_s: float = 0.0
    shortened: int = 0
    too_close: int = 0
    shift_ns: int = 0


def check_pace(
    *,
    speed: float | None = 1.0,
    rate_hz: float = 10.0,
    wait_s: float = 30.0,
    max_pause_s: float = 5.0,
    max_scans: int | None = None,
) -> None:
    """Refuse pacing options :func:`replay` cannot follow (before anything is opened).

    Raises
    ------
    ParameterError
        Naming the option.
    """
    if speed is not None and not (isinstance(speed, int | float) and 0 < speed < math.inf):
        raise ParameterError(f"speed={speed}: a positive factor")
    for name, value in (("rate_hz", rate_hz), ("max_pause_s", max_pause_s)):
        if not (isinstance(value, int | float) and 0 < value < math.inf):
            raise ParameterError(f"{name}={value}: a positive number")
    if not (isinstance(wait_s, int | float) and 0 <= wait_s < math.inf):
        raise ParameterError(f"wait_s={wait_s}: a number of seconds, 0 or more")
    if max_scans is not None and (isinstance(max_scans, bool) or max_scans < 1):
        raise ParameterError(f"max_scans={max_scans}: a positive number of scans")


def replay(
    stream: ScanStream,
    transport: Publishing,
    *,
    scan_type: ScanType = "laser",
    scan_topic: str = "/scan",
    odom_topic: str | None = "/odom",
    speed: float | None = 1.0,
    rate_hz: float = 10.0,
    wait_s: float = 30.0,
    max_pause_s: float = 5.0,
    max_scans: int | None = None,
    distro: str = defaults.DISTRO,
    stop: threading.Event | None = None,
    on_scan: Callable[[int, Scan], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], object] | None = None,
) -> ReplayStats:
    """Publish a log's scans at its pace, as the robot that recorded it did.

    Parameters
    ----------
    stream : ScanStream
        From :func:`habsom.io.stream.iter_scans` (any format ``habsom score`` reads).
    transport : Publishing
        From :func:`habsom.transports.open_transport`; left open.
    scan_type, scan_topic, odom_topic, distro
        As :class:`ScanPublisher`.
    speed : float, optional
        1: the log's own rate; 2: twice as fast; ``None``: as fast as the transport takes
        them (a subscriber slower than that drops the oldest waiting messages: ``habsom
        live`` counts them as dropped; keep ``--fast`` to logs of a few hundred scans).
    rate_hz : float
        Scans a second of a log without times (stamped with this computer's clock then).
    wait_s : float
        Seconds to wait for a subscriber to the scan topic before the first scan (0: do not
        wait); when none comes, the log is published anyway.
    max_pause_s : float
        The longest wait between two scans: a longer pause in the log (a wrapped clock, a
        recording paused) is cut to it and counted. A scan whose time goes back is sent at
        once.
    max_scans : int, optional
        Stop after this many scans.
    stop : threading.Event, optional
        Set it (a signal handler, another thread) to stop between two scans.
    on_scan : callable, optional
        Called as ``on_scan(n_published, scan)`` after each scan (a progress bar).
    clock, sleep : callables
        ``time.monotonic`` and a sleep that ``stop`` ends early, replaceable in tests.
    """
    check_pace(
        speed=speed, rate_hz=rate_hz, wait_s=wait_s, max_pause_s=max_pause_s, max_scans=max_scans
    )
    stop = stop or threading.Event()
    pause = sleep or stop.wait
    publisher: ScanPublisher | None = None
    stats = ReplayStats()
    due = t0 = 0.0
    previous: int | None = None
    for scan in stream:
        if stop.is_set():
            break
        if publisher is None:  # the stream knows its angles once its first scan is read
            publisher = ScanPublisher(
                transport,
                scan_type=scan_type,
                scan_topic=scan_topic,
                odom_topic=odom_topic if scan.xy is not None else None,  # a log with poses
                angles=stream.angles,
                distro=distro,
            )
            stats.matched = wait_s > 0 and publisher.wait_for_subscriber(wait_s, stop)
            if stop.is_set():
                break
            due = t0 = clock()
        else:
            gap = _gap(scan.stamp_ns, previous, speed=speed, rate_hz=rate_hz)
            if gap > max_pause_s:
                stats.shortened += 1
                gap = max_pause_s
            due += gap
            if due > clock():
                pause(due - clock())
            if stop.is_set():
                break
        if scan.stamp_ns is not None:
            if previous is None and scan.stamp_ns <= 0:  # a clock from 0: ROS reads 0 as none
                stats.shift_ns = time.time_ns() - scan.stamp_ns
            previous = scan.stamp_ns
        publisher.publish(scan, None if scan.stamp_ns is None else scan.stamp_ns + stats.shift_ns)
        stats.scans, stats.odometry = publisher.scans, publisher.odometry
        if on_scan is not None:
            on_scan(stats.scans, scan)
        if max_scans is not None and stats.scans >= max_scans:
            break
    if publisher is not None:
        stats.too_close = publisher.too_close
    if stats.scans:
        stats.wall_s = clock() - t0
    return stats


def _gap(
    stamp_ns: int | None, previous: int | None, *, speed: float | None, rate_hz: float
) -> float:
    """Seconds from the scan before to this one: the log's times over ``speed`` (a step back:
    0; no times: ``1 / rate_hz``), 0 as fast as possible (``speed=None``)."""
    if speed is None:
        return 0.0
    if stamp_ns is not None and previous is not None:
        return max(0.0, (stamp_ns - previous) / 1e9) / speed
    return 1.0 / rate_hz / speed


def open_robot_transport(
    kind: str,
    *,
    domain_id: int = 0,
    interface: str = "lo",
    peers: tuple[str, ...] = (),
    connect: tuple[str, ...] = (),
    listen: tuple[str, ...] = (),
    zenoh_mode: str = "peer",
    distro: str = defaults.DISTRO,
) -> Transport:
    """The transport a stand-in robot publishes on, from ``habsom live``'s own options.

    DDS: bound to ``interface`` (``lo``: this machine only), with ``peers``. Zenoh: with
    neither ``connect`` nor ``listen``, a peer listening on ``tcp/127.0.0.1:7447``, where
    ``habsom live --source zenoh`` (and any ``rmw_zenoh`` node) looks for the ROS 2 router,
    so the pair finds each other with no router running; with ``connect``, a session that
    joins a router or peer there (listening on ``listen``, or a free loopback port).
    """
    from habsom.transports import open_transport

    options: dict[str, Any] = {"distro": distro}
    if kind == "dds":
        options["interface"] = interface
        if peers:
            options["peers"] = tuple(peers)
    elif kind == "zenoh":
        options["mode"] = zenoh_mode
        if not connect and not listen:
            listen = ("tcp/127.0.0.1:7447",)
        options["connect"] = tuple(connect)
        if listen:
            options["listen"] = tuple(listen)
    try:
        return open_transport(kind, domain_id=domain_id, **options)
    except TransportError as err:
        if kind == "zenoh" and listen and not connect:
            raise TransportError(
                f"{err}; is something (a ROS 2 router, another replay) already listening on "
                f"{', '.join(listen)}? Then join it: --connect {listen[0]}"
            ) from err
        raise


def replay_log(
    stream: ScanStream,
    kind: str,
    *,
    transport_options: dict[str, Any] | None = None,
    linger_s: float = SETTLE_S,
    **options: Any,
) -> ReplayStats:
    """Open the transport ``kind``, :func:`replay` ``stream`` on it, and close both.

    ``transport_options`` go to :func:`open_robot_transport` (its ``distro`` also builds the
    messages), ``options`` to :func:`replay`. The transport stays open ``linger_s`` after
    the last scan, so that what is still on its way arrives.
    """
    topts = dict(transport_options or {})
    distro = topts.setdefault("distro", defaults.DISTRO)
    try:
        transport = open_robot_transport(kind, **topts)
        try:
            stats = replay(stream, transport, distro=distro, **options)
            stop = options.get("stop")
            if stats.scans and not (stop is not None and stop.is_set()):
                time.sleep(linger_s)
        finally:
            transport.close()
    finally:
        stream.close()
    return stats
