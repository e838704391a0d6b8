"""The stand-in robot (:mod:`habsom.transports.publish`): the messages it builds read back, as
``habsom live`` reads them, as the scans they came from; its pace is the log's; it waits for a
subscriber. The pair over the wire: tests/live/test_replay_roundtrip.py."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import ParameterError
from habsom.io.rings import RingAssembler
from habsom.io.stream import Scan, ScanStream
from habsom.live.messages import laser_scan, odometry_xy, range_reading, stamp_ns
from habsom.transports._ros import typestore
from habsom.transports.publish import LASER, ODOMETRY, RANGE, ScanPublisher, replay
from tests.transports.links import pair
from tests.transports.messages import unique_prefix

STORE = typestore("jazzy")


class Recorder:
    """A transport that keeps what is published (nothing subscribes: no wait)."""

    def __init__(self) -> None:
        self.advertised: list[tuple[str, str]] = []
        self.sent: list[tuple[str, str, Any]] = []

    def advertise(self, topic: str, msgtype: str) -> None:
        self.advertised.append((topic, msgtype))

    def publish(self, topic: str, msgtype: str, msg: Any) -> None:
        # as a transport does: CDR bytes, which a ROS 2 node decodes the same way
        data = bytes(STORE.serialize_cdr(msg, msgtype))
        self.sent.append((topic, msgtype, STORE.deserialize_cdr(data, msgtype)))


readings = arrays(
    np.float32,
    st.integers(1, 40),
    elements=st.one_of(
        st.floats(0.0009765625, 80.0, width=32),
        st.just(math.inf),
        st.just(math.nan),
    ),
)


@given(readings, st.floats(-3.2, 3.2), st.floats(0.001, 0.2))
@settings(max_examples=60, deadline=None)
def test_a_laserscan_reads_back_as_its_scan(r: np.ndarray, a0: float, da: float) -> None:
    angles = a0 + da * np.arange(r.size)
    bus = Recorder()
    ScanPublisher(bus, angles=angles, odom_topic=None).publish(Scan(r.astype(np.float64), 7))
    ((topic, msgtype, msg),) = bus.sent
    assert (topic, msgtype) == ("/scan", LASER)
    values, bearings = laser_scan(msg, r.size)  # what habsom live makes of it
    want = np.where(np.isnan(r), np.inf, r).astype(np.float64)  # NaN: no echo, as live reads
    np.testing.assert_array_equal(values, want)
    np.testing.assert_allclose(bearings, angles, atol=1e-5)
    assert stamp_ns(msg, 0) == 7


@given(readings)
@settings(max_examples=40, deadline=None)
def test_a_sonar_ring_reads_back_in_its_order(r: np.ndarray) -> None:
    ring = np.append(r, [0.0, np.inf, np.nan]).astype(np.float64)  # 12+ sonars: sonar_10
    bus = Recorder()
    ScanPublisher(bus, scan_type="range").publish(Scan(ring, 5 * 10**9, xy=(1.5, -2.0)))
    (odom, *sonars) = bus.sent
    assert odom[:2] == ("/odom", ODOMETRY) and odometry_xy(odom[2]) == (1.5, -2.0)
    assert {m[:2] for m in sonars} == {("/scan", RANGE)} and len(sonars) == ring.size
    assembler = RingAssembler()  # as habsom live assembles them, learning the ring
    closed = []
    for cycle in range(2):
        for _, _, m in sonars:
            closed += assembler.feed(
                stamp_ns(m, 0) + cycle, ("/scan", m.header.frame_id), range_reading(m)
            )
    got, when = closed[0]
    np.testing.assert_array_equal(got, ring.astype(np.float32).astype(np.float64))
    assert when == 5 * 10**9


def _stream(stamps: list[int | None], xy: bool = False) -> ScanStream:
    scans = [
        Scan(np.full(16, 1.0), t, (0.1 * i, 0.0) if xy else None) for i, t in enumerate(stamps)
    ]
    return ScanStream(iter(scans), "ranges")


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        assert s > 0
        self.now += s


def _times(stamps: list[int | None], **options: Any) -> tuple[list[float], Any, Recorder]:
    bus, clock = Recorder(), FakeClock()
    sent_at: list[float] = []
    stats = replay(
        _stream(stamps),
        bus,
        wait_s=0,
        clock=clock,
        sleep=clock.sleep,
        on_scan=lambda _n, _s: sent_at.append(clock.now - 100.0),
        **options,
    )
    return sent_at, stats, bus


S = 10**9
T0 = 1_700_000_000 * S


def test_replay_keeps_the_logs_pace_times_speed() -> None:
    rel = [0, S // 10, 2 * S // 10, S // 20, 500 * S, 500 * S + S // 10]
    stamps: list[int | None] = [T0 + t for t in rel]
    at, stats, bus = _times(stamps, speed=2.0, max_pause_s=3.0)
    # back in time: at once; a pause of 500 s: cut to 3 s
    np.testing.assert_allclose(at, [0, 0.05, 0.1, 0.1, 3.1, 3.15])
    assert stats.scans == 6 and stats.shortened == 1 and not stats.matched
    assert [stamp_ns(m, 0) for _, _, m in bus.sent] == stamps  # stamped with the log's times
    assert stats.shift_ns == 0
    fast, _, _ = _times(stamps, speed=None)
    assert fast == [0.0] * 6


def test_a_log_whose_clock_starts_at_zero_is_stamped_from_now_its_steps_kept() -> None:
    rel: list[int | None] = [0, S // 10, S // 20]
    at, stats, bus = _times(rel, speed=1.0)
    got = [stamp_ns(m, 0) for _, _, m in bus.sent]
    assert got[0] == stats.shift_ns > T0  # ROS reads a stamp of 0 as none
    assert [g - got[0] for g in got] == rel
    np.testing.assert_allclose(at, [0, 0.1, 0.1])


def test_a_log_without_times_goes_at_rate_hz_stamped_now() -> None:
    at, _, bus = _times([None] * 4, rate_hz=4.0, max_scans=3)
    np.testing.assert_allclose(at, [0, 0.25, 0.5])
    stamps = [stamp_ns(m, 0) for _, _, m in bus.sent]
    assert stamps == sorted(stamps) and stamps[0] > T0


def test_odometry_goes_before_its_scan_and_only_where_asked() -> None:
    bus = Recorder()
    replay(_stream([1, 2], xy=True), bus, wait_s=0, speed=None)
    assert [m[:2] for m in bus.sent] == [("/odom", ODOMETRY), ("/scan", LASER)] * 2
    assert odometry_xy(bus.sent[2][2]) == (0.1, 0.0)
    quiet = Recorder()
    replay(_stream([1, 2], xy=True), quiet, wait_s=0, speed=None, odom_topic=None)
    assert [m[:2] for m in quiet.sent] == [("/scan", LASER)] * 2 and len(quiet.advertised) == 1
    no_poses = Recorder()  # a log without positions: no odometry topic at all
    replay(_stream([1, 2]), no_poses, wait_s=0, speed=None)
    assert no_poses.advertised == [("/scan", LASER)]


@pytest.mark.parametrize(
    ("option", "value"),
    [("speed", 0.0), ("speed", math.inf), ("rate_hz", -1.0), ("wait_s", -1.0), ("max_scans", 0)],
)
def test_bad_options_are_refused_before_anything_is_sent(option: str, value: float) -> None:
    bus = Recorder()
    bad: dict[str, Any] = {option: value}
    with pytest.raises(ParameterError, match=option):
        replay(_stream([1]), bus, **bad)
    assert not bus.sent and not bus.advertised
    with pytest.raises(ParameterError, match="scan_type"):
        ScanPublisher(bus, scan_type="sonar")  # type: ignore[arg-type]


@pytest.mark.parametrize("link", ["dds", "zenoh-peer"])
def test_it_waits_for_a_subscriber_and_no_longer_than_asked(link: str) -> None:
    topic = unique_prefix("wait") + "/scan"
    with pair(link) as (robot, listener):
        publisher = ScanPublisher(robot, scan_topic=topic, odom_topic=None)
        assert not publisher.wait_for_subscriber(0.2)
        listener.subscribe(topic, LASER)
        assert publisher.wait_for_subscriber(10.0)


def test_the_command_fits_80_columns_and_refuses_an_unknown_transport(tmp_path: Any) -> None:
    runner = CliRunner()
    r = runner.invoke(app, ["replay", "--help"], terminal_width=80, env={"COLUMNS": "80"})
    assert r.exit_code == 0 and max(len(line) for line in r.output.splitlines()) <= 80
    log = tmp_path / "log.csv"
    log.write_text("sonar_0,sonar_1\n1.0,2.0\n")
    r = runner.invoke(app, ["replay", str(log), "--to", "pigeon"])
    assert r.exit_code == 2 and "pigeon" in r.output


def test_a_stop_ends_it_between_two_scans() -> None:
    import threading

    stop, bus = threading.Event(), Recorder()
    stats = replay(
        _stream([T0 + k * S // 100 for k in range(10)]),
        bus,
        wait_s=0,
        stop=stop,
        on_scan=lambda n, _s: stop.set() if n == 2 else None,
    )
    assert stats.scans == 2 and len(bus.sent) == 2
    stopped = threading.Event()
    stopped.set()  # before the first scan (Ctrl-C while it waits): nothing is sent
    assert replay(_stream([T0]), Recorder(), wait_s=0, stop=stopped).wall_s == 0.0
