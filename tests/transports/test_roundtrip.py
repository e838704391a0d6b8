"""Round trips over loopback: what one transport publishes, another receives, unchanged."""

from __future__ import annotations

import logging
import signal
import time

import pytest

from habsom.transports import TransportError
from tests.transports.links import (
    LINKS,
    join,
    next_domain,
    open_link,
    pair,
    receive_n,
    start_peer,
    subscriber_options,
)
from tests.transports.messages import (
    BOOL,
    BUILDERS,
    FLOAT32,
    INT32,
    SCAN,
    STORE,
    T,
    assert_same,
    float32,
    free_port,
    unique_prefix,
    wait_until,
)


@pytest.mark.parametrize("link", LINKS)
def test_scan_range_and_odometry_arrive_field_by_field(link: str) -> None:
    prefix = unique_prefix("types")
    with pair(link) as (robot, habsom):
        for msgtype, build in BUILDERS.items():
            topic = f"{prefix}/{msgtype.rsplit('/', 1)[1].lower()}"
            join(robot, habsom, topic, msgtype, build(0))
            for seq in (1, 2, 3):
                robot.publish(topic, msgtype, build(seq))
            got = receive_n(habsom, 3, 5.0)
            assert [m.topic for m in got] == [topic] * 3
            assert [m.msgtype for m in got] == [msgtype] * 3
            for seq, message in zip((1, 2, 3), got, strict=True):
                assert_same(message.data, build(seq))
        assert habsom.dropped == 0
        assert habsom.malformed == 0


@pytest.mark.parametrize("link", LINKS)
def test_novelty_goes_back_as_float32(link: str) -> None:
    prefix = unique_prefix("back")
    with pair(link) as (robot, habsom):
        scans = f"{prefix}/scan"
        novelty = f"{prefix}/habsom/novelty"
        join(robot, habsom, scans, SCAN, BUILDERS[SCAN](0))
        join(habsom, robot, novelty, FLOAT32, float32(-1.0))
        values = [1.0, 0.75, 0.5, 0.0078125]
        for value in values:
            habsom.publish(novelty, FLOAT32, float32(value))
        got = receive_n(robot, len(values), 5.0)
        assert [m.data.data for m in got] == values
        assert all(m.topic == novelty and m.msgtype == FLOAT32 for m in got)


@pytest.mark.parametrize("link", LINKS)
def test_small_types_and_received_times(link: str) -> None:
    prefix = unique_prefix("small")
    with pair(link) as (robot, habsom):
        join(robot, habsom, f"{prefix}/int", INT32, T[INT32](data=0))
        join(robot, habsom, f"{prefix}/flag", BOOL, T[BOOL](data=False))
        before = time.monotonic_ns()
        robot.publish(f"{prefix}/int", INT32, T[INT32](data=-(2**31)))
        robot.publish(f"{prefix}/flag", BOOL, T[BOOL](data=True))
        got = receive_n(habsom, 2, 5.0)
        after = time.monotonic_ns()
        assert sorted((m.msgtype, m.data.data) for m in got) == [(BOOL, True), (INT32, -(2**31))]
        assert all(before <= m.recv_ns <= after for m in got)


@pytest.mark.parametrize("link", LINKS)
def test_a_slow_reader_drops_the_oldest_and_counts_them(link: str) -> None:
    prefix = unique_prefix("slow")
    # Reliable subscriptions: every message reaches the queue, so only the queue drops.
    with pair(link, queue_size=4, subscribe_qos="default") as (robot, habsom):
        topic = f"{prefix}/count"
        join(robot, habsom, topic, INT32, T[INT32](data=-1))
        start = habsom.received
        for i in range(20):
            robot.publish(topic, INT32, T[INT32](data=i))
        assert wait_until(lambda: habsom.received - start >= 20, 5.0)
        got = habsom.receive(0.0)
        assert [m.data.data for m in got] == [16, 17, 18, 19]
        assert habsom.dropped == 16
        assert habsom.receive(0.0) == []


@pytest.mark.parametrize("link", LINKS)
def test_a_burst_is_counted_whole(link: str) -> None:
    """300 messages back to back: every one reaches the queue, the newest 8 stay."""
    prefix = unique_prefix("burst")
    with pair(link, queue_size=8, subscribe_qos="default") as (robot, habsom):
        topic = f"{prefix}/count"
        join(robot, habsom, topic, INT32, T[INT32](data=-1))
        start, dropped = habsom.received, habsom.dropped
        for i in range(300):
            robot.publish(topic, INT32, T[INT32](data=i))
        assert wait_until(lambda: habsom.received - start >= 300, 10.0), habsom.received - start
        assert [m.data.data for m in habsom.receive(0.0)] == list(range(292, 300))
        assert habsom.dropped - dropped == 292


