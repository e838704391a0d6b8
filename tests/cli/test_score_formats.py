"""``habsom score`` as a user meets it: the real bag, damaged files, MCAP out, CSV variants."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.io import read_csv, write_csv

runner = CliRunner()
# The real bag, copied into the repository with its licence (data/ros-laserscan/LICENCE.md).
REAL_BAG = Path(__file__).resolve().parents[2] / "data/ros-laserscan/scan_tools_demo_big.bag"
UCI = Path(__file__).resolve().parents[2] / "data/uci-wall-following/sensor_readings_24.data"


def real_bag() -> Path:
    assert REAL_BAG.is_file(), f"{REAL_BAG} is missing from the checkout"
    return REAL_BAG


def habsom(*args: str) -> subprocess.CompletedProcess[str]:
    """The installed command line, as a user runs it (a separate process)."""
    code = "import sys; from habsom.cli import main; sys.argv[0] = 'habsom'; main()"
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120
    )


def test_real_bag_is_read(tmp_path: Path) -> None:
    out = tmp_path / "n.csv"
    res = runner.invoke(app, ["score", str(real_bag()), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "roslib/Header" in res.output and "data length field" in res.output  # repairs shown
    t = read_csv(out)
    assert len(t.data) == 360  # both chunks, seq 931..1290
    assert np.all(np.diff(t.column("time_s")) > 0)
    assert t.column("novelty").max() == 1.0 and t.column("novelty").min() < 0.2


@pytest.mark.parametrize("damage", ["truncated", "random", "empty", "header-only"])
def test_damaged_files_refused_cleanly(tmp_path: Path, damage: str) -> None:
    raw = real_bag().read_bytes()
    bad = tmp_path / "bad.bag"
    rng = np.random.default_rng(5)
    bad.write_bytes(
        {
            "truncated": raw[: len(raw) * 2 // 3],
            "random": rng.bytes(50_000),
            "empty": b"",
            "header-only": raw[:4200],
        }[damage]
    )
    out = tmp_path / "n.csv"
    res = runner.invoke(app, ["score", str(bad), "--out", str(out)])  # a process: the next test
    assert res.exit_code != 0 and isinstance(res.exception, SystemExit)  # refused, not raised
    assert "Traceback" not in res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert lines and lines[0].startswith("error:") and str(bad.name) in res.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]  # nothing half-written


def test_random_bytes_without_suffix_refused(tmp_path: Path) -> None:
    bad = tmp_path / "noise"
    bad.write_bytes(np.random.default_rng(1).bytes(4096))
    res = habsom("score", str(bad), "--out", str(tmp_path / "n.mcap"))
    assert res.returncode != 0 and "Traceback" not in res.stderr
    assert res.stderr.startswith("error:")


def test_mcap_out_reads_back_with_rosbags_and_mcap(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    csv_out, mcap_out = tmp_path / "n.csv", tmp_path / "n.mcap"
    bag = real_bag()
    assert runner.invoke(app, ["score", str(bag), "--out", str(csv_out)]).exit_code == 0
    res = runner.invoke(
        app, ["score", str(bag), "--out", str(mcap_out), "--plot", str(tmp_path / "f.png")]
    )
    assert res.exit_code == 0, res.output
    table = read_csv(csv_out)
    want_ns = np.round(table.column("time_s") * 1e9).astype(np.int64)

    with AnyReader([mcap_out]) as r:
        topics = {c.topic: c.msgtype for c in r.connections}
        assert topics["/habsom/novelty"] == "std_msgs/msg/Float32"
        assert topics["/habsom/inputs"] == "std_msgs/msg/Float32MultiArray"
        conns = [c for c in r.connections if c.topic == "/habsom/novelty"]
        got = [
            (t, cast(Any, r.deserialize(raw, c.msgtype)).data) for c, t, raw in r.messages(conns)
        ]
    assert len(got) == len(table.data)
    np.testing.assert_allclose([t for t, _ in got], want_ns, atol=1000)  # float s -> ns
    np.testing.assert_allclose([v for _, v in got], table.column("novelty"), rtol=1e-6)

    with mcap_out.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        msgs = list(reader.iter_decoded_messages(topics=["/habsom/novelty"]))
    assert {s.name if s else None for s, _, _, _ in msgs} == {"std_msgs/msg/Float32"}
    assert [m.log_time for _, _, m, _ in msgs] == [t for t, _ in got]
    assert (tmp_path / "f.png").stat().st_size > 0


def test_csv_variants_and_options(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    R = rng.uniform(0.3, 3.5, (30, 16))  # 16 sensors: the length the other tests compile
    with_header = tmp_path / "h.csv"
    write_csv(with_header, {**{f"sonar_{j}": R[:, j] for j in range(16)}, "label": ["a"] * 30})
    bare = tmp_path / "b.csv"
    bare.write_text("\n".join(",".join(repr(float(v)) for v in row) for row in R) + "\n")
    n1 = tmp_path / "n1.csv"
    n2 = tmp_path / "n2.csv"
    assert runner.invoke(app, ["score", str(with_header), "--out", str(n1)]).exit_code == 0
    res = runner.invoke(app, ["score", str(bare), "--out", str(n2), "--ranges"])
    assert res.exit_code == 0, res.output
    np.testing.assert_array_equal(read_csv(n1).column("novelty"), read_csv(n2).column("novelty"))
    # no odometry: --every is refused with the way out named; --every-k works
    res = runner.invoke(app, ["score", str(bare), "--out", str(n2), "--ranges", "--every", "0.1"])
    assert res.exit_code != 0 and "--every-k" in res.output
    res = runner.invoke(app, ["score", str(with_header), "--out", str(n2), "--every-k", "3"])
    assert res.exit_code == 0 and len(read_csv(n2).data) == 10


def test_uci_ring_resampled_and_time_base(tmp_path: Path) -> None:
    out = tmp_path / "u.csv"
    res = runner.invoke(
        app,
        [
            "score",
            str(UCI),
            "--out",
            str(out),
            "--ring",
            "16",
            "--time-base",
            "second",
            "--rate",
            "9",
            "--tau-recover",
            "300",
            "--no-learn",
        ],
    )
    assert res.exit_code == 0, res.output
    assert "tau_recover=2700" in res.output
    t = read_csv(out)
    assert len(t.data) == 5456 and np.allclose(np.diff(t.column("time_s")), 1 / 9)
    res = runner.invoke(
        app, ["score", str(UCI), "--out", str(out), "--time-base", "metre", "--tau-recover", "10"]
    )
    assert res.exit_code != 0 and "spacing" in res.output


def test_copy_of_real_bag_in_a_folder_with_odd_name(tmp_path: Path) -> None:
    d = tmp_path / "my bags"
    d.mkdir()
    shutil.copy(real_bag(), d / "x.bag")
    res = runner.invoke(app, ["score", str(d / "x.bag"), "--out", str(d / "o.csv")])
    assert res.exit_code == 0, res.output
