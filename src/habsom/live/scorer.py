"""Feed a message, get novelty: the live scorer for any node (``habsom live`` or your own).

:class:`LiveScorer` takes ROS messages one at a time (from a transport, from ``rclpy``, from
a bag) and returns a :class:`LiveResult` whenever a scan is presented to the model. It keeps
what a long-running node needs: counts of messages scored and of messages rejected (by
reason, each reason logged once and then every thousandth time), ring assembly for
``sensor_msgs/Range`` rings, the latest odometry, and a stream restart when the clock jumps
back (a publisher that went away and came back, a bag played again).

Examples
--------
>>> from rosbags.typesys import Stores, get_typestore
>>> ts = get_typestore(Stores.ROS2_JAZZY)
>>> T = ts.types
>>> hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=0),
...                                frame_id="laser")
>>> scan = T["sensor_msgs/msg/LaserScan"](header=hdr, angle_min=-1.5, angle_max=1.5,
...     angle_increment=0.1, time_increment=0.0, scan_time=0.1, range_min=0.1, range_max=5.0,
...     ranges=np.full(31, 1.0, dtype=np.float32), intensities=np.zeros(0, dtype=np.float32))
>>> from habsom import NoveltyFilter
>>> from habsom.pipeline import ScoreConfig
>>> live = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
>>> [round(live.feed(scan).novelty, 3) for _ in range(3)]
[1.0, 0.7, 0.494]
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from dataclasses import replace as _replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom import defaults
from habsom.errors import HabsomError, InputError
from habsom.io.log import Kind
from habsom.io.rings import RingAssembler
from habsom.io.stream import OdometryJoin, Scan
from habsom.live.messages import (
    LASER,
    ODOMETRY,
    RANGE,
    MessageError,
    laser_scan,
    msgtype_of,
    odometry_xy,
    range_reading,
    stamp_ns,
)
from habsom.pipeline import ScoreConfig, Scored, StreamScorer

if TYPE_CHECKING:
    from habsom.core.place import PlaceMemory
    from habsom.core.protocol import NoveltyModel

__all__ = ["LiveCounts", "LiveResult", "LiveScorer", "ModelMismatchError"]

logger = logging.getLogger("habsom.live")

#: A scan whose time is this far behind the last one restarts the stream (ns).
RESTART_NS = 2 * 10**9


class ModelMismatchError(HabsomError, ValueError):
    """The model cannot take the stream's scans at all (a saved model of another size)."""


#: The model's answer to one presented scan: the record the pipeline gives (its ``stamp_ns``
#: is the scan's time, 0 where a source has no clock; ``novel`` by the scorer's threshold).
LiveResult = Scored


@dataclass
class LiveCounts:
    """What a live scorer has seen.

    Attributes
    ----------
    received : int
        Messages fed.
    scored : int
        Presentations the model scored.
    rejected : dict of str to int
        Messages skipped, by reason (wrong type, size, contents).
    restarts : int
        Times the stream restarted because its clock went back.
    """

    received: int = 0
    scored: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    restarts: int = 0

    @property
    def n_rejected(self) -> int:
        """Messages skipped, all reasons together."""
        return sum(self.rejected.values())