def _bad_payloads() -> dict[str, bytes]:
    good = bytes(STORE.serialize_cdr(BUILDERS[SCAN](1), SCAN))
    return {
        "longer than the message": good + b"\x00" * 8,
        "unknown encapsulation": b"\x07\x07" + good[2:],
        "cut inside the ranges": good[:100],
        "hostile string length": good[:12] + b"\xf0\xff\xff\xff" + good[16:],
    }


@pytest.mark.parametrize("link", LINKS)
def test_a_malformed_payload_is_counted_logged_and_skipped(
    link: str, caplog: pytest.LogCaptureFixture
) -> None:
    prefix = unique_prefix("bad")
    bad = _bad_payloads()
    # Cyclone DDS checks CDR against the ROS 2 type itself: a writer refuses a cut or
    # hostile sample (and a reader drops one), so only what it lets pass reaches habsom.
    refused_by_dds = {"cut inside the ranges", "hostile string length"}
    with pair(link, subscribe_qos="default") as (robot, habsom):
        topic = f"{prefix}/scan"
        join(robot, habsom, topic, SCAN, BUILDERS[SCAN](0))
        sent = 0
        with caplog.at_level(logging.WARNING, logger="habsom.transports"):
            for why, payload in bad.items():
                if link == "dds" and why in refused_by_dds:
                    with pytest.raises(
                        TransportError, match="DDS refused a sensor_msgs/msg/LaserScan"
                    ):
                        robot.publish_raw(topic, SCAN, payload)
                else:
                    robot.publish_raw(topic, SCAN, payload)
                    sent += 1
            robot.publish_raw(topic, SCAN, bytes(STORE.serialize_cdr(BUILDERS[SCAN](1), SCAN)))
            got = receive_n(habsom, 1, 5.0)
            assert wait_until(lambda: habsom.malformed == sent, 5.0)
        assert sent == (2 if link == "dds" else 4)
        assert len(got) == 1
        assert_same(got[0].data, BUILDERS[SCAN](1))
        assert habsom.receive(0.2) == []
        assert habsom.malformed == sent
        skipped = [r for r in caplog.records if "malformed" in r.getMessage()]
        assert len(skipped) == sent
        assert all(topic in r.getMessage() and SCAN in r.getMessage() for r in skipped)


@pytest.mark.parametrize("link", LINKS)
def test_a_publisher_in_another_process_is_heard_and_picked_up_again(link: str) -> None:
    """The robot's side dies (SIGKILL) and comes back; the subscription hears it again."""
    prefix = unique_prefix("peer")
    domain = next_domain()
    port = free_port()
    peer = start_peer(link, domain, prefix, 1, port)
    habsom = open_link(link, domain_id=domain, **subscriber_options(link, port))
    try:
        for msgtype in BUILDERS:
            habsom.subscribe(f"{prefix}/{msgtype.rsplit('/', 1)[1].lower()}", msgtype)
        habsom.subscribe(f"{prefix}/count", INT32)

        def counts(generation: int) -> list[int]:
            seen: list[int] = []

            def enough() -> bool:
                for m in habsom.receive(0.05):
                    if m.msgtype == INT32 and m.data.data // 100_000 == generation:
                        seen.append(m.data.data % 100_000)
                    elif m.msgtype != INT32:
                        seq = m.data.header.stamp.sec - 1_700_000_000
                        assert_same(m.data, BUILDERS[m.msgtype](seq))
                return len(seen) >= 5

            assert wait_until(enough, 15.0, 0.0), f"generation {generation}: heard {seen}"
            return seen

        first = counts(1)
        assert first == sorted(first)
        peer.send_signal(signal.SIGKILL)
        peer.wait(10)
        time.sleep(0.5)
        habsom.receive(0.0)
        peer = start_peer(link, domain, prefix, 2, port)
        second = counts(2)
        assert second == sorted(second)
        assert habsom.malformed == 0
    finally:
        peer.kill()
        peer.wait(10)
        habsom.close()


def test_zenoh_attachment_and_payload_are_what_rmw_zenoh_writes() -> None:
    import zenoh

    from habsom.transports.zenoh import ATTACHMENT, entity_gid, key_expression

    prefix = unique_prefix("wire")
    with pair("zenoh-peer") as (robot, habsom):
        topic = f"{prefix}/scan"
        msgtype = "sensor_msgs/msg/LaserScan"
        key = key_expression(0, topic, msgtype, STORE.hash_rihs01(msgtype))
        samples: list[zenoh.Sample] = []
        wire = habsom._session.declare_subscriber(key, samples.append)
        try:
            join(robot, habsom, topic, msgtype, BUILDERS[msgtype](0))
            samples.clear()
            t0 = time.time_ns()
            for seq in (1, 2):
                robot.publish(topic, msgtype, BUILDERS[msgtype](seq))
            assert wait_until(lambda: len(samples) >= 2, 5.0)
        finally:
            wire.undeclare()
        token = next(
            str(reply.ok.key_expr)
            for reply in habsom._session.liveliness().get(f"@ros2_lv/0/{robot.zid}/**/MP/**")
            if reply.ok is not None
        )
        assert token.startswith(f"@ros2_lv/0/{robot.zid}/0/")
        assert f"/MP/%/%/habsom/{topic.replace('/', '%')}/" in token
        numbers = []
        for seq, sample in zip((1, 2), samples, strict=True):
            assert str(sample.key_expr) == key
            assert sample.payload.to_bytes() == bytes(
                STORE.serialize_cdr(BUILDERS[msgtype](seq), msgtype)
            )
            assert sample.attachment is not None
            raw = sample.attachment.to_bytes()
            assert len(raw) == 33
            number, stamp, length, gid = ATTACHMENT.unpack(raw)
            assert length == 16 and gid == entity_gid(token)
            assert t0 <= stamp <= time.time_ns()
            numbers.append(number)
        assert numbers[1] == numbers[0] + 1


