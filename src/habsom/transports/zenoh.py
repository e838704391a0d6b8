"""ROS 2 over Zenoh, as ``rmw_zenoh_cpp`` speaks it, with ``eclipse-zenoh`` and no ROS 2.

``rmw_zenoh`` puts each message of topic ``/habsom/novelty`` (type ``std_msgs/msg/Float32``)
on the key expression::

    <domain_id>/habsom/novelty/std_msgs::msg::dds_::Float32_/RIHS01_<sha256 of the type>

with the message's CDR bytes as payload and a 33-byte attachment: sequence number
(int64, little-endian), source timestamp (ns since the UNIX epoch, int64 LE), the
length of the publisher's GID (one byte, 16) and the GID. A ROS 2 subscription drops
samples without that attachment. Nodes, publishers and subscriptions announce
themselves with liveliness tokens under ``@ros2_lv/<domain_id>/...``; those tokens are
what ``ros2 topic list`` and ``ros2 node list`` show, and the GID of an entity is the
XXH3-128 hash of its token, as ``rmw_zenoh`` computes it.

Subscriptions take any type hash on their key expression and compare it with the one
expected, so a robot on another ROS 2 distribution is reported (counted, logged) rather
than silently unheard.

By default the session is a Zenoh peer that listens on ``tcp/127.0.0.1`` (a free port),
connects to ``tcp/127.0.0.1:7447`` (where ``rmw_zenohd``, the ROS 2 router, listens) and
has multicast scouting off: nothing leaves the machine unless endpoints say so.
"""

from __future__ import annotations

import atexit
import itertools
import json
import struct
import threading
import time
import weakref
from collections.abc import Mapping, Sequence
from typing import Any

import zenoh
import zenoh.handlers

from habsom import defaults
from habsom.transports._ros import (
    NO_TYPE_HASH,
    RosTransport,
    check_known,
    dds_type_name,
    logger,
    resolve_topic,
)
from habsom.transports.base import TransportError

__all__ = [
    "ATTACHMENT",
    "ZenohTransport",
    "entity_gid",
    "key_expression",
    "liveliness_token",
    "qos_keyexpr",
]

#: rmw_zenoh's attachment: sequence number, source timestamp, GID length, GID.
ATTACHMENT = struct.Struct("<qqB16s")

_RMW_ZENOH_DEFAULT_DEPTH = 42  # rmw_zenoh writes every QoS field equal to its default as empty
_MODES = ("peer", "client")
_CHANNEL = 1024  # samples between Zenoh and the draining thread (it blocks, never drops)


def key_expression(domain_id: int, topic: str, msgtype: str, type_hash: str) -> str:
    """The key expression ``rmw_zenoh`` uses for ``topic``.

    Examples
    --------
    >>> key_expression(0, "/scan", "sensor_msgs/msg/LaserScan", "RIHS01_64c1")
    '0/scan/sensor_msgs::msg::dds_::LaserScan_/RIHS01_64c1'
    """
    return f"{domain_id}/{resolve_topic(topic)[1:]}/{dds_type_name(msgtype)}/{type_hash}"


def qos_keyexpr(reliable: bool, depth: int) -> str:
    """Render a volatile keep-last QoS the way ``rmw_zenoh`` writes it into tokens.

    Fields equal to ``rmw_zenoh``'s defaults (reliable, volatile, keep last 42, infinite
    deadline/lifespan/lease, automatic liveliness) are left empty.

    Examples
    --------
    >>> qos_keyexpr(True, 10)
    '::,10:,:,:,,'
    >>> qos_keyexpr(False, 5)
    '2::,5:,:,:,,'
    """
    reliability = "" if reliable else "2"  # RMW_QOS_POLICY_RELIABILITY_BEST_EFFORT
    depth_text = "" if depth == _RMW_ZENOH_DEFAULT_DEPTH else str(depth)
    return f"{reliability}::,{depth_text}:,:,:,,"


def _mangle(name: str) -> str:
    return name.replace("/", "%")


