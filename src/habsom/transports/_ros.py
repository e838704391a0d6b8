"""What both transports share: ROS names, QoS profiles, the type store, the bounded receive
queue, and the part of the transport protocol that is the same over DDS and Zenoh.

ROS 2 carries every message as CDR bytes; ``rosbags`` serialises and deserialises them,
so any message type in its ROS 2 type store travels unchanged. Payloads are decoded on
the reader's side of the queue, so a message dropped because the reader is slow is never
decoded at all.
"""

from __future__ import annotations

import functools
import logging
import re
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from habsom.transports.base import Message, TransportError

__all__ = [
    "DISTROS",
    "QOS_PROFILES",
    "Inbox",
    "RosTransport",
    "dds_type_name",
    "resolve_topic",
    "typestore",
]

logger = logging.getLogger("habsom.transports")

#: ROS 2 distributions whose message definitions ``rosbags`` ships, by the name users know.
DISTROS: dict[str, str] = {
    "humble": "ROS2_HUMBLE",
    "iron": "ROS2_IRON",
    "jazzy": "ROS2_JAZZY",
    "kilted": "ROS2_KILTED",
}

#: ROS 2's QoS profiles by name: (reliable, history depth).
QOS_PROFILES: dict[str, tuple[bool, int]] = {
    "sensor_data": (False, 5),  # rmw_qos_profile_sensor_data
    "default": (True, 10),  # rmw_qos_profile_default
}

#: Distributions older than REP 2011's type hashes (rmw_zenoh writes a placeholder instead).
NO_TYPE_HASH = frozenset({"humble"})

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_TYPE = re.compile(r"([A-Za-z][A-Za-z0-9_]*)/msg/([A-Z][A-Za-z0-9]*)")


@functools.cache
def typestore(distro: str) -> Any:
    """Return the ``rosbags`` type store of ROS 2 distribution ``distro`` (one per process).

    Raises
    ------
    TransportError
        Unknown distribution, or ``rosbags`` is missing.
    """
    if distro not in DISTROS:
        raise TransportError(f"unknown ROS 2 distro {distro!r}: choose one of {', '.join(DISTROS)}")
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError as err:  # pragma: no cover - rosbags is a dependency of the extra
        raise TransportError(f"rosbags is needed ({err}): pip install 'habsom[live]'") from err
    return get_typestore(getattr(Stores, DISTROS[distro]))


def qos_profiles(subscribe_qos: str, publish_qos: str) -> tuple[tuple[bool, int], ...]:
    """The ``(reliable, depth)`` of the subscription and publication profiles named.

    Raises
    ------
    TransportError
        A name that is not one of :data:`QOS_PROFILES`.
    """
    for name, profile in (("subscribe_qos", subscribe_qos), ("publish_qos", publish_qos)):
        if profile not in QOS_PROFILES:
            raise TransportError(
                f"{name} must be one of {', '.join(QOS_PROFILES)}, got {profile!r}"
            )
    return QOS_PROFILES[subscribe_qos], QOS_PROFILES[publish_qos]


def resolve_topic(topic: str) -> str:
    """Return the fully qualified ROS 2 name of ``topic`` ("scan" -> "/scan").

    A node without a namespace resolves a relative name against "/", as ROS 2 does.

    Raises
    ------
    TransportError
        ``topic`` is not a valid ROS 2 topic name.

    Examples
    --------
    >>> resolve_topic("scan")
    '/scan'
    >>> resolve_topic("/robot1/sonar_0")
    '/robot1/sonar_0'
    """
    if not isinstance(topic, str):
        raise TransportError(f"topic name must be a string, got {topic!r}")
    name = topic if topic.startswith("/") else "/" + topic
    tokens = name[1:].split("/")
    if name == "/" or not all(_TOKEN.fullmatch(t) for t in tokens) or "__" in name:
        raise TransportError(
            f"invalid ROS 2 topic name {topic!r}: use '/'-separated tokens of letters, "
            "digits and single underscores, each starting with a letter or '_'"
        )
    return name


