"""``habsom replay`` and ``habsom live`` as a pair on loopback, each in its own process: the
novelty live publishes is ``habsom score``'s on the same log, value for value.

``habsom replay`` starts first and waits for a subscriber, so the test also shows that a
``habsom live`` started second misses no scan. DDS: Cyclone DDS bound to ``lo``, multicast
off, 127.0.0.1 its only peer (both commands' default). Zenoh: multicast scouting off, the
replay listening on a free ``tcp/127.0.0.1`` port, live connecting to it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from habsom.io import read_csv
from habsom.pipeline import ScoreConfig, score_log
from tests.live.helpers import habsom_cmd, laser_scans, loopback_links, run_pair, write_bag

N = 60  # scans of the bag: 1.5 s at its own rate (40 a second)


# Each transport runs end to end once in the fast run (Zenoh here, DDS in
# test_live_roundtrip); both run here and there in the slow one.
@pytest.mark.parametrize("kind", [pytest.param("dds", marks=pytest.mark.slow), "zenoh"])
def test_replay_to_live_gives_the_novelty_of_score(tmp_path: Path, kind: str) -> None:
    bag = tmp_path / "robot"
    write_bag(bag, laser_scans(N))
    to, source = loopback_links(kind)
    out = tmp_path / "live.csv"
    live, robot_rc, robot_err = run_pair(
        habsom_cmd("replay", str(bag), *to, "--speed", "2", "--wait-s", "60"),
        habsom_cmd(
            "live", *source, "--out", str(out), "--max-results", str(N), "--duration-s", "60"
        ),
        live_timeout=90,
        robot_timeout=60,
    )
    assert live.returncode == 0, live.stderr
    assert robot_rc == 0, robot_err
    assert f"published {N} scans on /scan over {kind}" in robot_err
    assert "no subscriber" not in robot_err  # it waited for live, and live heard every scan
    assert f"scored {N} scans from {N} messages" in live.stderr
    want = score_log(bag, ScoreConfig())
    got = read_csv(out)
    np.testing.assert_array_equal(got.column("novelty"), want.novelty)
    np.testing.assert_array_equal(got.column("winner").astype(int), want.winners)
    assert want.stamp_ns is not None
    np.testing.assert_array_equal(got.column("time_s"), want.stamp_ns / 1e9)


@pytest.mark.parametrize("link", ["dds", "zenoh-peer"])
def test_a_sonar_ring_log_goes_as_range_rings_with_odometry(tmp_path: Path, link: str) -> None:
    """In one process (the library pair): a CSV sonar log with positions, published as one
    ``sensor_msgs/Range`` per sonar and an Odometry per ring, is scored as ``score`` does.

    (Presented by distance, ``--every-m``, it may not be: live joins odometry without
    waiting, and scans and odometry on two topics may arrive in either order.)"""
    import threading

    from habsom.io.stream import iter_scans
    from habsom.live import LiveScorer
    from habsom.live.runner import warm_up
    from habsom.pipeline.model import stream_model
    from habsom.transports.publish import replay
    from tests.transports.links import pair
    from tests.transports.messages import unique_prefix, wait_until

    rng = np.random.default_rng(3)
    # float32-exact, three places; 4 sonars, a length the other tests compile (and few messages)
    rings = np.round(rng.uniform(0.2, 5.0, (3, 4)) * 32) / 32
    rows = rings[rng.integers(3, size=40)]
    rows[::7, 2] = 0.0  # too close: input 1
    log = tmp_path / "sonar.csv"
    lines = ["time_s,x,y," + ",".join(f"sonar_{i}" for i in range(rings.shape[1]))]
    lines += [
        f"{0.05 * k:.2f},{0.1 * k:g},0," + ",".join(str(float(v)) for v in r)
        for k, r in enumerate(rows)
    ]
    log.write_text("\n".join(lines) + "\n")
    config = ScoreConfig()
    topic, odom = (unique_prefix("ring") + t for t in ("/sonar", "/odom"))
    scorer = LiveScorer(lambda dim: stream_model(config, dim), config, scan_topics=(topic,))
    results, kinds = [], []
    with pair(link) as (robot, listener):
        listener.subscribe(odom, "nav_msgs/msg/Odometry")
        listener.subscribe(topic, "sensor_msgs/msg/Range")
        sender = threading.Thread(
            target=replay,
            args=(iter_scans(log), robot),
            kwargs={"scan_type": "range", "scan_topic": topic, "odom_topic": odom, "speed": 4.0},
        )
        warm_up(dim=rings.shape[1])  # compiled before the first ring: no queue overflow
        sender.start()

        quiet = [0.0]

        def heard() -> bool:  # until the sender is done and nothing came for 0.3 s
            got = listener.receive(0.05)
            for m in got:
                kinds.append(m.msgtype)
                result = scorer.feed(m)
                if result is not None:
                    results.append(result)
            quiet[0] = 0.0 if got or sender.is_alive() else quiet[0] + 0.05
            return quiet[0] >= 0.3

        assert wait_until(heard, 30.0, step=0.0)
        sender.join()
        dropped = listener.dropped
    want = score_log(log, config)
    assert scorer.counts.n_rejected == 0 and dropped == 0, (scorer.counts, dropped)
    assert kinds.count("nav_msgs/msg/Odometry") == len(rows)  # one before each ring
    assert kinds.count("sensor_msgs/msg/Range") == rings.shape[1] * len(rows)
    np.testing.assert_array_equal([r.novelty for r in results], want.novelty)
    np.testing.assert_array_equal([r.winner for r in results], want.winners)
