"""Hostile samples on the scan topic over DDS (loopback): the live loop counts them, goes on,
scores the good ones, and holds a bounded number of bytes whatever arrives.

Cyclone DDS checks every sample's CDR against the ROS 2 type, on the writer's side
(``serdata_from_sample``) and on the reader's (``serdata_from_ser``): a cut sample, or one
whose sequence length overruns it, cannot be written at all (``publish_raw`` raises), so
what can reach habsom over DDS is a well-formed CDR with hostile contents or a wrong
encapsulation header.
"""

from __future__ import annotations

import logging
import struct
from typing import Any

import numpy as np
import pytest

from habsom import NoveltyFilter
from habsom.live.runner import TransportSource, run
from habsom.live.scorer import LiveScorer
from habsom.pipeline import ScoreConfig
from habsom.transports import TransportError, _ros
from habsom.transports._ros import Inbox
from tests.transports.links import join, pair
from tests.transports.messages import (
    INT32,
    SCAN,
    STORE,
    T,
    laser_scan,
    unique_prefix,
    wait_until,
)

_FIELDS = (
    "header",
    "angle_min",
    "angle_max",
    "angle_increment",
    "time_increment",
    "scan_time",
    "range_min",
    "range_max",
    "ranges",
    "intensities",
)


def _scan(seq: int, **change: Any) -> bytes:
    """The CDR of ``laser_scan(seq)`` with some fields changed."""
    msg = laser_scan(seq)
    fields = {f: getattr(msg, f) for f in _FIELDS} | change
    return bytes(STORE.serialize_cdr(T[SCAN](**fields), SCAN))


def _ranges_length_at(payload: bytes) -> int:
    """Offset of the ``ranges`` sequence length in a ``laser_scan`` CDR (LE, 16 ranges)."""
    offset = payload.find(struct.pack("<I", 16) + np.float32(0.0).tobytes())
    assert offset > 0
    return offset


def _refused(seq: int) -> dict[str, bytes]:
    """Samples Cyclone DDS's writer refuses (structurally malformed CDR)."""
    good = _scan(seq)
    at = _ranges_length_at(good)
    return {
        "cut short": good[:60],
        "empty": b"",
        "ranges claim 2**31 floats": good[:at] + struct.pack("<I", 2**31) + good[at + 4 :],
        "ranges claim 2**32-1 floats": good[:at] + b"\xff\xff\xff\xff" + good[at + 4 :],
        "big-endian header on little-endian data": b"\x00\x00" + good[2:],
        "an Int32 on the scan topic": bytes(STORE.serialize_cdr(T[INT32](data=7), INT32)),
    }


def _through(seq: int) -> dict[str, tuple[bytes, str]]:
    """Samples DDS delivers, with what habsom must do with each."""
    good = _scan(seq)
    nan = np.float32(np.nan)
    return {
        "unknown encapsulation": (b"\x07\x07" + good[2:], "malformed"),
        "no beams": (_scan(seq, ranges=np.zeros(0, np.float32)), "rejected"),
        "angle increment NaN": (_scan(seq, angle_increment=nan), "rejected"),
        "NaN ranges": (_scan(seq, ranges=np.full(16, np.nan, np.float32)), "scored"),
        "inf ranges": (_scan(seq, ranges=np.full(16, np.inf, np.float32)), "scored"),
        "negative ranges": (_scan(seq, ranges=np.full(16, -1.0, np.float32)), "scored"),
        "a million ranges": (_scan(seq, ranges=np.ones(10**6, np.float32)), "scored"),
        "angle increment 0": (_scan(seq, angle_increment=np.float32(0.0)), "scored"),
    }