def liveliness_token(
    domain_id: int,
    zid: str,
    node_id: int,
    entity_id: int,
    kind: str,
    node_name: str,
    namespace: str = "/",
    topic: tuple[str, str, str, str] | None = None,
) -> str:
    """The liveliness key expression of a ROS 2 entity, as ``rmw_zenoh`` declares it.

    Parameters
    ----------
    kind : {"NN", "MP", "MS"}
        Node, message publisher or message subscription.
    topic : (name, msgtype, type_hash, qos), optional
        For publishers and subscriptions.

    Examples
    --------
    >>> liveliness_token(0, "aac3", 0, 0, "NN", "listener")
    '@ros2_lv/0/aac3/0/0/NN/%/%/listener'
    """
    parts = [
        "@ros2_lv",
        str(domain_id),
        zid,
        str(node_id),
        str(entity_id),
        kind,
        "%",  # no SROS enclave
        _mangle(namespace),
        node_name,
    ]
    if topic is not None:
        name, msgtype, type_hash, qos = topic
        parts += [_mangle(resolve_topic(name)), dds_type_name(msgtype), type_hash, qos]
    return "/".join(parts)


def entity_gid(token: str) -> bytes:
    """The 16-byte GID ``rmw_zenoh`` derives from an entity's liveliness token.

    XXH3-128 of the token, its low 64 bits then its high 64 bits, little-endian.
    """
    import xxhash

    value = xxhash.xxh3_128_intdigest(token.encode())
    return struct.pack("<QQ", value & 0xFFFF_FFFF_FFFF_FFFF, value >> 64)


def _endpoints(name: str, value: Sequence[str] | str) -> list[str]:
    items = [value] if isinstance(value, str) else list(value)
    for item in items:
        if not isinstance(item, str) or "/" not in item:
            raise TransportError(
                f"{name} endpoints must look like 'tcp/127.0.0.1:7447', got {item!r}"
            )
    return items


#: Transports not closed yet: closed at exit, while Zenoh's runtime can still wind down
#: (an open session otherwise keeps the interpreter from exiting).
_open_transports: weakref.WeakSet[ZenohTransport] = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    for transport in list(_open_transports):
        transport.close()


