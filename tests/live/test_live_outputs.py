"""The outputs of ``habsom live`` (``--out`` CSV, ``--record`` MCAP) replace their targets only
whole: a run refused at start, failed or killed leaves the old file byte for byte, or the
last state save's output; a whole run writes what it always wrote."""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter
from habsom.cli.app import app
from habsom.io import read_csv
from habsom.io.stream import Scan, ScanStream
from habsom.live import LiveScorer
from habsom.live.runner import ReplaySource, StateKeeper, run
from habsom.pipeline import ScoreConfig
from habsom.sinks.base import Schema
from habsom.sinks.csv import CsvSink
from habsom.sinks.mcap import McapRecorder
from tests.live.helpers import start_live, wait_until

ROOT = Path(__file__).resolve().parents[2]
UCI = ROOT / "data" / "uci-wall-following" / "sensor_readings_4.data"
BAG = ROOT / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
OLD = b"time_s,novelty,winner,novel\n0.5,0.25,3,0\n"
#: A live CSV's header (the output columns of a result without a path length), read as text
#: and as the bytes the csv module writes.
HEADER = ",".join(Schema().columns()) + "\n"
HEADER_BYTES = HEADER.replace("\n", "\r\n").encode()


def _left(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize(
    "bad, why", [(b"junk", "not a habsom-state file"), (b"", "the file is empty")]
)
def test_a_bad_state_leaves_the_old_outputs_byte_for_byte(
    tmp_path: Path, bad: bytes, why: str
) -> None:
    out, rec, state = tmp_path / "o.csv", tmp_path / "r.mcap", tmp_path / "bad.npz"
    out.write_bytes(OLD)
    rec.write_bytes(b"an old recording")
    state.write_bytes(bad)
    args = ["live", str(UCI), "--fast", "--out", str(out), "--record", str(rec)]
    r = CliRunner().invoke(app, [*args, "--state", str(state)])
    assert r.exit_code == 2, r.output
    assert why in r.output
    assert out.read_bytes() == OLD and rec.read_bytes() == b"an old recording"
    assert _left(tmp_path) == ["bad.npz", "o.csv", "r.mcap"]  # no temporary left


def _scans(n: int, *, fail_at: int | None = None) -> ScanStream:
    rng = np.random.default_rng(0)

    def scans() -> Iterator[Scan]:
        for i in range(n):
            if i == fail_at:
                raise OSError("the log's disk went away")
            yield Scan(rng.uniform(0, 1, 4), stamp_ns=i * 10**8)

    return ScanStream(scans(), "inputs")


def _run(out: Path, n: int, *, fail_at: int | None = None, every_s: float = 1e9) -> None:
    sink = CsvSink(out, live=True)
    scorer = LiveScorer(NoveltyFilter(4, seed=0), ScoreConfig())
    keeper = StateKeeper(None, every_s=every_s)
    run(ReplaySource(_scans(n, fail_at=fail_at), speed=None), scorer, sinks=[sink], keeper=keeper)


def test_a_run_that_fails_before_a_result_leaves_the_target(tmp_path: Path) -> None:
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    with pytest.raises(OSError, match="went away"):
        _run(out, 5, fail_at=0)
    assert out.read_bytes() == OLD and _left(tmp_path) == ["o.csv"]


def test_a_run_that_fails_later_keeps_its_rows(tmp_path: Path) -> None:
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    with pytest.raises(OSError, match="went away"):
        _run(out, 10, fail_at=6)
    assert len(read_csv(out).data) == 6 and _left(tmp_path) == ["o.csv"]


def test_a_whole_run_writes_the_rows_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    _run(out, 7, every_s=1e-9)  # a checkpoint after every scan
    table = read_csv(out)
    assert out.read_text().startswith(HEADER) and len(table.data) == 7
    np.testing.assert_array_equal(table.column("time_s"), np.arange(7) * 10**8 / 1e9)
    assert _left(tmp_path) == ["o.csv"]


def test_the_target_changes_only_at_checkpoints(tmp_path: Path) -> None:
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    sink = CsvSink(out, live=True)
    assert out.read_bytes() == OLD  # made: nothing opened
    sink.open(Schema())
    scorer = LiveScorer(NoveltyFilter(4, seed=0), ScoreConfig())
    from habsom.sinks.base import Block

    def feed(k: int) -> None:
        for i in range(k):
            result = scorer.feed_scan(Scan(np.full(4, i / 10), stamp_ns=i))
            assert result is not None
            sink.write(Block.of(result))

    feed(3)
    assert out.read_bytes() == OLD
    sink.checkpoint()
    snapshot = out.read_bytes()
    assert snapshot.startswith(HEADER_BYTES) and snapshot.count(b"\n") == 4
    feed(2)
    assert out.read_bytes() == snapshot  # rows after the save are not in the target yet
    sink.close()
    assert out.read_bytes().startswith(snapshot) and out.read_bytes().count(b"\n") == 6
    assert _left(tmp_path) == ["o.csv"]


def test_a_recording_aborted_before_anything_leaves_the_target(tmp_path: Path) -> None:
    rec = tmp_path / "r.mcap"
    rec.write_bytes(b"an old recording")
    recorder = McapRecorder(rec)
    assert rec.read_bytes() == b"an old recording"
    recorder.open(Schema())
    recorder.abort()
    assert rec.read_bytes() == b"an old recording" and _left(tmp_path) == ["r.mcap"]


@pytest.mark.slow
def test_sigkill_leaves_the_old_output_or_the_last_saved_one(tmp_path: Path) -> None:
    out, state = tmp_path / "o.csv", tmp_path / "s.npz"
    out.write_bytes(OLD)
    args = ["--speed", "4", "--out", str(out), "--state", str(state)]
    proc = start_live(str(BAG), *args, "--save-every", "0.5")
    try:
        assert wait_until(state.exists, 30.0), "no state saved"
        assert wait_until(lambda: out.read_bytes() != OLD, 10.0), "no checkpoint"
        time.sleep(1.0)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    text = out.read_text()
    assert text.startswith(HEADER) and text.endswith("\n")
    rows = read_csv(out).data
    assert 0 < len(rows) < 360 and not np.isnan(rows).any()  # whole rows only
    # killed before its first save: the old output, byte for byte
    out.write_bytes(OLD)
    proc = start_live(str(BAG), "--speed", "1", "--out", str(out), "--save-every", "1000")
    try:
        time.sleep(4.0)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert out.read_bytes() == OLD
