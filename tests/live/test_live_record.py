"""``habsom live --record``: the recording holds the channels ``habsom score --out x.mcap``
writes (the results, and the scans on ``/scan``), with the same messages at the same times."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from habsom.io.mcap_out import CHANNELS, EFFICACY_TOPIC, LASER, SCAN_TOPIC
from tests.io.bags import read_messages
from tests.live.helpers import habsom_cmd

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data/ros-laserscan/scan_tools_demo_big.bag"


def _values(msg: Any) -> Any:
    if hasattr(msg, "height"):  # an Image: its shape, encoding and pixels
        return (msg.height, msg.width, msg.encoding, msg.data.tobytes())
    if hasattr(msg, "ranges"):  # a LaserScan: its beams and ranges
        return (msg.angle_min, msg.angle_increment, msg.ranges.tobytes())
    data = msg.data
    return data.tobytes() if isinstance(data, np.ndarray) else data


def test_the_live_recording_has_the_channels_and_messages_of_score(tmp_path: Path) -> None:
    rec, ref = tmp_path / "rec.mcap", tmp_path / "ref.mcap"
    for cmd in (
        habsom_cmd("live", str(BAG), "--fast", "--threshold", "0.6", "--record", str(rec)),
        habsom_cmd("score", str(BAG), "--threshold", "0.6", "--out", str(ref)),
    ):
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, res.stderr
    live_topics, live = read_messages(rec)
    score_topics, score = read_messages(ref)
    assert live_topics == score_topics == {**CHANNELS, SCAN_TOPIC: LASER}
    for topic in live_topics:
        assert len(live[topic]) == len(score[topic]) > 0, topic
        assert [t for t, _ in live[topic]] == [t for t, _ in score[topic]], topic
        assert [_values(m) for _, m in live[topic]] == [_values(m) for _, m in score[topic]], topic
    assert len(live["/habsom/novelty"]) == 360
    ((t_eff, _),) = live[EFFICACY_TOPIC]  # once, at the last scan's time
    assert t_eff == live["/habsom/novelty"][-1][0]
    flags = [m.data for _, m in live["/habsom/novel"]]
    assert any(flags) and not all(flags)  # the values compared say something
