"""The sensors' bearings, from each reader to the MCAP ``/scan`` and to the view's frames.

A LaserScan's sectors (a ROS bag), a CARMEN laser's field of view, a sonar ring placed by the
bag's transforms and the UCI robot's ring layout: the scans carry the bearings the reader
measured; ``habsom score --out x.mcap`` writes them as ``/scan``'s ``angle_min`` and
``angle_increment``; ``habsom view LOG`` sends them (and the field of view they cover) to the
page. A ring whose bearings no one gives is drawn as an even ring, and said to be.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

from habsom.io import read_log
from habsom.io.mcap_out import GRID_STEP, SCAN_TOPIC, beam_layout, scan_message
from habsom.io.rings import ring_angles, sector_angles
from habsom.io.stream import iter_scans
from habsom.live.view.sink import scan_frame
from habsom.pipeline import ScoreConfig
from habsom.pipeline.run import score_file
from tests.io.bags import DT, T0, _hdr, read_messages, write_ranges, write_scans
from tests.io.test_carmen import make_log, robotlaser_lines, write

UCI = Path(__file__).resolve().parents[2] / "data/uci-wall-following/sensor_readings_24.data"


class _Page:
    """What the view's server is given: the frames published."""

    def __init__(self) -> None:
        self.frames: list[dict[str, Any]] = []

    def publish(self, frame: dict[str, Any]) -> None:
        self.frames.append(frame)

    def finish(self) -> None:
        pass


def view_frames(log: Path) -> list[dict[str, Any]]:
    """The frames ``habsom view LOG`` sends to its page."""
    from habsom.cli.view import _replay

    page = _Page()
    _replay(log, page, ScoreConfig())
    return page.frames


def mcap_scans(log: Path, tmp: Path, say: list[str] | None = None) -> list[tuple[int, Any]]:
    """``/scan`` of ``habsom score LOG --out x.mcap``."""
    out = tmp / "scored.mcap"
    score_file(log, ScoreConfig(out=out), report=(say if say is not None else []).append)
    topics, got = read_messages(out)
    assert topics[SCAN_TOPIC] == "sensor_msgs/msg/LaserScan"
    return got[SCAN_TOPIC]


def beams(msg: Any) -> np.ndarray:
    """The bearing of each beam of a LaserScan (rad)."""
    return np.asarray(msg.angle_min + msg.angle_increment * np.arange(len(msg.ranges)))


def assert_carried(
    log: Path, tmp: Path, want: np.ndarray
) -> tuple[list[tuple[int, Any]], list[dict[str, Any]]]:
    """Every scan, the MCAP's ``/scan`` and the view's frames hold the bearings ``want``;
    the ``/scan`` messages and the frames."""
    read = read_log(log)
    assert read.angles is not None
    np.testing.assert_allclose(read.angles, want, atol=1e-6)  # a bag holds float32
    with iter_scans(log) as stream:
        scans = list(stream)
    for s in scans:
        assert s.angles is not None
        np.testing.assert_allclose(s.angles, want, atol=1e-6)
    got = mcap_scans(log, tmp)
    assert [t for t, _ in got] == [s.stamp_ns for s in scans]
    for (_, msg), s in zip(got, scans, strict=True):
        a0, da, beam = beam_layout(want, len(want))
        assert (msg.angle_min, msg.angle_increment) == pytest.approx((a0, da), abs=1e-6)
        assert msg.angle_max == pytest.approx(beams(msg)[-1], abs=1e-6)
        np.testing.assert_allclose(np.mod(beams(msg)[beam] - want + 1, 2 * np.pi) - 1, 0, atol=2e-6)
        np.testing.assert_array_equal(msg.ranges[beam], s.values.astype(np.float32))
    frames = view_frames(log)
    assert len(frames) == len(scans)
    for f, s in zip(frames, scans, strict=True):
        assert f["scan"]["bearings"] == "measured"
        np.testing.assert_allclose(f["scan"]["theta"], np.degrees(np.unwrap(want)), atol=1e-5)
        assert f["scan"]["r"] == [v if math.isfinite(v) else None for v in s.values.tolist()]
    return got, frames


