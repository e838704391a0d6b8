"""`habsom score --out x.mcap`: every channel reads back with `mcap` and `rosbags`, with the
values of the CSV output and the input's timestamps; `--copy-topics` carries the bag's scans."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.io import read_csv
from habsom.io.mcap_out import CHANNELS

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
runner = CliRunner()


@pytest.fixture(scope="module")
def scored(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    d = tmp_path_factory.mktemp("mcap")
    out, table = d / "x.mcap", d / "x.csv"
    r = runner.invoke(app, ["score", str(BAG), "--out", str(table)])
    assert r.exit_code == 0, r.output
    r = runner.invoke(
        app, ["score", str(BAG), "--out", str(out), "--copy-topics", "--threshold", "0.6"]
    )
    assert r.exit_code == 0, r.output
    return out, read_csv(table)


def _rosbags(path: Path) -> tuple[dict[str, str], dict[str, list[tuple[int, Any]]]]:
    from rosbags.highlevel import AnyReader

    got: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    with AnyReader([path]) as r:
        topics = {c.topic: c.msgtype for c in r.connections}
        for c, t, raw in r.messages():
            got[c.topic].append((t, r.deserialize(raw, c.msgtype)))
    return topics, got


def test_every_channel_reads_back_with_rosbags(scored: tuple[Path, Any]) -> None:
    out, table = scored
    topics, got = _rosbags(out)
    assert {k: topics[k] for k in CHANNELS} == CHANNELS
    assert topics["/scan"] == "sensor_msgs/msg/LaserScan"
    want_ns = np.round(table.column("time_s") * 1e9).astype(np.int64)
    nov = np.array([m.data for _, m in got["/habsom/novelty"]])
    np.testing.assert_allclose(nov, table.column("novelty"), rtol=1e-6)
    np.testing.assert_allclose([t for t, _ in got["/habsom/novelty"]], want_ns, atol=1000)
    assert [m.data for _, m in got["/habsom/winner"]] == table.column("winner").astype(int).tolist()
    np.testing.assert_allclose(
        [m.data for _, m in got["/habsom/winner_distance"]],
        table.column("winner_distance"),
        rtol=1e-6,
    )
    assert [m.data for _, m in got["/habsom/novel"]] == (nov >= 0.6).tolist()
    assert 0 < sum(m.data for _, m in got["/habsom/novel"]) < len(nov)  # the flag says something
    assert len(got["/habsom/inputs"]) == len(nov) and got["/habsom/inputs"][0][1].data.size == 16
    ((t_eff, img),) = got["/habsom/efficacy"]
    assert (img.height, img.width, img.encoding) == (10, 10, "32FC1")
    eff = np.frombuffer(img.data.tobytes(), dtype="<f4").reshape(10, 10)
    assert (
        t_eff == got["/habsom/novelty"][-1][0]
        and eff.min() >= 0.0
        and eff.max() <= 1.0
        and eff.min() < 1.0
    )


def test_copied_scans_equal_the_bag_s_own(scored: tuple[Path, Any]) -> None:
    from habsom.io.rosbag import open_bag

    out, _ = scored
    _, got = _rosbags(out)
    with open_bag(BAG) as (reader, _):
        conns = [c for c in reader.connections if c.topic == "/scan"]
        original: list[tuple[int, Any]] = [
            (t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages(conns)
        ]
    assert len(got["/scan"]) == len(original) == 360
    for (t1, a), (t2, b) in zip(got["/scan"], original, strict=True):
        assert t1 == t2
        np.testing.assert_array_equal(a.ranges, b.ranges)
        assert (a.header.stamp.sec, a.header.stamp.nanosec) == (
            b.header.stamp.sec,
            b.header.stamp.nanosec,
        )
        assert a.header.frame_id == b.header.frame_id


def test_every_channel_reads_back_with_mcap(scored: tuple[Path, Any]) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out, _ = scored
    counts: dict[str, int] = defaultdict(int)
    times: list[int] = []
    with out.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema is not None and channel.message_encoding == "cdr"
            counts[channel.topic] += 1
            times.append(message.log_time)
            if channel.topic == "/scan":
                assert len(decoded.ranges) == 681
    assert set(counts) == {*CHANNELS, "/scan"}
    assert counts["/habsom/novelty"] == counts["/scan"] == 360 and counts["/habsom/efficacy"] == 1
    assert times == sorted(times)  # one time line, outputs and copies merged


def test_copy_topics_refuses_a_csv_in_one_line(tmp_path: Path) -> None:
    src = tmp_path / "log.csv"
    src.write_text("sonar_0,sonar_1\n1.0,2.0\n1.5,2.5\n")
    r = runner.invoke(app, ["score", str(src), "--out", str(tmp_path / "x.mcap"), "--copy-topics"])
    assert r.exit_code == 2 and "only a bag or an MCAP" in r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]