def split_type(msgtype: str) -> tuple[str, str]:
    """Split ``"pkg/msg/Type"`` into ``("pkg", "Type")``.

    Raises
    ------
    TransportError
        Not a ROS 2 message type name.
    """
    match = _TYPE.fullmatch(msgtype) if isinstance(msgtype, str) else None
    if match is None:
        raise TransportError(
            f"invalid ROS 2 message type {msgtype!r}: expected 'package/msg/Type', "
            "e.g. 'sensor_msgs/msg/LaserScan'"
        )
    return match.group(1), match.group(2)


def dds_type_name(msgtype: str) -> str:
    """Return the DDS type name ROS 2 gives ``msgtype``.

    Examples
    --------
    >>> dds_type_name("sensor_msgs/msg/LaserScan")
    'sensor_msgs::msg::dds_::LaserScan_'
    """
    package, name = split_type(msgtype)
    return f"{package}::msg::dds_::{name}_"


def check_known(store: Any, msgtype: str, distro: str) -> None:
    """Raise :class:`TransportError` unless ``msgtype`` is in ``store``."""
    split_type(msgtype)
    if msgtype not in store.fielddefs:
        raise TransportError(
            f"message type {msgtype!r} is not in the ROS 2 {distro} type store; "
            "register its definition with rosbags first"
        )


#: Most bytes of payload waiting in one transport's inbox: beyond it the oldest are dropped
#: (and a payload larger than all of it is refused), so that a flood of huge messages holds
#: at most this much, whatever their count. A LaserScan of a million beams is 4 MB.
INBOX_BYTES = 64 * 2**20

#: Malformed payloads logged one by one; after these, every thousandth (all are counted).
_LOG_FIRST = 100


@dataclass
class _Raw:
    topic: str
    msgtype: str
    recv_ns: int
    payload: bytes


class Inbox:
    """A bounded, thread-safe queue of received payloads, decoded when taken.

    Parameters
    ----------
    store : rosbags type store
        Decodes the payloads.
    maxlen : int
        Most payloads waiting; when full, the oldest is dropped and counted.
    max_bytes : int, default INBOX_BYTES
        Most payload bytes waiting; beyond it the oldest are dropped and counted, and a
        payload larger than all of it is refused (counted as malformed).
    """

    def __init__(self, store: Any, maxlen: int, max_bytes: int = INBOX_BYTES) -> None:
        if isinstance(maxlen, bool) or not isinstance(maxlen, int) or maxlen < 1:
            raise TransportError(f"queue_size must be a positive integer, got {maxlen!r}")
        self._store = store
        self._queue: deque[_Raw] = deque()
        self._maxlen = maxlen
        self._max_bytes = max_bytes
        self._bytes = 0
        self._ready = threading.Condition()
        self.dropped = 0
        self.malformed = 0
        self.received = 0

    @property
    def queued_bytes(self) -> int:
        """Payload bytes waiting now."""
        return self._bytes

    def put(self, topic: str, msgtype: str, payload: bytes) -> None:
        """Queue one payload (called from the transport's own threads)."""
        if len(payload) > self._max_bytes:
            self.reject(
                topic,
                f"a {msgtype} of {len(payload)} bytes, over the limit of {self._max_bytes}",
            )
            return
        raw = _Raw(topic, msgtype, time.monotonic_ns(), payload)
        with self._ready:
            self.received += 1
            while self._queue and (
                len(self._queue) >= self._maxlen or self._bytes + len(payload) > self._max_bytes
            ):
                self._bytes -= len(self._queue.popleft().payload)
                self.dropped += 1
            self._queue.append(raw)
            self._bytes += len(payload)
            self._ready.notify()

    def reject(self, topic: str, why: str) -> None:
        """Count a payload refused before decoding (wrong type hash, bad attachment...)."""
        with self._ready:
            self.received += 1
            self.malformed += 1
            n = self.malformed
        if _logged(n):
            logger.warning("skipped a message on %s%s: %s", topic, _so_far(n), why)

    def take(self, timeout: float) -> list[Message]:
        """Decode and return every waiting message, waiting up to ``timeout`` s for one.

        Payloads that do not decode as their type are counted in :attr:`malformed`,
        logged and skipped.
        """
        if not timeout >= 0:
            raise TransportError(
                f"timeout must be a non-negative number of seconds, got {timeout!r}"
            )
        with self._ready:
            if not self._queue and timeout > 0:
                self._ready.wait_for(lambda: bool(self._queue), timeout)
            raws = list(self._queue)
            self._queue.clear()
            self._bytes = 0
        messages = []
        for raw in raws:
            try:
                data = self._store.deserialize_cdr(raw.payload, raw.msgtype)
            except Exception as err:  # a hostile payload may fail in any way: never crash
                with self._ready:
                    self.malformed += 1
                    n = self.malformed
                if _logged(n):
                    logger.warning(
                        "skipped a malformed %s message on %s (%d bytes)%s: %s",
                        raw.msgtype,
                        raw.topic,
                        len(raw.payload),
                        _so_far(n),
                        err,
                    )
                continue
            messages.append(Message(raw.topic, raw.msgtype, raw.recv_ns, data))
        return messages


