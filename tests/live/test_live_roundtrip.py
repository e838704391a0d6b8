"""Round trips over loopback: LaserScan and Odometry in, ``habsom live`` scores them and
publishes novelty back; the novelty equals ``habsom score`` on the same scans, value for value.

DDS: Cyclone DDS bound to ``lo``, multicast off, 127.0.0.1 its only peer (the transports'
default). Zenoh: multicast scouting off, ``tcp/127.0.0.1`` endpoints only.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from habsom.io import read_csv
from habsom.transports import Message, open_transport
from tests.live.helpers import (
    LASER,
    ODOM,
    free_port,
    habsom_cmd,
    laser_scans,
    next_domain,
    odometry,
    start_live,
    wait_until,
    write_bag,
)

N = 60
TOPICS = {
    "/habsom/novelty": "std_msgs/msg/Float32",
    "/habsom/winner": "std_msgs/msg/Int32",
    "/habsom/novel": "std_msgs/msg/Bool",
}


def _link(kind: str) -> tuple[dict[str, Any], list[str]]:
    """Options of the test's transports, and ``habsom live``'s own for the same link."""
    if kind == "dds":
        d = next_domain()
        return {"domain_id": d}, ["--source", "dds", "--domain-id", str(d)]
    port = free_port()
    return (
        {"listen": [f"tcp/127.0.0.1:{port}"], "connect": []},
        ["--source", "zenoh", "--connect", f"tcp/127.0.0.1:{port}"],
    )


def _open(kind: str, opts: dict[str, Any], *, hub: bool) -> Any:
    if kind == "dds":
        return open_transport("dds", **opts)
    if hub:
        return open_transport("zenoh", listen=opts["listen"], connect=[])
    return open_transport("zenoh", connect=opts["listen"])


# Each transport runs end to end once in the fast run (DDS here, Zenoh in
# test_replay_roundtrip); both run here and there in the slow one.
@pytest.mark.parametrize("kind", ["dds", pytest.param("zenoh", marks=pytest.mark.slow)])
def test_live_publishes_the_novelty_habsom_score_gives(tmp_path: Path, kind: str) -> None:
    """Half way, the robot's publisher goes away and another one takes over."""
    scans = laser_scans(N)
    opts, live_args = _link(kind)
    hub = _open(kind, opts, hub=True)  # the test's ears: novelty, winner, novel
    pub = _open(kind, opts, hub=False)  # the robot's scan and odometry publisher
    proc = None
    got: list[Message] = []
    sent: list[Any] = []  # every scan habsom live answered, as many times as it did

    def answers() -> int:
        got.extend(hub.receive(0.02))
        return sum(m.topic == "/habsom/novelty" for m in got)

    def until_answered(scan: Any) -> None:
        """Publish ``scan`` until it is answered (a new link: discovery takes a while)."""
        before = answers()
        start = time.monotonic()
        while answers() == before:
            assert proc is not None and proc.poll() is None, proc and proc.communicate()[1]
            assert time.monotonic() - start < 30, "habsom live never answered"
            pub.publish("/t/scan", LASER, scan)
            wait_until(lambda: answers() > before, 0.3)
        wait_until(lambda: False, 1.0)  # copies of it still in flight are answered too
        sent.extend([scan] * (answers() - before))

    try:
        for topic, msgtype in TOPICS.items():
            hub.subscribe(topic, msgtype)
        for p in (pub,):
            p.advertise("/t/scan", LASER)
            p.advertise("/t/odom", ODOM)
        proc = start_live(
            *live_args,
            "--scan-topic",
            "/t/scan",
            "--odom-topic",
            "/t/odom",
            "--duration-s",
            "90",
            "--threshold",
            "0.6",
            "--record",
            str(tmp_path / "rec.mcap"),
        )
        for i in range(N):
            if i == N // 2:  # the publisher goes away and another one comes
                pub.close()
                pub = _open(kind, opts, hub=False)
                pub.advertise("/t/scan", LASER)
                pub.advertise("/t/odom", ODOM)
            pub.publish("/t/odom", ODOM, odometry(i))
            if i in (0, N // 2):
                until_answered(scans[i])
                continue
            before = answers()
            pub.publish("/t/scan", LASER, scans[i])
            assert wait_until(lambda b=before: answers() > b, 10.0), f"no answer to scan {i}"  # type: ignore[misc]
            sent.append(scans[i])

        def complete() -> bool:  # the winner and the flag of the last scan too
            answers()
            return all(sum(m.topic == t for m in got) == len(sent) for t in TOPICS)

        assert wait_until(complete, 5.0)
        proc.terminate()  # SIGTERM: habsom live stops cleanly
        proc.wait(timeout=30)
        err = proc.stderr.read() if proc.stderr else ""
        assert proc.returncode == 0, err
        assert "scored" in err
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
        pub.close()
        hub.close()
    novelty = [float(m.data.data) for m in got if m.topic == "/habsom/novelty"]
    winners = [int(m.data.data) for m in got if m.topic == "/habsom/winner"]
    flags = [bool(m.data.data) for m in got if m.topic == "/habsom/novel"]
    assert len(novelty) == len(sent) >= N
    bag = tmp_path / "same"
    write_bag(bag, sent)
    ref = tmp_path / "ref.csv"
    res = subprocess.run(habsom_cmd("score", str(bag), "--out", str(ref)), capture_output=True)
    assert res.returncode == 0, res.stderr
    want = read_csv(ref).column("novelty")
    np.testing.assert_array_equal(np.array(novelty, dtype=np.float32), want.astype(np.float32))
    np.testing.assert_array_equal(winners, read_csv(ref).column("winner").astype(int))
    assert flags == (want >= 0.6).tolist() and any(flags) and not all(flags)
    # the recording holds what came in: scoring it again gives the same numbers
    again = tmp_path / "again.csv"
    res = subprocess.run(
        habsom_cmd("score", str(tmp_path / "rec.mcap"), "--out", str(again), "--topic", "/t/scan"),
        capture_output=True,
    )
    assert res.returncode == 0, res.stderr
    np.testing.assert_array_equal(read_csv(again).column("novelty"), want)
