"""CARMEN logs written here, line by line from the format's definition, read back exactly."""

from __future__ import annotations

import csv
import gzip
import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom import NoveltyFilter, ranges_to_inputs
from habsom.cli.app import app
from habsom.errors import InputError
from habsom.io import ReadOptions, detect_format, read_log
from habsom.io.carmen import parse_stamp_ns, read_carmen

runner = CliRunner()
T0 = 976052857  # seconds: the Intel lab logs start near here


def make_log(rng: np.random.Generator, n: int = 40, beams: int = 180) -> dict[str, np.ndarray]:
    """Ranges (some at 81.91 m: no echo), a driven path of poses, times 0.1 s apart."""
    ranges = np.round(rng.uniform(0.3, 12.0, (n, beams)), 2)
    ranges[rng.random((n, beams)) < 0.05] = 81.91
    heading = np.cumsum(rng.normal(0, 0.05, n))
    step = rng.uniform(0.02, 0.08, n)
    x = np.round(np.cumsum(step * np.cos(heading)), 6)
    y = np.round(np.cumsum(step * np.sin(heading)), 6)
    theta = np.round(heading, 6)
    micro = np.arange(n) * 100_000 + rng.integers(0, 999, n)
    return {"ranges": ranges, "x": x, "y": y, "theta": theta, "micro": micro}


def stamp(d: dict[str, np.ndarray], i: int) -> str:
    return f"{T0 + int(d['micro'][i]) // 1_000_000}.{int(d['micro'][i]) % 1_000_000:06d}"


def flaser_lines(d: dict[str, np.ndarray], message: str = "FLASER") -> list[str]:
    lines = ["# CARMEN Logfile", "# file format is one message per line", "PARAM robot_width 0.5"]
    for i, r in enumerate(d["ranges"]):
        pose = f"{d['x'][i]} {d['y'][i]} {d['theta'][i]}"
        lines.append(f"ODOM {pose} 0.3 0.0 0.0 {stamp(d, i)} nohost {i * 0.1:.6f}")
        ranges = " ".join(f"{v:.2f}" for v in r)
        lines.append(
            f"{message} {len(r)} {ranges} {pose} {pose} {stamp(d, i)} nohost {i * 0.1:.6f}"
        )
    return lines


def robotlaser_lines(d: dict[str, np.ndarray], start: float, step: float) -> list[str]:
    lines = []
    for i, r in enumerate(d["ranges"]):
        pose = f"{d['x'][i]} {d['y'][i]} {d['theta'][i]}"
        ranges = " ".join(f"{v:.2f}" for v in r)
        lines.append(
            f"ROBOTLASER1 0 {start} {step * len(r)} {step} 81.91 0.01 0 {len(r)} {ranges} "
            f"0 {pose} {pose} 0.3 0.0 0.5 0.3 1e+06 {stamp(d, i)} nohost {i * 0.1:.6f}"
        )
    return lines


def write(path: Path, lines: list[str]) -> Path:
    text = "\n".join(lines) + "\n"
    if path.suffix == ".gz":
        with gzip.open(path, "wt", encoding="ascii") as fh:
            fh.write(text)
    else:
        path.write_text(text, encoding="ascii")
    return path


def expected_ns(d: dict[str, np.ndarray]) -> np.ndarray:
    return (T0 * 10**9 + d["micro"].astype(np.int64) * 1000).astype(np.int64)


@pytest.mark.parametrize("name", ["intel.log", "fr079.clf", "csail.log.gz"])
def test_flaser_round_trip_python_api(tmp_path: Path, name: str) -> None:
    d = make_log(np.random.default_rng(1))
    p = write(tmp_path / name, flaser_lines(d))
    assert detect_format(p) == "carmen"
    log = read_carmen(p)
    laser = log.lasers["FLASER"]
    np.testing.assert_array_equal(laser.ranges, d["ranges"])
    np.testing.assert_array_equal(laser.robot_pose, np.column_stack([d["x"], d["y"], d["theta"]]))
    np.testing.assert_array_equal(laser.stamp_ns, expected_ns(d))
    np.testing.assert_allclose(laser.angles[[0, 90, 179]], np.deg2rad([-90, 0, 89]))
    assert log.odometry is not None
    np.testing.assert_array_equal(log.odometry.stamp_ns, expected_ns(d))
    np.testing.assert_array_equal(log.odometry.pose[:, 0], d["x"])


def test_read_log_reduces_to_sectors_and_keeps_poses_and_times(tmp_path: Path) -> None:
    d = make_log(np.random.default_rng(2))
    p = write(tmp_path / "run.log", flaser_lines(d))
    log = read_log(p, options=ReadOptions(sectors=16))
    r = np.where(d["ranges"] >= 81.91, np.inf, d["ranges"])
    edges = (np.arange(17) * 180 + 15) // 16
    want = np.stack([r[:, a:b].min(axis=1) for a, b in itertools.pairwise(edges)], 1)
    np.testing.assert_array_equal(log.values, want)
    np.testing.assert_array_equal(log.stamp_ns, expected_ns(d))
    assert log.xy is not None
    np.testing.assert_array_equal(log.xy, np.column_stack([d["x"], d["y"]]))
    assert log.angles is not None and -np.pi / 2 < log.angles[0] < log.angles[-1] < np.pi / 2
    assert any("FLASER" in n for n in log.notes)


