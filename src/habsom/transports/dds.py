"""ROS 2 over DDS, as ``rmw_cyclonedds_cpp`` speaks it, with Cyclone DDS and no ROS 2.

ROS 2 maps a topic ``/scan`` of type ``sensor_msgs/msg/LaserScan`` onto the DDS topic
``rt/scan`` of DDS type ``sensor_msgs::msg::dds_::LaserScan_``, whose samples are the
message's XCDR1 bytes (plain CDR). This transport builds that DDS type from the
``rosbags`` definition (so its XTypes description matches ROS 2's), but passes the CDR
bytes through untouched: ``rosbags`` serialises what is published and deserialises what
is received, so any type in its ROS 2 type store works.

QoS follows ROS 2's profiles: subscriptions use the sensor-data profile (best effort,
volatile), which matches reliable and best-effort publishers alike; publications use the
default profile (reliable, volatile, keep last 10), which every ROS 2 subscription
matches. Either can be changed per transport.

By default the participant is bound to the loopback interface with multicast off and
``127.0.0.1`` as its only peer: nothing leaves the machine until ``interface`` names a
real network interface.
"""

from __future__ import annotations

import atexit
import keyword
import threading
import weakref
from collections.abc import Sequence
from typing import Any
from xml.sax.saxutils import quoteattr

from habsom import defaults
from habsom.transports._ros import (
    QOS_PROFILES,
    RosTransport,
    check_known,
    dds_type_name,
    logger,
    resolve_topic,
    split_type,
)
from habsom.transports.base import TransportError

__all__ = ["QOS_PROFILES", "DdsTransport", "dds_topic_name", "loopback_config", "network_config"]


def dds_topic_name(topic: str) -> str:
    """Return the DDS topic ROS 2 uses for ``topic``.

    Examples
    --------
    >>> dds_topic_name("/scan")
    'rt/scan'
    >>> dds_topic_name("habsom/novelty")
    'rt/habsom/novelty'
    """
    return "rt" + resolve_topic(topic)


def loopback_config() -> str:
    """Cyclone DDS configuration that keeps every packet on this machine.

    Bound to ``lo``, multicast off, ``127.0.0.1`` as the only peer.
    """
    return network_config("lo", peers=("127.0.0.1",), multicast=False)


def network_config(interface: str, *, peers: Sequence[str] = (), multicast: bool = True) -> str:
    """Cyclone DDS configuration for one network interface.

    Parameters
    ----------
    interface : str
        Interface name (``"eth0"``, ``"wlan0"``) or address, as Cyclone DDS takes it.
    peers : sequence of str
        Unicast addresses to send discovery to (needed where multicast is off or blocked).
    multicast : bool
        Whether discovery and data may use multicast (ROS 2's default on a real network).
    """
    if not isinstance(interface, str) or not interface or any(c in interface for c in "<>&\"'"):
        raise TransportError(f"invalid network interface {interface!r}")
    peer_xml = "".join(f"<Peer address={quoteattr(str(p))}/>" for p in peers)
    index = "" if multicast else "<ParticipantIndex>auto</ParticipantIndex>"
    return (
        '<CycloneDDS><Domain Id="any"><General>'
        f"<Interfaces><NetworkInterface name={quoteattr(interface)}/></Interfaces>"
        f"<AllowMulticast>{'true' if multicast else 'false'}</AllowMulticast>"
        "</General><Discovery>"
        f"{index}<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
        f"<Peers>{peer_xml}</Peers>"
        "</Discovery></Domain></CycloneDDS>"
    )


def _cyclonedds() -> Any:
    try:
        import cyclonedds.core
        import cyclonedds.domain
        import cyclonedds.idl
        import cyclonedds.idl.types
        import cyclonedds.pub
        import cyclonedds.qos
        import cyclonedds.sub
        import cyclonedds.topic
    except ImportError as err:
        raise TransportError(
            f"the dds transport needs cyclonedds ({err}): pip install 'habsom[live]'"
        ) from err
    return cyclonedds


# -- DDS types built from rosbags definitions -------------------------------------------