def test_a_laserscan_s_sectors_keep_their_bearings(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    bag = tmp_path / "laser"
    write_scans(bag, rng.uniform(0.3, 4.5, (12, 161)).astype(np.float32), ros="2")
    want = sector_angles(161, 16, angle_min=-2.0, angle_increment=4.0 / 160)
    _, frames = assert_carried(bag, tmp_path, want)
    fov = frames[0]["scan"]["fov"]  # the 229 degrees measured, nothing behind
    half = np.degrees(want[1] - want[0]) / 2
    assert fov == pytest.approx([np.degrees(want[0]) - half, np.degrees(want[-1]) + half])
    assert fov[1] - fov[0] == pytest.approx(np.degrees(4.0 + 4.0 / 160), abs=0.5)


def test_a_carmen_laser_s_field_of_view_is_its_lines(tmp_path: Path) -> None:
    d = make_log(np.random.default_rng(1), n=10, beams=241)
    log = write(tmp_path / "run.log", robotlaser_lines(d, -2 * np.pi / 3, np.radians(1.0)))
    want = sector_angles(241, 16, angle_min=-2 * np.pi / 3, angle_increment=np.radians(1.0))
    _, frames = assert_carried(log, tmp_path, want)
    fov = frames[0]["scan"]["fov"]
    assert fov[0] == pytest.approx(-120.5, abs=0.6) and fov[1] == pytest.approx(120.5, abs=0.6)


def _ring_with_transforms(path: Path, rings: np.ndarray, bearings: np.ndarray) -> None:
    """A Range ring (one topic per sonar) and ``/tf_static`` placing each sonar's frame on
    the robot through a frame between (``sonar_j`` -> ``ring`` -> ``base_link``), and
    ``/tf`` moving the robot (``odom`` -> ``base_link``: not a mounting)."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    TF = "tf2_msgs/msg/TFMessage"

    def mount(child: str, parent: str, yaw: float, t: int = T0) -> Any:
        q = T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
        )
        v = T["geometry_msgs/msg/Vector3"](x=0.1, y=0.0, z=0.2)
        return T["geometry_msgs/msg/TransformStamped"](
            header=_hdr(ts, t, parent),
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](translation=v, rotation=q),
        )

    Range = T["sensor_msgs/msg/Range"]
    with Writer(path, version=9) as w:
        static = w.add_connection("/tf_static", TF, typestore=ts)
        moving = w.add_connection("/tf", TF, typestore=ts)
        sonars = [w.add_connection(f"/sonar_{j}", Range.__msgtype__, typestore=ts)
                  for j in range(rings.shape[1])]  # fmt: skip
        mounts = [mount(f"sonar_{j}", "ring", float(b) - 0.25) for j, b in enumerate(bearings)]
        msg = T[TF](transforms=[*mounts, mount("ring", "base_link", 0.25)])
        w.write(static, T0 - DT, ts.serialize_cdr(msg, TF))
        for i, ring in enumerate(rings):
            t = T0 + i * DT
            odom = T[TF](transforms=[mount("base_link", "odom", 0.1 * i, t)])
            w.write(moving, t, ts.serialize_cdr(odom, TF))
            for j, r in enumerate(ring):
                m = Range(header=_hdr(ts, t + j * 1000, f"sonar_{j}"), radiation_type=0,
                          field_of_view=0.4, min_range=0.05, max_range=5.0, range=float(r))  # fmt: skip
                w.write(sonars[j], t + j * 1000, ts.serialize_cdr(m, Range.__msgtype__))


def test_a_sonar_ring_takes_its_bearings_from_the_bag_s_transforms(tmp_path: Path) -> None:
    bearings = np.radians([90.0, 50.0, 30.0, 10.0, -10.0, -30.0, -50.0, -90.0])  # a front array
    rings = np.random.default_rng(2).uniform(0.3, 4.5, (10, 8))
    bag = tmp_path / "sonar"
    _ring_with_transforms(bag, rings, bearings)
    got, frames = assert_carried(bag, tmp_path, bearings)
    _, msg = got[0]  # uneven bearings: each on the nearest beam of a fine grid
    assert msg.angle_increment == pytest.approx(GRID_STEP)
    assert np.isnan(msg.ranges).sum() == len(msg.ranges) - 8
    assert frames[0]["scan"]["fov"] == pytest.approx([-100.0, 100.0])


def test_a_ring_without_bearings_is_said_to_be_unknown(tmp_path: Path) -> None:
    bag = tmp_path / "sonar"
    write_ranges(bag, np.random.default_rng(3).uniform(0.3, 4.5, (6, 8)), ros="2")
    assert read_log(bag).angles is None
    with iter_scans(bag) as stream:
        assert all(s.angles is None for s in stream)
    frames = view_frames(bag)
    assert {f["scan"]["bearings"] for f in frames} == {"unknown"}
    np.testing.assert_allclose(frames[0]["scan"]["theta"], np.arange(8) * 45.0)
    said: list[str] = []
    _, msg = mcap_scans(bag, tmp_path, said)[0]  # today's even ring, and a note that says so
    assert (msg.angle_min, msg.angle_increment) == pytest.approx((0.0, 2 * np.pi / 8))
    assert any("bearings" in line for line in said), said


def test_the_uci_robot_s_ring_runs_clockwise(tmp_path: Path) -> None:
    log = tmp_path / "sensor_readings_24.data"
    log.write_text("".join(UCI.read_text().splitlines(keepends=True)[:12]))
    want = ring_angles(24, clockwise=True)
    got, frames = assert_carried(log, tmp_path, want)
    assert np.degrees(got[0][1].angle_increment) == pytest.approx(-15.0)
    assert frames[0]["scan"]["fov"] == pytest.approx([-352.5, 7.5])


def _apart(angles: list[float]) -> bool:
    """Bearings more than two grid beams apart, round the circle."""
    a = np.sort(np.mod(angles, 2 * np.pi))
    return len(a) < 2 or float(np.diff(np.append(a, a[0] + 2 * np.pi)).min()) > 2 * GRID_STEP


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=24).filter(lambda a: _apart(a)))
def test_every_bearing_lands_on_its_own_beam(angles: list[float]) -> None:
    a = np.array(angles)
    r = np.arange(1.0, len(a) + 1)
    msg = scan_message(r, a, T0, 4.0)
    a0, da, beam = beam_layout(a, len(a))
    assert len(set(beam.tolist())) == len(a)
    off = np.mod(a0 + da * beam - a + np.pi, 2 * np.pi) - np.pi
    assert np.abs(off).max() <= GRID_STEP / 2 + 1e-9
    np.testing.assert_array_equal(msg.ranges[beam], r.astype(np.float32))
    assert np.isnan(np.delete(msg.ranges, beam)).all()


def test_the_field_of_view_of_an_even_scan_is_its_span_and_a_sensor_more() -> None:
    for n, span in [(16, 240.0), (5, 90.0), (24, 360.0)]:
        step = np.radians(span) / n
        a = -np.radians(span) / 2 + step / 2 + step * np.arange(n)
        lo, hi = scan_frame(np.ones(n), a)["fov"]
        assert (lo, hi) == pytest.approx((-span / 2, span / 2))