def test_hostile_scans_are_counted_and_the_good_ones_scored() -> None:
    topic = f"{unique_prefix('hostile')}/scan"
    with pair("dds", subscribe_qos="default") as (robot, habsom):
        join(robot, habsom, topic, SCAN, laser_scan(0))
        refused = 0
        for payload in _refused(1).values():
            with pytest.raises(TransportError, match="DDS refused a sensor_msgs/msg/LaserScan"):
                robot.publish_raw(topic, SCAN, payload)
            refused += 1
        sent: list[bytes] = []  # what reaches the scorer, in order
        expected = {"malformed": 0, "rejected": 0, "scored": 0}
        for i, name in enumerate(_through(1)):
            hostile, fate = _through(2 * i + 2)[name]  # stamps rise: no stream restart
            for payload, f in ((_scan(2 * i + 1), "scored"), (hostile, fate)):
                robot.publish_raw(topic, SCAN, payload)
                expected[f] += 1
                if f != "malformed":
                    sent.append(payload)
        total = sum(expected.values())
        assert wait_until(lambda: habsom.received >= total, 10.0), habsom.received
        source = TransportSource(habsom, scan_topics=[topic])
        scorer = LiveScorer(lambda n: NoveltyFilter(n, seed=0), ScoreConfig())
        novelty: list[float] = []
        stats = run(
            source,
            scorer,
            max_results=13,
            duration_s=10.0,
            on_result=lambda r: novelty.append(r.novelty),
        )
    assert refused == 6
    assert source.malformed == expected["malformed"] == 1
    assert scorer.counts.n_rejected == expected["rejected"] == 2
    assert stats.results == expected["scored"] == len(sent) - 2 == 13
    assert source.dropped == 0
    # the same samples fed straight to a scorer give the same novelty, value for value
    alone = LiveScorer(lambda n: NoveltyFilter(n, seed=0), ScoreConfig())
    results = [alone.feed(STORE.deserialize_cdr(p, SCAN), msgtype=SCAN) for p in sent]
    assert novelty == [r.novelty for r in results if r is not None]


def test_a_flood_of_large_scans_holds_a_bounded_number_of_bytes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """60 scans of 50,000 beams (200 KB each, 12 MB in all) into a 1 MB inbox."""
    monkeypatch.setattr(_ros, "INBOX_BYTES", 2**20)
    topic = f"{unique_prefix('flood')}/scan"
    big = _scan(1, ranges=np.ones(50_000, np.float32))
    with pair("dds", subscribe_qos="default") as (robot, habsom):
        join(robot, habsom, topic, SCAN, laser_scan(0))
        start = habsom.received
        for _ in range(60):
            robot.publish_raw(topic, SCAN, big)
        assert wait_until(lambda: habsom.received - start >= 60, 10.0)
        assert habsom._inbox.queued_bytes <= 2**20
        got = habsom.receive(0.0)
        assert len(got) == 2**20 // len(big) == 5
        assert habsom.dropped == 55 and habsom.malformed == 0
        assert habsom._inbox.queued_bytes == 0


def _inbox(maxlen: int, max_bytes: int) -> Inbox:
    return Inbox(STORE, maxlen, max_bytes)


def test_the_inbox_drops_the_oldest_to_stay_within_its_bytes() -> None:
    inbox = _inbox(100, 1000)
    payloads = [_scan(i) for i in range(1, 11)]
    size = len(payloads[0])
    for p in payloads:
        inbox.put("/scan", SCAN, p)
    kept = 1000 // size
    assert inbox.queued_bytes == kept * size <= 1000
    assert inbox.dropped == 10 - kept and inbox.received == 10
    got = inbox.take(0.0)
    assert [m.data.header.stamp.sec - 1_700_000_000 for m in got] == list(range(11 - kept, 11))
    assert inbox.queued_bytes == 0


def test_a_payload_over_the_inbox_bytes_is_refused_as_malformed(
    caplog: pytest.LogCaptureFixture,
) -> None:
    inbox = _inbox(10, 100)
    with caplog.at_level(logging.WARNING, logger="habsom.transports"):
        inbox.put("/scan", SCAN, _scan(1))
    assert inbox.malformed == 1 and inbox.received == 1 and inbox.dropped == 0
    assert inbox.take(0.0) == [] and inbox.queued_bytes == 0
    assert "over the limit of 100" in caplog.text


def test_a_flood_of_malformed_payloads_is_counted_but_not_all_logged(
    caplog: pytest.LogCaptureFixture,
) -> None:
    inbox = _inbox(5000, 2**20)
    with caplog.at_level(logging.WARNING, logger="habsom.transports"):
        for _ in range(3000):
            inbox.put("/scan", SCAN, b"\x07\x07\x00\x00")
        assert inbox.take(0.0) == []
    assert inbox.malformed == 3000
    lines = [r for r in caplog.records if "malformed" in r.getMessage()]
    assert len(lines) == 100 + 3  # the first hundred, then the 1000th, 2000th and 3000th
    assert "3000 malformed so far" in lines[-1].getMessage()