class LiveScorer:
    """Score ROS messages as they arrive.

    Parameters
    ----------
    model : NoveltyModel or callable
        Scored and (with ``config.learn``) trained in place; or a function of the number of
        inputs that makes one, called at the first scan (a ring's size is known only then).
    config : ScoreConfig
        Its input (``sectors``, ``max_range``, ``ring``), presentation (``every_m``,
        ``every_k``) and learning options apply.
    threshold : float, default=0.5
        Novelty at or above which a scan is flagged novel.
    scan_topics : sequence of str, optional
        Topics that carry scans; others (but odometry) are rejected. Default: any.

    Notes
    -----
    Positions come from the latest odometry at the scan's time (interpolated where a newer
    message has arrived, else held), so that a scan is never held back waiting for one.
    """

    def __init__(
        self,
        model: NoveltyModel | Callable[[int], NoveltyModel],
        config: ScoreConfig,
        *,
        threshold: float = defaults.THRESHOLD,
        scan_topics: tuple[str, ...] = (),
    ) -> None:
        self._factory = None if hasattr(model, "step") else model
        self.model: NoveltyModel | None = None if self._factory else model  # type: ignore[assignment]
        self.threshold = float(threshold)
        self.config = config.with_options(threshold=self.threshold)
        self.scan_topics = tuple(scan_topics)
        self.counts = LiveCounts()
        #: What assembled scans hold (``feed_scan``): ranges (m) or inputs.
        self.scan_kind: Kind = "ranges"
        #: The place memory beside the model (``config.place`` on), kept across restarts.
        self.place_memory: PlaceMemory | None = None
        self._restart()

    def _restart(self) -> None:
        self._stream: StreamScorer | None = None
        self._angles: NDArray[np.float64] | None = None
        self._join = OdometryJoin(wait=False)
        self._rings = RingAssembler()
        self._last_stamp: int | None = None
        self._kind: str | None = None

    def feed(
        self,
        msg: Any,
        *,
        msgtype: str | None = None,
        topic: str = "",
        recv_ns: int | None = None,
    ) -> LiveResult | None:
        """Feed one message; the result when it completes a presented scan, else ``None``.

        Parameters
        ----------
        msg : message object or :class:`habsom.transports.Message`
            A LaserScan, Range or Odometry (``rosbags`` or ``rclpy``), or a transport's
            message wrapping one.
        msgtype : str, optional
            Its ROS type name, where the object does not tell (default: from its class).
        topic : str, optional
            The topic it came on (tells Range rings apart, with the frame id).
        recv_ns : int, optional
            When it was received.

        A message that cannot be scored is counted in ``counts.rejected``, logged, and
        skipped; the model is unchanged.
        """
        if hasattr(msg, "recv_ns") and hasattr(msg, "data") and hasattr(msg, "msgtype"):
            msgtype, topic, recv_ns, msg = msg.msgtype, msg.topic, msg.recv_ns, msg.data
        self.counts.received += 1
        kind = msgtype or msgtype_of(msg)
        try:
            return self._feed(msg, kind, topic, recv_ns)
        except InputError as exc:  # MessageError, or a scan the model refuses
            self._reject(f"{kind}: {exc}")
            return None

    def _reject(self, reason: str) -> None:
        n = self.counts.rejected.get(reason, 0) + 1
        self.counts.rejected[reason] = n
        if n == 1 or n % 1000 == 0:
            logger.warning("skipped a message (%d so far for this reason): %s", n, reason)

    def _feed(self, msg: Any, kind: str, topic: str, recv_ns: int | None) -> LiveResult | None:
        fallback = recv_ns or 0
        if kind == ODOMETRY:
            x, y = odometry_xy(msg)
            self._join.odometry(stamp_ns(msg, fallback), x, y)  # a live join holds no scan
            return None
        if kind not in (LASER, RANGE):
            raise MessageError("not a LaserScan, Range or Odometry message")
        if self.scan_topics and topic and topic not in self.scan_topics:
            raise MessageError(f"topic {topic} is not a scan topic")
        if self._kind is not None and kind != self._kind:
            raise MessageError(f"the scans so far were {self._kind}")
        t = stamp_ns(msg, fallback)
        if self._last_stamp is not None and t < self._last_stamp - RESTART_NS:
            logger.warning(
                "scan time went back %.1f s: the stream restarts (ring, odometry, presenter)",
                (self._last_stamp - t) / 1e9,
            )
            self.counts.restarts += 1
            self._restart()
        if kind == LASER:
            values, angles = laser_scan(msg, self.config.sectors)
            if self._angles is None:
                self._angles = angles
            scan = Scan(values, t)
        else:
            channel: Hashable = (topic, str(getattr(msg.header, "frame_id", "")))
            closed = self._rings.feed(t, channel, range_reading(msg))
            if not closed:
                self._kind = kind
                self._last_stamp = max(t, self._last_stamp or t)
                return None
            ring, when = closed[-1]
            scan = Scan(ring, when)
        (placed,) = self._join.scan(scan) or [scan]
        result = self.feed_scan(placed, recv_ns=recv_ns)
        self._kind = kind
        self._last_stamp = max(t, self._last_stamp or t)
        return result

    def set_angles(self, angles: NDArray[np.float64] | None) -> None:
        """The sensors' bearings, for ``config.ring`` (else learnt from a LaserScan)."""
        self._angles = angles
        if self._stream is not None:
            self._stream.angles = angles

    def feed_scan(self, scan: Scan, *, recv_ns: int | None = None) -> LiveResult | None:
        """Score one scan already assembled (a log replayed, a ring of your own).

        Raises
        ------
        InputError
            A scan the model cannot take (its size, its values); the model is unchanged.
        """
        if self._stream is None:
            if self.model is None:
                assert self._factory is not None
                dim = self.config.ring or scan.values.size
                try:
                    self.model = self._factory(dim)
                except InputError as exc:  # the run cannot go on: not one message's fault
                    raise ModelMismatchError(f"the first scan has {dim} inputs: {exc}") from None
            self._stream = StreamScorer(
                self.model, self.config, kind=self.scan_kind, angles=self._angles
            )
            if self._stream.place is not None:  # a restart: a new pass, the same memory
                self._stream.place.memory = self.place_memory or self._stream.place.memory
                self.place_memory = self._stream.place.memory
        got = self._stream.feed(scan, recv_ns=recv_ns)
        if got is None:
            return None
        self.counts.scored += 1
        if got.stamp_ns is None:  # a source without a clock
            got = _replace(got, stamp_ns=scan.stamp_ns or 0)
        return got