_BASE = {
    "bool": "bool",
    "byte": "byte",
    "octet": "byte",
    "char": "uint8",  # ROS 2 maps char to uint8
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "float32": "float32",
    "float64": "float64",
}

_types_lock = threading.Lock()
_types: dict[tuple[int, str], Any] = {}


def _field_type(store: Any, desc: tuple[Any, Any]) -> Any:
    types = _cyclonedds().idl.types
    kind, detail = int(desc[0]), desc[1]
    if kind == 1:  # BASE
        name, bound = detail
        if name == "string":
            return types.bounded_str[bound] if bound else str
        if name not in _BASE:
            raise TransportError(f"the dds transport cannot carry {name!r} fields")
        return bool if name == "bool" else getattr(types, _BASE[name])
    if kind == 2:  # NAME
        return _idl_type(store, detail)
    inner = _field_type(store, detail[0])
    if kind == 3:  # ARRAY
        return types.array[inner, detail[1]]
    return types.sequence[inner, detail[1]] if detail[1] else types.sequence[inner]


def _struct(store: Any, msgtype: str) -> Any:
    fields = {}
    for name, desc in store.fielddefs[msgtype][1]:
        # ROS 2's IDL appends "_" to field names that are keywords of the target language.
        fields[name + "_" if keyword.iskeyword(name) else name] = _field_type(store, desc)
    package, short = split_type(msgtype)
    return _cyclonedds().idl.make_idl_struct(f"{package}_{short}", dds_type_name(msgtype), fields)


def _idl_type(store: Any, msgtype: str) -> Any:
    """The Cyclone DDS struct ROS 2 declares for ``msgtype`` (cached per type store)."""
    key = (id(store), msgtype)
    with _types_lock:
        if key in _types:
            return _types[key]
    cls = _struct(store, msgtype)
    with _types_lock:
        return _types.setdefault(key, cls)


class _Payload(bytes):
    """CDR bytes as a reader hands them over (a bytes that takes the sample info)."""


class _Raw:
    """A CDR payload handed to a writer as is (the writer asks it to serialise itself)."""

    __slots__ = ("payload",)

    def __init__(self, payload: bytes) -> None:
        self.payload = payload


def _serialize(
    self: Any, buffer: Any = None, endianness: Any = None, use_version_2: Any = None
) -> bytes:
    payload: bytes = self._raw.payload
    return payload


def _deserialize(
    cls: Any, data: bytes, has_header: bool = True, use_version_2: Any = None
) -> bytes:
    return _Payload(data)


def _deserialize_key(
    cls: Any, data: bytes, has_header: bool = True, use_version_2: Any = None
) -> None:
    return None


def _raw_type(store: Any, msgtype: str) -> Any:
    """The ROS 2 struct for ``msgtype``, whose samples are raw CDR bytes both ways.

    Its XTypes description is the real one (discovery sees the ROS 2 type), but a
    writer sends the bytes ``rosbags`` made and a reader hands back the bytes it got.
    """
    key = (id(store), "raw:" + msgtype)
    with _types_lock:
        if key in _types:
            return _types[key]
    cls = _struct(store, msgtype)
    cls.serialize = _serialize
    cls.deserialize = classmethod(_deserialize)
    cls.deserialize_key = classmethod(_deserialize_key)
    with _types_lock:
        return _types.setdefault(key, cls)


# -- one Cyclone DDS domain per domain id and process -------------------------------------

#: Depth of a DDS reader's own history: it only bridges the listener's wake-ups (the
#: listener moves every sample into the counted inbox at once), so it is deep enough
#: that a burst is not lost there uncounted.
_DDS_HISTORY = 1024

_domains_lock = threading.Lock()
_domains: dict[int, tuple[Any, str, int]] = {}  # domain id -> (Domain, config, users)