def test_robotlaser1_uses_the_lines_geometry(tmp_path: Path) -> None:
    d = make_log(np.random.default_rng(3), beams=361)
    step = np.pi / 360
    p = write(tmp_path / "mit.log", robotlaser_lines(d, -np.pi / 2, step))
    laser = read_carmen(p).lasers["ROBOTLASER1"]
    np.testing.assert_array_equal(laser.ranges, d["ranges"])
    np.testing.assert_allclose(laser.angles[-1], np.pi / 2)
    assert laser.max_range == 81.91
    np.testing.assert_array_equal(laser.stamp_ns, expected_ns(d))


def test_several_lasers_front_by_default_rear_by_topic(tmp_path: Path) -> None:
    d = make_log(np.random.default_rng(4))
    p = write(tmp_path / "two.log", flaser_lines(d) + flaser_lines(d, "RLASER")[4::2])
    front = read_log(p)
    assert "also RLASER" in " ".join(front.notes)
    rear = read_log(p, options=ReadOptions(topics=("RLASER",)))
    assert rear.angles is not None and front.angles is not None
    np.testing.assert_allclose(np.mod(rear.angles - front.angles, 2 * np.pi), np.pi)
    with pytest.raises(InputError, match=r"FLASER \(40 scans\), RLASER"):
        read_log(p, options=ReadOptions(topics=("/scan",)))


def test_score_cli_round_trip_times_distance_and_novelty(tmp_path: Path) -> None:
    d = make_log(np.random.default_rng(5))
    p = write(tmp_path / "run.log.gz", flaser_lines(d))
    out = tmp_path / "n.csv"
    r = runner.invoke(app, ["score", str(p), "--out", str(out), "--seed", "3"])
    assert r.exit_code == 0, r.output
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(row["time_s"]) for row in rows])
    np.testing.assert_allclose(t, expected_ns(d) / 1e9, rtol=0, atol=1e-6)
    steps = np.hypot(np.diff(d["x"]), np.diff(d["y"]))
    dist = np.array([float(row["distance_m"]) for row in rows])
    np.testing.assert_allclose(dist, np.concatenate([[0], np.cumsum(steps)]), atol=1e-9)
    # the same novelty as the Python API on the same ranges
    X = ranges_to_inputs(read_log(p).values, 4.0)
    want = NoveltyFilter(16, seed=3).process(X)
    np.testing.assert_allclose([float(row["novelty"]) for row in rows], want, atol=1e-12)


@pytest.mark.parametrize(
    ("line", "match"),
    [
        ("FLASER 3 1.0 2.0", r"bad.log:2: FLASER announces 3 range readings"),
        ("FLASER 2 1.0 x 0 0 0 0 0 0 5.0 h 0.1", r"bad.log:2: FLASER range readings is 'x'"),
        ("FLASER 2 1.0 2.0 0 0 0 0 0 0", r"bad.log:2: FLASER line ends before its ipc_timestamp"),
        ("ODOM 0 0 nan 0 0 0 1.0 h 0.1", r"bad.log:2: ODOM odometry theta is nan"),
        ("FLASER -4 1.0", r"bad.log:2: FLASER num_readings is -4, not a count"),
    ],
)
def test_malformed_lines_name_file_and_line(tmp_path: Path, line: str, match: str) -> None:
    p = write(tmp_path / "bad.log", ["# header", line])
    with pytest.raises(InputError, match=match):
        read_carmen(p)
    r = runner.invoke(app, ["score", str(p), "--out", str(tmp_path / "o.csv")])
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert not (tmp_path / "o.csv").exists()


def test_truncated_gzip_and_log_without_laser(tmp_path: Path) -> None:
    d = make_log(np.random.default_rng(6))
    p = write(tmp_path / "run.log.gz", flaser_lines(d))
    cut = tmp_path / "cut.log.gz"
    cut.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    with pytest.raises(InputError, match="damaged gzip"):
        read_carmen(cut)
    only_odom = write(tmp_path / "odom.log", [ln for ln in flaser_lines(d) if ln[:4] != "FLAS"])
    with pytest.raises(InputError, match="no laser lines"):
        read_log(only_odom)


def test_a_csv_named_log_is_not_taken_for_carmen(tmp_path: Path) -> None:
    p = tmp_path / "run.log"
    p.write_text("sonar_0,sonar_1\n1.0,2.0\n", encoding="ascii")
    assert detect_format(p) == "csv"


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**33), st.integers(0, 999_999_999))
def test_stamps_parse_exactly(seconds: int, nanos: int) -> None:
    assert parse_stamp_ns(f"{seconds}.{nanos:09d}") == seconds * 10**9 + nanos
    assert parse_stamp_ns(f"{seconds}") == seconds * 10**9