def _logged(n: int) -> bool:
    """Whether the ``n``-th malformed payload is logged (a flood is counted, not all logged)."""
    return n <= _LOG_FIRST or n % 1000 == 0


def _so_far(n: int) -> str:
    return "" if n < _LOG_FIRST else f" ({n} malformed so far; one in 1000 is logged now)"


class RosTransport(ABC):
    """The transport protocol's methods that are the same over DDS and Zenoh.

    A subclass sets up its network entities, calls :meth:`_start` from its ``__init__``
    and declares its publishers in :meth:`_publisher` (called holding the lock); payloads
    go out through its :meth:`publish_raw` and come in through the shared :class:`Inbox`.
    """

    #: The transport's name in messages ("DDS", "Zenoh").
    wire: ClassVar[str]

    def _start(self, distro: str, queue_size: int, subscribe_qos: str, publish_qos: str) -> None:
        """Check and keep what both transports take: distribution, queue, QoS profiles."""
        self._sub_qos, self._pub_qos = qos_profiles(subscribe_qos, publish_qos)
        self.distro = distro
        self._store: Any = typestore(distro)
        self._inbox = Inbox(self._store, queue_size, INBOX_BYTES)
        self._lock = threading.Lock()
        self._closed = False

    @abstractmethod
    def _publisher(self, name: str, msgtype: str) -> Any:
        """Declare (once) what publishes ``msgtype`` on the ROS name ``name``."""

    @abstractmethod
    def publish_raw(self, topic: str, msgtype: str, payload: bytes) -> None:
        """Publish CDR bytes as they are."""

    @abstractmethod
    def close(self) -> None:
        """Release every network entity; idempotent."""

    def advertise(self, topic: str, msgtype: str) -> None:
        """Declare the publisher of ``topic`` now, so that subscribers can match it early."""
        name = resolve_topic(topic)
        with self._lock:
            self._check_open()
            self._publisher(name, msgtype)

    def publish(self, topic: str, msgtype: str, msg: Any) -> None:
        """Publish ``msg``, a ``rosbags`` message object of type ``msgtype``."""
        name = resolve_topic(topic)
        try:
            payload = bytes(self._store.serialize_cdr(msg, msgtype))
        except Exception as err:
            raise TransportError(f"cannot serialise a {msgtype} for {name}: {err}") from err
        self.publish_raw(name, msgtype, payload)

    def receive(self, timeout: float) -> list[Message]:
        """Return the waiting messages, oldest first, waiting up to ``timeout`` s for one."""
        return self._inbox.take(timeout)

    @property
    def dropped(self) -> int:
        """Messages dropped because :meth:`receive` was not called often enough."""
        return self._inbox.dropped

    @property
    def malformed(self) -> int:
        """Messages that did not decode as their type (logged and skipped)."""
        return self._inbox.malformed

    @property
    def received(self) -> int:
        """Messages taken in from the network, dropped and malformed ones included."""
        return self._inbox.received

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise TransportError(f"this {self.wire} transport is closed")
