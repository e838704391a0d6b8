"""Inputs that never end, or end in the wrong place: a device, a FIFO, a NUL byte, a line
without an end. Each answers within seconds, with a one-line error or the right result, and
an output that was there stays byte for byte."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner, Result

from habsom.cli.app import app
from habsom.errors import InputError
from habsom.io import read_log
from habsom.io.csv import MAX_LINE, read_csv
from habsom.io.files import check_input, input_path
from habsom.io.stream import iter_scans

runner = CliRunner()
UCI = Path(__file__).parents[2] / "data" / "uci-wall-following" / "sensor_readings_4.data"
LIMIT_S = 5.0
OLD = b"time_s,novelty\n0.0,0.5\n"


def within(seconds: float, work: Callable[[], Any]) -> Any:
    """``work()`` in a thread; fail if it has not answered after ``seconds``."""
    got: list[Any] = []
    err: list[BaseException] = []

    def target() -> None:
        try:
            got.append(work())
        except BaseException as exc:  # handed to the test
            err.append(exc)

    t = threading.Thread(target=target, daemon=True)
    start = time.monotonic()
    t.start()
    t.join(seconds)
    assert not t.is_alive(), f"no answer after {seconds} s"
    if err:
        raise err[0]
    assert time.monotonic() - start < seconds
    return got[0]


def _small_log(tmp_path: Path) -> bytes:
    """The first 300 rows of the UCI log, as a file of no telling name (sniffed by content)."""
    data = b"".join(UCI.read_bytes().splitlines(keepends=True)[:300])
    (tmp_path / "ref.data").write_bytes(data)
    return data


def _score(*args: str) -> Result:
    return runner.invoke(app, ["score", *args])


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
@pytest.mark.parametrize("fmt", ["csv", "auto", "uci", "carmen"])
def test_a_device_is_refused_at_once_and_the_old_output_stays(
    tmp_path: Path, device: str, fmt: str
) -> None:
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    r = within(LIMIT_S, lambda: _score(device, "--out", str(out), "--format", fmt))
    assert r.exit_code == 2, r.output
    assert "a character device, not a regular file" in r.output and "--stream" in r.output
    assert "Traceback" not in r.output
    assert out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.csv"]


@pytest.mark.parametrize("read", [read_log, iter_scans, read_csv])
def test_the_library_refuses_a_device_too(read: Callable[[str], Any]) -> None:
    with pytest.raises(InputError, match="/dev/zero: a character device"):
        within(LIMIT_S, lambda: read("/dev/zero"))


def test_a_named_endless_stream_stops_at_the_limit() -> None:
    def spool() -> None:
        with input_path("/dev/zero", stream=True, limit=1 << 20):
            pass

    with pytest.raises(InputError, match="more than 1048576 bytes"):
        within(LIMIT_S, spool)


def _fifo(tmp_path: Path) -> Path:
    fifo = tmp_path / "scans"
    os.mkfifo(fifo)
    return fifo


def test_a_fifo_not_named_a_stream_is_refused_without_opening_it(tmp_path: Path) -> None:
    fifo = _fifo(tmp_path)  # nobody writes: opening it would block for ever
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    r = within(LIMIT_S, lambda: _score(str(fifo), "--out", str(out)))
    assert r.exit_code == 2 and "a FIFO, not a regular file" in r.output, r.output
    assert out.read_bytes() == OLD
    with pytest.raises(InputError, match="a FIFO"):
        check_input(fifo)


def test_a_fifo_named_a_stream_is_read_once_and_scored_as_the_file(tmp_path: Path) -> None:
    data, ref = _small_log(tmp_path), tmp_path / "ref.csv"
    assert _score(str(tmp_path / "ref.data"), "--out", str(ref)).exit_code == 0
    fifo = _fifo(tmp_path)

    def write() -> None:
        with fifo.open("wb") as fh:  # blocks until the reader opens it: once
            fh.write(data)

    writer = threading.Thread(target=write, daemon=True)
    writer.start()
    out = tmp_path / "o.csv"
    r = within(LIMIT_S, lambda: _score(str(fifo), "--stream", "--out", str(out)))
    writer.join(LIMIT_S)
    assert r.exit_code == 0, r.output
    assert not writer.is_alive()
    assert out.read_bytes() == ref.read_bytes()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_standard_input_is_read_once_as_a_stream(tmp_path: Path) -> None:
    data, ref, out = _small_log(tmp_path), tmp_path / "ref.csv", tmp_path / "o.csv"
    assert _score(str(tmp_path / "ref.data"), "--out", str(ref)).exit_code == 0
    r = within(LIMIT_S, lambda: runner.invoke(app, ["score", "-", "--out", str(out)], input=data))
    assert r.exit_code == 0, r.output
    assert out.read_bytes() == ref.read_bytes()
    r = runner.invoke(app, ["score", "-", "--out", str(out)], input=b"")
    assert r.exit_code == 2 and "the stream was empty" in r.output
    assert out.read_bytes() == ref.read_bytes()
    r = runner.invoke(app, ["score", "-", str(ref), "--stream", "--out", str(tmp_path / "f")])
    assert r.exit_code == 2 and "--stream reads one log" in r.output


@pytest.mark.parametrize(
    "text, where",
    [
        ("time_s,range_0\n0.0,1\x00.5\n", "line 2, character 6"),
        ("time_s,range_0\n0.0,1.5\n0.1,\x00\n", "line 3, character 5"),
        ('time_s,range_0,label\n0.0,1.5,"a\x00b"\n', "line 2, character 11"),
        ("time\x00_s,range_0\n0.0,1.5\n", "line 1, character 5"),
    ],
)
def test_a_nul_byte_in_a_csv_field_is_refused(tmp_path: Path, text: str, where: str) -> None:
    src = tmp_path / "nul.csv"
    src.write_text(text)
    with pytest.raises(InputError, match=f"{where}: a NUL byte"):
        read_log(src)
    out = tmp_path / "o.csv"
    out.write_bytes(OLD)
    r = _score(str(src), "--out", str(out))
    assert r.exit_code == 2 and "a NUL byte" in r.output, r.output
    assert out.read_bytes() == OLD


def test_a_line_without_an_end_is_refused_not_read_whole(tmp_path: Path) -> None:
    src = tmp_path / "long.csv"
    with src.open("w") as fh:
        fh.write("time_s,range_0\n")
        fh.write("1" * (MAX_LINE + 10))
    with pytest.raises(InputError, match=r"line 2 is longer than \d+ characters"):
        within(LIMIT_S, lambda: read_csv(src))


def test_a_regular_file_of_zeros_answers_in_time(tmp_path: Path) -> None:
    src = tmp_path / "zeros.csv"
    src.write_bytes(bytes(4 << 20))
    out = tmp_path / "o.csv"
    for fmt in ("auto", "csv"):
        args = [str(src), "--out", str(out), "--format", fmt]
        r = within(LIMIT_S, lambda: _score(*args))  # noqa: B023  # called before the next turn
        assert r.exit_code == 2 and "a NUL byte" in r.output, r.output


_CSV = "time_s,range_0,label\n" + "".join(f"{i / 10!r},{1 + i / 7!r},go\n" for i in range(12))


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(at=st.integers(0, len(_CSV) - 1))
def test_a_nul_byte_anywhere_is_refused_at_its_line(tmp_path: Path, at: int) -> None:
    src = tmp_path / "nul.csv"
    src.write_text(_CSV[:at] + "\0" + _CSV[at:])
    line = _CSV[:at].count("\n") + 1
    column = at - (_CSV.rfind("\n", 0, at) + 1) + 1
    with pytest.raises(InputError, match=f"line {line}, character {column}: a NUL byte"):
        read_log(src)