def test_zenoh_another_type_hash_is_refused_with_the_reason(
    caplog: pytest.LogCaptureFixture,
) -> None:
    from habsom.transports.zenoh import ATTACHMENT, key_expression

    prefix = unique_prefix("hash")
    with pair("zenoh-peer") as (robot, habsom):
        topic = f"{prefix}/range"
        msgtype = "sensor_msgs/msg/Range"
        join(robot, habsom, topic, msgtype, BUILDERS[msgtype](0))
        humble = key_expression(0, topic, msgtype, "TypeHashNotSupported")
        payload = bytes(STORE.serialize_cdr(BUILDERS[msgtype](1), msgtype))
        attachment = ATTACHMENT.pack(1, time.time_ns(), 16, b"\x01" * 16)
        with caplog.at_level(logging.WARNING, logger="habsom.transports"):
            robot._session.put(humble, payload, attachment=attachment)
            assert wait_until(lambda: habsom.malformed == 1, 5.0)
        assert habsom.receive(0.2) == []
        assert any("another ROS 2 distro" in r.getMessage() for r in caplog.records)


def test_zenoh_gaps_in_sequence_numbers_are_counted_as_lost() -> None:
    from habsom.transports.zenoh import ATTACHMENT, key_expression

    prefix = unique_prefix("lost")
    with pair("zenoh-peer", subscribe_qos="default") as (robot, habsom):
        topic = f"{prefix}/count"
        join(robot, habsom, topic, INT32, T[INT32](data=-1))
        assert habsom.lost == 0
        key = key_expression(0, topic, INT32, STORE.hash_rihs01(INT32))
        payload = bytes(STORE.serialize_cdr(T[INT32](data=1), INT32))
        # One robot publisher: 1, 2, 5 (3 and 4 lost), then it restarts: 1, 2.
        for number in (1, 2, 5, 1, 2):
            attachment = ATTACHMENT.pack(number, time.time_ns(), 16, b"\x05" * 16)
            robot._session.put(key, payload, attachment=attachment)
        got = receive_n(habsom, 5, 5.0)
        assert len(got) == 5
        assert habsom.lost == 2
        assert habsom.malformed == 0


def test_dds_tells_how_many_publishers_it_hears() -> None:
    prefix = unique_prefix("matched")
    with pair("dds") as (robot, habsom):
        topic = f"{prefix}/scan"
        habsom.subscribe(topic, SCAN)
        assert habsom.matched_publishers(topic) == 0
        robot.advertise(topic, SCAN)
        assert wait_until(lambda: habsom.matched_publishers(topic) == 1, 10.0)
        assert habsom.matched_publishers(f"{prefix}/other") == 0


def test_dds_wire_bytes_are_rosbags_cdr() -> None:
    """A plain Cyclone DDS reader of the ROS 2 type decodes what we send, and the bytes are rosbags'."""
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    from habsom.transports.dds import _idl_type

    prefix = unique_prefix("ddswire")
    msgtype = "sensor_msgs/msg/Range"
    with pair("dds") as (robot, habsom):
        topic = f"{prefix}/range"
        join(robot, habsom, topic, msgtype, BUILDERS[msgtype](0))
        native = Topic(habsom._participant, "rt" + topic, _idl_type(STORE, msgtype))
        reader = DataReader(habsom._participant, native)
        try:
            want = BUILDERS[msgtype](7)
            robot.publish(topic, msgtype, want)
            samples: list[object] = []

            def taken() -> bool:
                samples.extend(reader.take(N=8))
                return bool(samples)

            assert wait_until(taken, 5.0)
            sample = samples[0]
            for field in (
                "radiation_type",
                "field_of_view",
                "min_range",
                "max_range",
                "range",
                "variance",
            ):
                assert getattr(sample, field) == getattr(want, field)
            assert sample.header.frame_id == want.header.frame_id  # type: ignore[attr-defined]
            wire = sample.serialize(use_version_2=False)  # type: ignore[attr-defined]
            assert wire == bytes(STORE.serialize_cdr(want, msgtype))
        finally:
            reader.__del__()
            native.__del__()
        got = receive_n(habsom, 1, 5.0)
        assert_same(got[0].data, BUILDERS[msgtype](7))
