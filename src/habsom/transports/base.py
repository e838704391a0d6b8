"""The transport protocol: how habsom talks to a running ROS 2 system without ROS 2.

A transport subscribes to and publishes ROS 2 topics over one of ROS 2's own wire
protocols (DDS, as ``rmw_cyclonedds_cpp`` speaks it, or Zenoh, as ``rmw_zenoh_cpp`` speaks
it). Messages go in and come out as the objects the ``rosbags`` ROS 2 type store builds,
so any message type ``rosbags`` knows can be carried.

Received messages wait in one bounded queue per transport, bounded in count and in bytes
(``habsom.transports._ros.INBOX_BYTES``): when the reader falls behind, the oldest waiting
messages are dropped and counted (:attr:`Transport.dropped`), never queued without bound. Payloads that do not decode as their declared type are counted
(:attr:`Transport.malformed` on the concrete transports), logged and skipped.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from habsom.errors import HabsomError

__all__ = ["Message", "Transport", "TransportError", "open_transport"]


#: Transport kinds: the module and class that implement each.
_KINDS: dict[str, tuple[str, str]] = {
    "dds": ("habsom.transports.dds", "DdsTransport"),
    "zenoh": ("habsom.transports.zenoh", "ZenohTransport"),
}


class TransportError(HabsomError, RuntimeError):
    """A transport cannot be opened or used: bad option, unknown type, missing package."""


@dataclass(frozen=True)
class Message:
    """One message received from a transport.

    Attributes
    ----------
    topic : str
        ROS name of the topic it arrived on, e.g. ``"/scan"``.
    msgtype : str
        ROS type name, e.g. ``"sensor_msgs/msg/LaserScan"``.
    recv_ns : int
        Local receive time, ``time.monotonic_ns()`` when the transport took it in.
    data : Any
        The message object as ``rosbags`` deserialises it (ROS 2 type store).
    """

    topic: str
    msgtype: str
    recv_ns: int
    data: Any


@runtime_checkable
class Transport(Protocol):
    """A publish/subscribe link to a ROS 2 system."""

    def subscribe(self, topic: str, msgtype: str) -> None:
        """Start receiving ``msgtype`` messages on ROS topic ``topic``."""
        ...

    def advertise(self, topic: str, msgtype: str) -> None:
        """Announce that ``msgtype`` messages will be published on ``topic``."""
        ...

    def publish(self, topic: str, msgtype: str, msg: Any) -> None:
        """Publish ``msg`` (a ``rosbags`` message object) on ``topic``."""
        ...

    def receive(self, timeout: float) -> list[Message]:
        """Return the waiting messages, oldest first, waiting up to ``timeout`` s for one."""
        ...

    @property
    def dropped(self) -> int:
        """Messages dropped because the bounded receive queue was full."""
        ...

    def close(self) -> None:
        """Release every reader, writer and session; idempotent."""
        ...


def open_transport(kind: str, *, domain_id: int = 0, **options: Any) -> Transport:
    """Open a transport of the given kind.

    Parameters
    ----------
    kind : {"dds", "zenoh"}
        ``"dds"``: Cyclone DDS, as ROS 2's ``rmw_cyclonedds_cpp`` speaks it.
        ``"zenoh"``: Zenoh, as ROS 2's ``rmw_zenoh_cpp`` speaks it.
    domain_id : int, default 0
        The ROS 2 domain id (``ROS_DOMAIN_ID`` on the robot), 0 to 232.
    **options
        Passed on to :class:`habsom.transports.dds.DdsTransport` or
        :class:`habsom.transports.zenoh.ZenohTransport`.

    Returns
    -------
    Transport

    Raises
    ------
    TransportError
        Unknown kind, bad option, or the transport's package is not installed
        (``pip install 'habsom[live]'``).
    """
    if isinstance(domain_id, bool) or not isinstance(domain_id, int) or not 0 <= domain_id <= 232:
        raise TransportError(f"domain_id must be an integer from 0 to 232, got {domain_id!r}")
    try:
        module_name, class_name = _KINDS[kind]
    except KeyError:
        raise TransportError(f"unknown transport {kind!r}: choose 'dds' or 'zenoh'") from None
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise TransportError(
            f"the {kind} transport cannot be loaded ({err}); install it with pip install 'habsom[live]'"
        ) from err
    transport: Transport = getattr(module, class_name)(domain_id=domain_id, **options)
    return transport