def _acquire_domain(domain_id: int, config: str) -> None:
    dds = _cyclonedds()
    with _domains_lock:
        if domain_id in _domains:
            domain, known, users = _domains[domain_id]
            if known != config:
                raise TransportError(
                    f"DDS domain {domain_id} is already open in this process with another "
                    "configuration; close its transports first or use the same options"
                )
            _domains[domain_id] = (domain, known, users + 1)
            return
        try:
            domain = dds.domain.Domain(domain_id, config)
        except Exception as err:
            raise TransportError(f"cannot open DDS domain {domain_id}: {err}") from err
        _domains[domain_id] = (domain, config, 1)


def _release_domain(domain_id: int) -> None:
    with _domains_lock:
        domain, config, users = _domains[domain_id]
        if users > 1:
            _domains[domain_id] = (domain, config, users - 1)
            return
        del _domains[domain_id]
    domain.__del__()


#: Transports not closed yet: closed at exit, before Python tears down what Cyclone
#: DDS's threads still call into (which can otherwise hang the interpreter's exit).
_open_transports: weakref.WeakSet[DdsTransport] = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    for transport in list(_open_transports):
        transport.close()


class DdsTransport(RosTransport):
    """Publish and subscribe ROS 2 topics over Cyclone DDS, as ``rmw_cyclonedds_cpp`` does.

    Parameters
    ----------
    domain_id : int, default 0
        ROS 2 domain id (``ROS_DOMAIN_ID`` on the robot).
    interface : str, default "lo"
        Network interface to bind. ``"lo"`` (the default) keeps all traffic on this machine.
    peers : sequence of str, optional
        Unicast discovery peers; default ``("127.0.0.1",)`` on ``lo``, none elsewhere.
    multicast : bool, optional
        Allow multicast; default off on ``lo``, on elsewhere (as ROS 2 expects).
    config : str, optional
        A complete Cyclone DDS XML configuration (text or ``file://`` URI); overrides
        ``interface``, ``peers`` and ``multicast``.
    distro : str, default "jazzy"
        ROS 2 distribution whose message definitions to use (``humble``, ``jazzy``...).
    queue_size : int, default 256
        Received messages held for :meth:`receive`; beyond it the oldest are dropped.
    subscribe_qos, publish_qos : {"sensor_data", "default"}
        ROS 2 QoS profile of subscriptions (default ``"sensor_data"``) and publications
        (default ``"default"``).

    Examples
    --------
    >>> from habsom.transports import open_transport
    >>> with open_transport("dds", domain_id=231) as bus:  # doctest: +SKIP
    ...     bus.subscribe("/scan", "sensor_msgs/msg/LaserScan")
    ...     messages = bus.receive(timeout=1.0)
    """

    wire = "DDS"

    def __init__(
        self,
        *,
        domain_id: int = 0,
        interface: str = "lo",
        peers: Sequence[str] | None = None,
        multicast: bool | None = None,
        config: str | None = None,
        distro: str = defaults.DISTRO,
        queue_size: int = 256,
        subscribe_qos: str = "sensor_data",
        publish_qos: str = "default",
    ) -> None:
        self._start(distro, queue_size, subscribe_qos, publish_qos)
        if config is None:
            loopback = interface == "lo"
            config = network_config(
                interface,
                peers=(("127.0.0.1",) if loopback else ()) if peers is None else tuple(peers),
                multicast=(not loopback) if multicast is None else bool(multicast),
            )
        self._queue_size = queue_size
        self._dds = _cyclonedds()
        self._domain_id = domain_id
        _acquire_domain(domain_id, config)
        try:
            self._participant = self._dds.domain.DomainParticipant(domain_id)
        except Exception as err:
            _release_domain(domain_id)
            raise TransportError(f"cannot join DDS domain {domain_id}: {err}") from err
        self._topics: dict[str, tuple[str, Any]] = {}  # ROS name -> (msgtype, Topic)
        self._readers: dict[str, Any] = {}
        self._writers: dict[str, Any] = {}
        _open_transports.add(self)

    # -- protocol -------------------------------------------------------------------------

    def subscribe(self, topic: str, msgtype: str) -> None:
        """Receive ``msgtype`` messages published on ROS topic ``topic``."""
        name = resolve_topic(topic)
        with self._lock:
            self._check_open()
            if name in self._readers:
                self._check_same_type(name, msgtype)
                return
            dds_topic = self._topic(name, msgtype)
            reliable, _ = self._sub_qos
            # The DDS-side history only bridges the listener's wake-ups; the inbox
            # bounds what waits for receive() and counts what it drops.
            inbox, store_type, most = self._inbox, msgtype, max(self._queue_size, _DDS_HISTORY)

            def on_data_available(reader: Any) -> None:
                while True:  # take until empty: a burst may exceed one take
                    try:
                        samples = reader.take(N=most)
                    except Exception as err:
                        inbox.reject(name, f"DDS take failed: {err}")
                        return
                    for sample in samples:
                        if isinstance(sample, bytes):  # not a dispose/unregister notice
                            inbox.put(name, store_type, sample)
                    if len(samples) < most:
                        return

            qos = self._qos(reliable, most)
            listener = self._dds.core.Listener(on_data_available=on_data_available)
            self._readers[name] = self._dds.sub.DataReader(
                self._participant, dds_topic, qos=qos, listener=listener
            )

    def publish_raw(self, topic: str, msgtype: str, payload: bytes) -> None:
        """Publish CDR bytes as they are (for bridges and for testing malformed input).

        Cyclone DDS checks the bytes against the ROS 2 type and refuses a sample that is
        cut short or whose lengths overrun it (:class:`TransportError`); it pads what it
        sends to a multiple of 4 bytes.
        """
        name = resolve_topic(topic)
        with self._lock:
            self._check_open()
            writer = self._publisher(name, msgtype)
            sample = object.__new__(writer.data_type)
            sample._raw = _Raw(bytes(payload))
            try:
                writer.write(sample)
            except Exception as err:
                raise TransportError(f"DDS refused a {msgtype} on {name}: {err}") from err

    def matched_publishers(self, topic: str) -> int:
        """How many DDS writers our subscription to ``topic`` is matched with now."""
        with self._lock:
            reader = self._readers.get(resolve_topic(topic))
            if reader is None:
                return 0
            return len(reader.get_matched_publications())

    def close(self) -> None:
        """Delete readers, writers and the participant; idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            entities = [*self._readers.values(), *self._writers.values()]
            entities += [t for _, t in self._topics.values()] + [self._participant]
            self._readers.clear()
            self._writers.clear()
            self._topics.clear()
        for entity in entities:
            entity.__del__()
        _release_domain(self._domain_id)

    # -- helpers --------------------------------------------------------------------------

    def _check_same_type(self, name: str, msgtype: str) -> None:
        known = self._topics[name][0]
        if known != msgtype:
            raise TransportError(f"topic {name} is already used with type {known}, not {msgtype}")

    def _topic(self, name: str, msgtype: str) -> Any:
        if name in self._topics:
            self._check_same_type(name, msgtype)
            return self._topics[name][1]
        check_known(self._store, msgtype, self.distro)
        dds_topic = self._dds.topic.Topic(
            self._participant, "rt" + name, _raw_type(self._store, msgtype)
        )
        self._topics[name] = (msgtype, dds_topic)
        return dds_topic

    def _publisher(self, name: str, msgtype: str) -> Any:
        if name in self._writers:
            self._check_same_type(name, msgtype)
            return self._writers[name]
        dds_topic = self._topic(name, msgtype)
        reliable, depth = self._pub_qos
        writer = self._dds.pub.DataWriter(
            self._participant, dds_topic, qos=self._qos(reliable, depth)
        )
        self._writers[name] = writer
        logger.debug("DDS writer on %s (%s)", "rt" + name, dds_type_name(msgtype))
        return writer

    def _qos(self, reliable: bool, depth: int) -> Any:
        policy = self._dds.qos.Policy
        return self._dds.qos.Qos(
            policy.Reliability.Reliable(max_blocking_time=100_000_000)
            if reliable
            else policy.Reliability.BestEffort,
            policy.Durability.Volatile,
            policy.History.KeepLast(depth),
            # ROS 2 speaks XCDR1 (plain CDR), the encoding rosbags writes.
            policy.DataRepresentation(use_cdrv0_representation=True),
        )
