"""Range topics in bags written by rosbags: stray frames, a sonar that stops, REP 117, --ring."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import InputError
from habsom.io import read_log
from habsom.io.prepare import to_inputs

T0 = 1_700_000_000 * 10**9
TS = get_typestore(Stores.ROS2_HUMBLE)
Range = TS.types["sensor_msgs/msg/Range"]


def _range(t: int, frame: str, r: float) -> bytes:
    hdr = TS.types["std_msgs/msg/Header"](
        stamp=TS.types["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9),
        frame_id=frame,
    )
    msg = Range(
        header=hdr, radiation_type=0, field_of_view=0.4, min_range=0.05, max_range=5.0, range=r
    )
    out = bytes(TS.serialize_cdr(msg, Range.__msgtype__))
    return out


def write_bag(path: Path, readings: list[tuple[int, str, float]]) -> None:
    """Readings ``(time_ns, frame_id, range)`` on one ``/sonar`` topic."""
    with Writer(path, version=9) as w:
        conn = w.add_connection("/sonar", Range.__msgtype__, typestore=TS)
        for t, frame, r in readings:
            w.write(conn, t, _range(t, frame, r))


def ring_readings(n: int, k: int = 4, seed: int = 0) -> list[tuple[int, str, float]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        for j in range(k):
            r = float(np.float32(rng.uniform(0.2, 4.5)))
            out.append((T0 + i * 100_000_000 + j * 1000, f"sonar_{j}", r))
    return out


def test_a_stray_frame_does_not_collapse_the_rings(tmp_path: Path) -> None:
    good = ring_readings(100)
    bag = tmp_path / "stray"
    stray = (good[10][0] + 1, "bumper", 1.0)  # one reading of an extra frame
    write_bag(bag, sorted([*good, stray]))
    log = read_log(bag)
    assert log.values.shape == (100, 4)
    want = np.array([r for _, _, r in good]).reshape(100, 4)
    np.testing.assert_array_equal(log.values, want)
    assert any("bumper" in n and "dropped" in n for n in log.notes)


def test_a_sonar_that_stops_does_not_truncate_the_log(tmp_path: Path) -> None:
    readings = [x for x in ring_readings(100) if not (x[1] == "sonar_2" and x[0] > T0 + 6 * 10**9)]
    bag = tmp_path / "stops"
    write_bag(bag, readings)
    log = read_log(bag)
    assert log.values.shape == (100, 4)
    assert np.isnan(log.values[61:, 2]).all() and not np.isnan(log.values[:60]).any()
    (note,) = [n for n in log.notes if "incomplete" in n]
    assert "40 of 100 rings" in note and "sonar_2" in note
    X = to_inputs(log, max_range=4.0)
    assert (X[61:, 2] == 0.0).all()  # no valid reading: no echo


def test_the_cli_says_what_was_dropped(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    write_bag(bag, sorted([*ring_readings(30), (T0 + 5, "bumper", 1.0)]))
    res = CliRunner().invoke(app, ["score", str(bag), "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 0, res.output
    assert "note:" in res.output and "bumper" in res.output
    assert "scored 30 of 30" in res.output


def test_rep117_values_in_a_range_bag(tmp_path: Path) -> None:
    rr = ring_readings(5)
    rr[0] = (rr[0][0], rr[0][1], float("-inf"))  # too close
    rr[1] = (rr[1][0], rr[1][1], float("inf"))  # nothing in range
    rr[2] = (rr[2][0], rr[2][1], float("nan"))  # no valid reading
    bag = tmp_path / "rep"
    write_bag(bag, rr)
    X = to_inputs(read_log(bag), max_range=4.0)
    assert X[0, :3].tolist() == [1.0, 0.0, 0.0]


def test_ring_refuses_a_wide_scan_across_zero(tmp_path: Path) -> None:
    from habsom.io import ScanLog

    angles = np.radians(np.arange(-135.0, 136.0, 18.0))  # 270 degrees round the front
    log = ScanLog(np.ones((3, len(angles))), "ranges", angles=angles)
    with pytest.raises(InputError, match="270 degrees, not a full ring"):
        to_inputs(log, max_range=4.0, ring=12)
    full = ScanLog(np.ones((3, 16)), "ranges", angles=np.radians(np.arange(-180.0, 180.0, 22.5)))
    assert to_inputs(full, max_range=4.0, ring=8).shape == (3, 8)
