"""Bad options and misuse get one clear error, before anything is sent."""

from __future__ import annotations

import threading
from typing import Any

import pytest

from habsom.transports import Transport, TransportError, open_transport
from habsom.transports.dds import DdsTransport
from habsom.transports.zenoh import ZenohTransport
from tests.transports.links import next_domain
from tests.transports.messages import FLOAT32, INT32, float32, unique_prefix, wait_until


@pytest.mark.parametrize(
    ("kind", "options", "message"),
    [
        ("dds", {"queue_size": 0}, "queue_size must be a positive integer"),
        ("zenoh", {"queue_size": 2.5}, "queue_size must be a positive integer"),
        ("dds", {"subscribe_qos": "fast"}, "subscribe_qos must be one of sensor_data, default"),
        ("zenoh", {"publish_qos": "keep_all"}, "publish_qos must be one of"),
        ("dds", {"distro": "foxy"}, "unknown ROS 2 distro 'foxy'"),
        ("zenoh", {"distro": "noetic"}, "unknown ROS 2 distro 'noetic'"),
        ("zenoh", {"mode": "router"}, "mode must be 'peer' or 'client'"),
        ("zenoh", {"connect": ["127.0.0.1:7447"]}, "connect endpoints must look like"),
        ("zenoh", {"node_name": "my/node"}, "node_name must be a single name"),
        ("zenoh", {"config": {"no/such/key": 1}}, "invalid Zenoh setting no/such/key"),
        ("dds", {"interface": ""}, "invalid network interface"),
    ],
)
def test_bad_options_are_named(kind: str, options: dict[str, Any], message: str) -> None:
    extra: dict[str, Any] = {"connect": [], "listen": []} if kind == "zenoh" else {}
    extra.update(options)
    with pytest.raises(TransportError, match=message):
        open_transport(kind, domain_id=next_domain(), **extra)


def _transport(kind: str) -> DdsTransport | ZenohTransport:
    if kind == "dds":
        return DdsTransport(domain_id=next_domain())
    return ZenohTransport(connect=[], listen=[])


@pytest.mark.parametrize("kind", ["dds", "zenoh"])
def test_misuse_is_refused(kind: str) -> None:
    topic = unique_prefix("misuse") + "/x"
    transport = _transport(kind)
    try:
        with pytest.raises(TransportError, match="not in the ROS 2 jazzy type store"):
            transport.subscribe(topic, "my_msgs/msg/Unknown")
        transport.subscribe(topic, FLOAT32)
        with pytest.raises(TransportError, match=f"already used with type {FLOAT32}"):
            transport.advertise(topic, INT32)
        with pytest.raises(TransportError, match="cannot serialise a std_msgs/msg/Int32"):
            transport.publish(unique_prefix("other") + "/y", INT32, "not a message")
        with pytest.raises(TransportError, match="timeout must be a non-negative"):
            transport.receive(-1.0)
        assert transport.receive(0.0) == []
    finally:
        transport.close()
    transport.close()  # idempotent
    # Nothing of it keeps running: no reader thread outlives the transport.
    assert wait_until(lambda: not [t for t in threading.enumerate() if topic in t.name], 5.0)
    with pytest.raises(TransportError, match="is closed"):
        transport.publish(topic, FLOAT32, float32(1.0))


def test_one_process_one_dds_configuration_per_domain() -> None:
    domain = next_domain()
    first = DdsTransport(domain_id=domain)
    try:
        with pytest.raises(TransportError, match=f"DDS domain {domain} is already open"):
            DdsTransport(domain_id=domain, peers=["127.0.0.1", "127.0.0.1"])
        second = DdsTransport(domain_id=domain)  # same options: shares the domain
        second.close()
    finally:
        first.close()
    # Once every transport on it is closed, the domain may be opened anew, differently.
    DdsTransport(domain_id=domain, peers=["127.0.0.1", "127.0.0.1"]).close()


def _as_transport(transport: DdsTransport | ZenohTransport) -> Transport:
    return transport  # mypy --strict checks that both kinds satisfy the protocol


@pytest.mark.parametrize("kind", ["dds", "zenoh"])
def test_both_kinds_are_transports(kind: str) -> None:
    transport = _transport(kind)
    try:
        assert isinstance(_as_transport(transport), Transport)
        assert type(transport) is (DdsTransport if kind == "dds" else ZenohTransport)
    finally:
        transport.close()
