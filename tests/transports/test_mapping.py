"""How ROS 2 names, types and QoS map onto DDS and Zenoh, checked against rmw_zenoh's design notes."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from habsom.transports import TransportError
from habsom.transports._ros import Inbox, dds_type_name, resolve_topic, typestore
from habsom.transports.dds import _idl_type, dds_topic_name, loopback_config, network_config
from habsom.transports.zenoh import entity_gid, key_expression, liveliness_token, qos_keyexpr
from tests.transports.messages import BOOL, BUILDERS, FLOAT32, INT32, STORE, T, float32

# Examples printed in rmw_zenoh's docs/design.md (demo_nodes_cpp talker and listener).
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
LISTENER_SUB = (
    "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/"
    f"std_msgs::msg::dds_::String_/{STRING_HASH}/::,10:,:,:,,"
)
TALKER_PUB = (
    "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/"
    f"std_msgs::msg::dds_::String_/{STRING_HASH}/::,7:,:,:,,"
)


def test_type_hash_is_the_one_rmw_zenoh_documents() -> None:
    assert typestore("jazzy").hash_rihs01("std_msgs/msg/String") == STRING_HASH


def test_key_expressions_match_rmw_zenoh_examples() -> None:
    string = "std_msgs/msg/String"
    assert key_expression(0, "chatter", string, STRING_HASH) == (
        f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )
    assert key_expression(0, "/robot1/chatter", string, STRING_HASH) == (
        f"0/robot1/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )


def test_liveliness_tokens_match_rmw_zenoh_examples() -> None:
    string = "std_msgs/msg/String"
    listener = liveliness_token(
        2,
        "aac3178e146ba6f1fc6e6a4085e77f21",
        0,
        10,
        "MS",
        "listener",
        topic=("/chatter", string, STRING_HASH, qos_keyexpr(True, 10)),
    )
    talker = liveliness_token(
        2,
        "8b20917502ee955ac4476e0266340d5c",
        0,
        10,
        "MP",
        "talker",
        topic=("chatter", string, STRING_HASH, qos_keyexpr(True, 7)),
    )
    assert listener == LISTENER_SUB
    assert talker == TALKER_PUB
    node = liveliness_token(2, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 0, "NN", "listener")
    assert node == "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"


def test_qos_fields_equal_to_rmw_zenoh_defaults_are_left_empty() -> None:
    assert qos_keyexpr(True, 42) == "::,:,:,:,,"
    assert qos_keyexpr(False, 5) == "2::,5:,:,:,,"


def test_entity_gid_is_16_bytes_and_depends_on_the_whole_token() -> None:
    gid = entity_gid(LISTENER_SUB)
    assert len(gid) == 16
    assert gid == entity_gid(LISTENER_SUB)
    assert gid != entity_gid(LISTENER_SUB[:-1])


def test_dds_names() -> None:
    assert dds_topic_name("/scan") == "rt/scan"
    assert dds_topic_name("sonar/front") == "rt/sonar/front"
    assert dds_type_name("sensor_msgs/msg/LaserScan") == "sensor_msgs::msg::dds_::LaserScan_"
    assert dds_type_name("std_msgs/msg/Float32") == "std_msgs::msg::dds_::Float32_"


def test_loopback_config_keeps_traffic_on_lo() -> None:
    xml = loopback_config()
    assert '<NetworkInterface name="lo"/>' in xml
    assert "<AllowMulticast>false</AllowMulticast>" in xml
    assert '<Peer address="127.0.0.1"/>' in xml
    real = network_config("eth0")
    assert '<NetworkInterface name="eth0"/>' in real
    assert "<AllowMulticast>true</AllowMulticast>" in real
    with pytest.raises(TransportError, match="invalid network interface"):
        network_config('eth0"/><Evil')


@pytest.mark.parametrize(
    "bad", ["", "/", "//scan", "/scan/", "2scan", "/sc an", "/a__b", "/scan-1", None]
)
def test_invalid_topic_names_are_refused(bad: Any) -> None:
    with pytest.raises(TransportError, match="topic name"):
        resolve_topic(bad)


@pytest.mark.parametrize("bad", ["LaserScan", "sensor_msgs/LaserScan", "sensor_msgs/srv/Foo", ""])
def test_invalid_type_names_are_refused(bad: str) -> None:
    with pytest.raises(TransportError, match="invalid ROS 2 message type"):
        dds_type_name(bad)


_token = st.from_regex(r"[A-Za-z_][A-Za-z0-9]{0,8}", fullmatch=True)


@given(st.lists(_token, min_size=1, max_size=4))
def test_resolving_is_idempotent_and_absolute(tokens: list[str]) -> None:
    name = resolve_topic("/".join(tokens))
    assert name.startswith("/")
    assert resolve_topic(name) == name
    assert dds_topic_name(name) == "rt" + name


@given(st.integers(0, 60), st.integers(1, 20))
def test_inbox_keeps_the_newest_and_counts_the_rest(n: int, maxlen: int) -> None:
    inbox = Inbox(STORE, maxlen)
    for i in range(n):
        inbox.put("/n", INT32, bytes(STORE.serialize_cdr(T[INT32](data=i), INT32)))
    got = inbox.take(0.0)
    assert [m.data.data for m in got] == list(range(max(0, n - maxlen), n))
    assert inbox.dropped == max(0, n - maxlen)
    assert inbox.received == n
    assert inbox.take(0.0) == []


def _to_idl(cls: Any, msg: Any) -> Any:
    """The Cyclone DDS sample equal to a rosbags message (structs, arrays and scalars)."""
    hints = cls.__annotations__
    values = {}
    for field in dataclasses.fields(msg):
        if field.name not in hints:
            continue
        value = getattr(msg, field.name)
        if dataclasses.is_dataclass(value):
            value = _to_idl(hints[field.name], value)
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        values[field.name] = value
    return cls(**values)


MESSAGES = {
    **{msgtype: build(3) for msgtype, build in BUILDERS.items()},
    FLOAT32: float32(0.375),
    INT32: T[INT32](data=-7),
    BOOL: T[BOOL](data=True),
    "std_msgs/msg/String": T["std_msgs/msg/String"](data="habsom"),
}


@pytest.mark.parametrize("msgtype", MESSAGES)
def test_the_dds_type_serialises_to_rosbags_cdr(msgtype: str) -> None:
    """Cyclone DDS's own encoding of the type we announce is byte for byte rosbags' CDR."""
    msg = MESSAGES[msgtype]
    cls = _idl_type(STORE, msgtype)
    assert cls.__idl_typename__ == dds_type_name(msgtype)
    native = _to_idl(cls, msg).serialize(use_version_2=False)
    assert native == bytes(STORE.serialize_cdr(msg, msgtype))


def test_humble_range_has_no_variance_and_no_type_hash() -> None:
    humble = typestore("humble")
    fields = [name for name, _ in humble.fielddefs["sensor_msgs/msg/Range"][1]]
    assert "variance" not in fields
    cls = _idl_type(humble, "sensor_msgs/msg/Range")
    assert "variance" not in cls.__annotations__
    assert "variance" in _idl_type(STORE, "sensor_msgs/msg/Range").__annotations__
