"""Bags with several odometry topics: read when odometry is not needed, the topics listed,
the one used named; reading reports progress."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import InputError
from habsom.io import ReadOptions, read_log
from tests.io.bags import DT, T0, _hdr, _odometry

runner = CliRunner()


def two_odometry_bag(path: Path, n: int = 30) -> None:
    """LaserScans on /scan; /odom drives along x, /odom_gt along y (twice as fast)."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    Scan = ts.types["sensor_msgs/msg/LaserScan"]
    Odo = "nav_msgs/msg/Odometry"
    rng = np.random.default_rng(0)
    with Writer(path) as w:
        c_scan = w.add_connection("/scan", Scan.__msgtype__, typestore=ts)
        c_odom = w.add_connection("/odom", Odo, typestore=ts)
        c_gt = w.add_connection("/odom_gt", Odo, typestore=ts)
        for i in range(n):
            t = T0 + i * DT
            w.write(c_odom, t, ts.serialize_ros1(_odometry(ts, t, np.array([0.05 * i, 0])), Odo))
            w.write(c_gt, t, ts.serialize_ros1(_odometry(ts, t, np.array([0, 0.1 * i])), Odo))
            msg = Scan(
                header=_hdr(ts, t + 1000, "laser"),
                angle_min=-2.0,
                angle_max=2.0,
                angle_increment=4.0 / 63,
                time_increment=0.0,
                scan_time=0.1,
                range_min=0.1,
                range_max=5.0,
                ranges=rng.uniform(0.2, 4.0, 64).astype(np.float32),
                intensities=np.zeros(0, dtype=np.float32),
            )
            w.write(c_scan, t + 1000, ts.serialize_ros1(msg, Scan.__msgtype__))


def test_several_odometry_topics_are_listed_not_refused(tmp_path: Path) -> None:
    bag = tmp_path / "two.bag"
    two_odometry_bag(bag)
    log = read_log(bag)
    assert log.xy is None and len(log.values) == 30
    assert any("/odom, /odom_gt" in n and "--odom-topic" in n for n in log.notes)
    # needed: --every-m then says why there is none, the topics listed just before
    r = runner.invoke(
        app, ["score", str(bag), "--out", str(tmp_path / "n.csv"), "--every-m", "0.1"]
    )
    assert r.exit_code == 2 and "/odom, /odom_gt" in r.output and "needs odometry" in r.output


@pytest.mark.parametrize(("topic", "step"), [("/odom", 0.05), ("/odom_gt", 0.1)])
def test_the_odometry_topic_chosen_is_used_and_named(
    tmp_path: Path, topic: str, step: float
) -> None:
    bag = tmp_path / "two.bag"
    two_odometry_bag(bag)
    log = read_log(bag, options=ReadOptions(odom_topic=topic))
    assert f"odometry from {topic}" in " ".join(log.notes)
    s = log.path_length()
    assert s is not None
    np.testing.assert_allclose(np.diff(s)[2:-2], step, atol=1e-6)


def test_an_unknown_odometry_topic_lists_the_known_ones(tmp_path: Path) -> None:
    bag = tmp_path / "two.bag"
    two_odometry_bag(bag)
    with pytest.raises(InputError, match=r"no nav_msgs/Odometry topic /wheel; .* /odom, /odom_gt"):
        read_log(bag, options=ReadOptions(odom_topic="/wheel"))


def test_reading_a_bag_reports_progress(tmp_path: Path) -> None:
    bag = tmp_path / "two.bag"
    two_odometry_bag(bag)
    seen: list[tuple[int, int]] = []
    read_log(
        bag, options=ReadOptions(odom_topic="/odom", progress=lambda d, t: seen.append((d, t)))
    )
    assert seen[0] == (0, 60) and seen[-1] == (60, 60)
    assert all(a[0] <= b[0] for a, b in itertools.pairwise(seen))