class ZenohTransport(RosTransport):
    """Publish and subscribe ROS 2 topics over Zenoh, as ``rmw_zenoh_cpp`` does.

    Parameters
    ----------
    domain_id : int, default 0
        ROS 2 domain id (``ROS_DOMAIN_ID`` on the robot).
    mode : {"peer", "client"}, default "peer"
        Zenoh session mode. ``rmw_zenoh`` nodes are peers that find each other through
        the router; a client sends everything through the router it connects to.
    connect : sequence of str, default ("tcp/127.0.0.1:7447",)
        Endpoints to connect to (the ROS 2 router ``rmw_zenohd`` listens on port 7447).
    listen : sequence of str, optional
        Endpoints to listen on; a peer defaults to ``tcp/127.0.0.1:0`` (a free loopback
        port), a client listens on nothing.
    multicast_scouting : bool, default False
        Zenoh's UDP multicast discovery (off, as in ``rmw_zenoh``'s default).
    config : mapping of str to JSON-able, optional
        Further Zenoh configuration, key path to value (``{"transport/...": ...}``),
        applied last.
    distro : str, default "jazzy"
        ROS 2 distribution whose message definitions and type hashes to use.
    node_name, namespace : str
        How this session appears in the ROS 2 graph (``ros2 node list``).
    queue_size : int, default 256
        Received messages held for :meth:`receive`; beyond it the oldest are dropped.
    subscribe_qos, publish_qos : {"sensor_data", "default"}
        ROS 2 QoS profile announced for subscriptions and publications; a best-effort
        publication is sent best effort.
    """

    wire = "Zenoh"

    def __init__(
        self,
        *,
        domain_id: int = 0,
        mode: str = "peer",
        connect: Sequence[str] | str = ("tcp/127.0.0.1:7447",),
        listen: Sequence[str] | str | None = None,
        multicast_scouting: bool = False,
        config: Mapping[str, Any] | None = None,
        distro: str = defaults.DISTRO,
        node_name: str = "habsom",
        namespace: str = "/",
        queue_size: int = 256,
        subscribe_qos: str = "sensor_data",
        publish_qos: str = "default",
    ) -> None:
        if mode not in _MODES:
            raise TransportError(f"mode must be 'peer' or 'client', got {mode!r}")
        self._start(distro, queue_size, subscribe_qos, publish_qos)
        if namespace != "/":
            namespace = resolve_topic(namespace)
        resolve_topic(node_name)
        if "/" in node_name:
            raise TransportError(f"node_name must be a single name, got {node_name!r}")
        listen_at = (["tcp/127.0.0.1:0"] if mode == "peer" else []) if listen is None else listen
        settings: dict[str, Any] = {
            "mode": mode,
            "connect/endpoints": _endpoints("connect", connect),
            "listen/endpoints": _endpoints("listen", listen_at),
            "scouting/multicast/enabled": bool(multicast_scouting),
        }
        settings.update(config or {})
        zconfig = zenoh.Config()
        for key, value in settings.items():
            try:
                zconfig.insert_json5(key, json.dumps(value))
            except Exception as err:
                raise TransportError(f"invalid Zenoh setting {key}={value!r}: {err}") from err

        self._domain_id = domain_id
        self._node_name = node_name
        self._namespace = namespace
        try:
            self._session: Any = zenoh.open(zconfig)
        except Exception as err:
            raise TransportError(f"cannot open a Zenoh session ({mode}): {err}") from err
        self._zid = str(self._session.zid())
        # The draining threads, joined on close: a daemon thread still inside Zenoh when the
        # interpreter finalises is torn down mid-call, which aborts the process.
        self._drains: list[threading.Thread] = []
        self._ids = itertools.count(1)
        self._lost = 0
        self._topics: dict[str, str] = {}  # ROS name -> msgtype
        self._subscribers: dict[str, tuple[Any, Any]] = {}  # name -> (subscriber, token)
        self._publishers: dict[str, list[Any]] = {}  # name -> [publisher, token, gid, seq]
        node_token = liveliness_token(domain_id, self._zid, 0, 0, "NN", node_name, namespace)
        self._node_token: Any = self._session.liveliness().declare_token(node_token)
        _open_transports.add(self)

    # -- protocol -------------------------------------------------------------------------

    def subscribe(self, topic: str, msgtype: str) -> None:
        """Receive ``msgtype`` messages published on ROS topic ``topic``."""
        name = resolve_topic(topic)
        with self._lock:
            self._check_open()
            self._check_type(name, msgtype)
            if name in self._subscribers:
                return
            expected = self.type_hash(msgtype)
            any_hash = key_expression(self._domain_id, name, msgtype, "*")
            inbox = self._inbox
            last_seen: dict[bytes, int] = {}  # publisher GID -> its last sequence number

            def on_sample(sample: zenoh.Sample) -> None:
                got = str(sample.key_expr).rsplit("/", 1)[-1]
                if got != expected:
                    inbox.reject(
                        name,
                        f"type hash {got} is not {expected} ({msgtype} in ROS 2 "
                        f"{self.distro}): is the robot on another ROS 2 distro?",
                    )
                    return
                self._count_gaps(last_seen, sample.attachment)
                inbox.put(name, msgtype, sample.payload.to_bytes())

            # A channel drained by a daemon thread of ours: Zenoh's own callback thread
            # would keep the interpreter from exiting while the session is open.
            subscriber = self._session.declare_subscriber(
                any_hash, zenoh.handlers.FifoChannel(_CHANNEL)
            )

            def drain() -> None:
                try:
                    for sample in subscriber:
                        on_sample(sample)
                except Exception as err:  # the channel closes with an error on undeclare
                    logger.debug("Zenoh subscription to %s ended: %s", name, err)

            thread = threading.Thread(target=drain, name=f"habsom-zenoh{name}", daemon=True)
            thread.start()
            self._drains.append(thread)
            reliable, depth = self._sub_qos
            token = self._declare_entity("MS", name, msgtype, qos_keyexpr(reliable, depth))[0]
            self._subscribers[name] = (subscriber, token)

    def publish_raw(self, topic: str, msgtype: str, payload: bytes) -> None:
        """Publish CDR bytes as they are, with ``rmw_zenoh``'s attachment."""
        name = resolve_topic(topic)
        with self._lock:
            self._check_open()
            entry = self._publisher(name, msgtype)
            entry[3] += 1
            attachment = ATTACHMENT.pack(entry[3], time.time_ns(), 16, entry[2])
            entry[0].put(bytes(payload), attachment=attachment)

    @property
    def malformed(self) -> int:
        """Messages refused: undecodable payload or another type hash (logged, skipped)."""
        return self._inbox.malformed

    @property
    def lost(self) -> int:
        """Messages lost on the way: gaps in a publisher's sequence numbers.

        Read from ``rmw_zenoh``'s attachment; a publisher that starts again from 1 (it
        restarted) is not counted as a loss.
        """
        return self._lost

    def _count_gaps(self, last_seen: dict[bytes, int], attachment: Any) -> None:
        raw = attachment.to_bytes() if attachment is not None else b""
        if len(raw) != ATTACHMENT.size:
            return  # not from rmw_zenoh (or habsom): nothing to count against
        number, _stamp, _length, gid = ATTACHMENT.unpack(raw)
        previous = last_seen.get(gid)
        if previous is not None and number > previous + 1:
            with self._lock:
                self._lost += number - previous - 1
        last_seen[gid] = number

    @property
    def zid(self) -> str:
        """This session's Zenoh id, as it appears in the liveliness tokens."""
        return self._zid

    def type_hash(self, msgtype: str) -> str:
        """The type hash ``rmw_zenoh`` puts in key expressions for ``msgtype``."""
        check_known(self._store, msgtype, self.distro)
        if self.distro in NO_TYPE_HASH:
            return "TypeHashNotSupported"
        type_hash: str = self._store.hash_rihs01(msgtype)
        return type_hash

    def close(self) -> None:
        """Undeclare every publisher, subscriber and token and close the session; idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            subscribers = list(self._subscribers.values())
            publishers = list(self._publishers.values())
            self._subscribers.clear()
            self._publishers.clear()
        for subscriber, token in subscribers:
            token.undeclare()
            subscriber.undeclare()
        for publisher, token, _gid, _seq in publishers:
            token.undeclare()
            publisher.undeclare()
        self._node_token.undeclare()
        self._session.close()
        for thread in self._drains:  # undeclaring ended their channels
            if thread is not threading.current_thread():
                thread.join(timeout=5.0)
        self._drains.clear()

    # -- helpers --------------------------------------------------------------------------

    def _check_type(self, name: str, msgtype: str) -> None:
        check_known(self._store, msgtype, self.distro)
        known = self._topics.setdefault(name, msgtype)
        if known != msgtype:
            raise TransportError(f"topic {name} is already used with type {known}, not {msgtype}")

    def _declare_entity(self, kind: str, name: str, msgtype: str, qos: str) -> tuple[Any, bytes]:
        token_key = liveliness_token(
            self._domain_id,
            self._zid,
            0,
            next(self._ids),
            kind,
            self._node_name,
            self._namespace,
            (name, msgtype, self.type_hash(msgtype), qos),
        )
        return self._session.liveliness().declare_token(token_key), entity_gid(token_key)

    def _publisher(self, name: str, msgtype: str) -> list[Any]:
        self._check_type(name, msgtype)
        if name in self._publishers:
            return self._publishers[name]
        reliable, depth = self._pub_qos
        key = key_expression(self._domain_id, name, msgtype, self.type_hash(msgtype))
        publisher = self._session.declare_publisher(
            key,
            congestion_control=zenoh.CongestionControl.DROP,
            reliability=zenoh.Reliability.RELIABLE if reliable else zenoh.Reliability.BEST_EFFORT,
        )
        token, gid = self._declare_entity("MP", name, msgtype, qos_keyexpr(reliable, depth))
        entry = [publisher, token, gid, 0]
        self._publishers[name] = entry
        logger.debug("Zenoh publisher on %s", key)
        return entry
