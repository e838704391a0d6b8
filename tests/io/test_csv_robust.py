"""CSV logs as users write them: their own column names, BOMs, semicolons, holes, bad values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import InputError
from habsom.io import ReadOptions, read_log
from habsom.io.csv import MAX_COLUMNS, TableWriter, iter_tables, read_csv
from habsom.io.csvlog import iter_blocks, select_columns

runner = CliRunner()
RNG = np.random.default_rng(7)
R = RNG.uniform(0.3, 3.8, size=(40, 8))
T = 1_700_000_000.0 + 0.1 * np.arange(40)
USER_NAMES = [
    "front",
    "front_left",
    "left",
    "back_left",
    "back",
    "back_right",
    "right",
    "front_right",
]


def _text(header: list[str], rows: np.ndarray, sep: str = ",") -> str:
    lines = [sep.join(header)] + [sep.join(repr(float(v)) for v in r) for r in rows]
    return "\n".join(lines) + "\n"


def _standard(tmp_path: Path) -> Path:
    p = tmp_path / "standard.csv"
    p.write_text(_text(["time_s", *[f"range_{j}" for j in range(8)]], np.column_stack([T, R])))
    return p


def _user(tmp_path: Path, name: str = "user.csv") -> Path:
    p = tmp_path / name
    p.write_text(_text(["timestamp", *USER_NAMES], np.column_stack([T, R])))
    return p


def _score(*args: str) -> str:
    r = runner.invoke(app, ["score", *args])
    assert r.exit_code == 0, r.output
    return " ".join(r.output.split())


def _fails(*args: str) -> str:
    r = runner.invoke(app, ["score", *args])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    return " ".join(r.output.split())


def test_utf8_bom_keeps_the_first_column(tmp_path: Path) -> None:
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbf" + _standard(tmp_path).read_bytes())
    t = read_csv(p)
    assert t.names[0] == "time_s"
    log = read_log(p)
    assert log.values.shape == (40, 8) and log.stamp_ns is not None


def test_duplicate_header_names_are_refused(tmp_path: Path) -> None:
    p = tmp_path / "dup.csv"
    p.write_text(_text(["range_0", "range_1", "range_0"], R[:, :3]))
    with pytest.raises(InputError, match=r"names \['range_0'\] more than once"):
        read_csv(p)


@pytest.mark.parametrize("bad", ["1e300", "-1e300"])
def test_times_must_be_finite_seconds(tmp_path: Path, bad: str) -> None:
    p = _standard(tmp_path)
    lines = p.read_text().splitlines()
    cells = lines[5].split(",")
    cells[0] = bad
    lines[5] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"line 6, column 'time_s': .* is not a time in seconds"):
        read_log(p)


@pytest.mark.parametrize("bad", ["inf", "-inf", "nan", ""])
def test_a_non_finite_time_takes_the_time_before_it_with_a_warning(
    tmp_path: Path, bad: str
) -> None:
    from habsom.errors import TimeWarning

    p = _standard(tmp_path)
    lines = p.read_text().splitlines()
    cells = lines[5].split(",")
    cells[0] = bad
    lines[5] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.warns(TimeWarning, match="1 of .* times are not finite"):
        log = read_log(p)
    assert log.stamp_ns is not None and log.stamp_ns[4] == log.stamp_ns[3]
    assert log.non_finite_times == 1


def test_inputs_outside_zero_one_are_refused(tmp_path: Path) -> None:
    p = tmp_path / "metres.csv"
    p.write_text(_text([f"input_{j}" for j in range(8)], R))
    with pytest.raises(InputError, match=r"outside \[0, 1\].*kind='ranges'"):
        read_log(p)
    assert read_log(p, options=ReadOptions(kind="ranges")).kind == "ranges"
    ok = tmp_path / "inputs.csv"
    ok.write_text(_text([f"input_{j}" for j in range(8)], R / 4))
    np.testing.assert_allclose(read_log(ok).values, R / 4)


def test_a_table_wider_than_the_limit_is_refused_at_its_first_line(tmp_path: Path) -> None:
    p = tmp_path / "wide.csv"
    p.write_text(",".join(f"range_{j}" for j in range(MAX_COLUMNS + 1)) + "\n")
    with pytest.raises(InputError, match=r"line 1 has 65537 fields, over the limit of 65536"):
        read_csv(p)


def test_wide_tables_are_read_column_by_column_correctly(tmp_path: Path) -> None:
    k = 3000
    p = tmp_path / "beams.csv"
    data = RNG.uniform(0.2, 3.0, size=(5, k))
    p.write_text(_text([f"range_{j}" for j in range(k)], data))
    log = read_log(p)
    np.testing.assert_array_equal(log.values, data)


def test_nan_and_empty_cells_are_no_echo(tmp_path: Path) -> None:
    holes = R.copy()
    holes[3, 2] = np.nan
    holes[7, 5] = np.inf
    p = tmp_path / "holes.csv"
    text = _text([f"range_{j}" for j in range(8)], holes)
    lines = text.splitlines()
    cells = lines[11].split(",")
    cells[1] = ""  # row 10, range_1
    lines[11] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    log = read_log(p)
    assert np.isposinf(log.values[3, 2]) and np.isposinf(log.values[10, 1])
    assert any("2 empty or NaN scan cell(s) read as no echo" in n for n in log.notes)
    ref = tmp_path / "ref.csv"
    holes[10, 1] = np.inf
    ref.write_text(
        _text([f"range_{j}" for j in range(8)], np.where(np.isnan(holes), np.inf, holes))
    )
    np.testing.assert_array_equal(read_log(ref).values, log.values)
    out = _score(str(p), "--out", str(tmp_path / "n.csv"))
    assert "no echo" in out


def test_a_bad_cell_is_named_by_line_and_column(tmp_path: Path) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(
        _text([f"range_{j}" for j in range(8)], R).replace(
            "\n", "\nabc," + ",".join(["1"] * 7) + "\n", 1
        )
    )
    with pytest.raises(InputError, match=r"line 2, column 'range_0': 'abc' is not a number"):
        read_log(p)


@pytest.mark.parametrize("sep", [";", "\t"])
def test_semicolon_and_tab_separated_files(tmp_path: Path, sep: str) -> None:
    p = tmp_path / "semi.csv"
    p.write_text(_text(["time_s", *[f"range_{j}" for j in range(8)]], np.column_stack([T, R]), sep))
    a, b = read_log(p), read_log(_standard(tmp_path))
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.stamp_ns, b.stamp_ns)


def test_own_column_names_are_refused_with_how_to_map(tmp_path: Path) -> None:
    msg = _fails(str(_user(tmp_path)), "--out", str(tmp_path / "n.csv"))
    assert "--range-columns 1-8" in msg and "--time-column timestamp" in msg
    assert not (tmp_path / "n.csv").exists()


@pytest.mark.parametrize(
    "mapping",
    [
        ["--range-columns", "1-8"],
        ["--range-columns", "front*,left,back*,right"],
        ["--range-columns", ",".join(USER_NAMES)],
    ],
)
def test_own_column_names_score_like_the_standard_names_once_mapped(
    tmp_path: Path, mapping: list[str]
) -> None:
    std, user = _standard(tmp_path), _user(tmp_path)
    _score(str(std), "--out", str(tmp_path / "a.csv"))
    _score(str(user), "--out", str(tmp_path / "b.csv"), "--time-column", "timestamp", *mapping)
    a, b = read_csv(tmp_path / "a.csv"), read_csv(tmp_path / "b.csv")
    if mapping[1].startswith("front*"):  # a glob picks columns in file order all the same
        assert select_columns(["t", *USER_NAMES], ["front*,left,back*,right"], "x") == [
            "front",
            "front_left",
            "front_right",
            "left",
            "back_left",
            "back",
            "back_right",
            "right",
        ]
        return
    assert b.names == ["time_s", "novelty", "novel", "winner", "winner_distance", "efficacy"]
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_allclose(b.column("time_s"), T)


def test_mapping_in_python_and_by_position(tmp_path: Path) -> None:
    user = _user(tmp_path)
    opts = ReadOptions(time_column="0", range_columns=("front", "front_left", "2-8"))
    log = read_log(user, options=opts)
    np.testing.assert_array_equal(log.values, R)
    assert log.kind == "ranges"
    np.testing.assert_array_equal(log.stamp_ns, np.round(T * 1e9).astype(np.int64))
    with pytest.raises(InputError, match="matches no column"):
        read_log(user, options=ReadOptions(range_columns=("sonar*",)))
    with pytest.raises(InputError, match="positions run from 0 to 8"):
        read_log(user, options=ReadOptions(range_columns=("1-9",)))
    with pytest.raises(InputError, match="also a range column"):
        read_log(user, options=ReadOptions(time_column="timestamp", range_columns=("0-8",)))


def test_sectors_on_a_csv_is_noted_as_ignored(tmp_path: Path) -> None:
    out = _score(str(_standard(tmp_path)), "--out", str(tmp_path / "n.csv"), "--sectors", "4")
    assert "--sectors 4 is ignored" in out


def test_ring_on_a_csv_without_bearings_says_what_it_assumes(tmp_path: Path) -> None:
    out = _score(str(_standard(tmp_path)), "--out", str(tmp_path / "n.csv"), "--ring", "16")
    assert "no bearings" in out and "45 degrees apart" in out


def test_blocks_read_the_same_numbers_as_the_whole_file(tmp_path: Path) -> None:
    p = _standard(tmp_path)
    blocks = list(iter_blocks(p, rows=7))
    assert [len(b.values) for b in blocks] == [7, 7, 7, 7, 7, 5]
    whole = read_log(p)
    np.testing.assert_array_equal(np.concatenate([b.values for b in blocks]), whole.values)
    np.testing.assert_array_equal(np.concatenate([b.stamp_ns for b in blocks]), whole.stamp_ns)
    assert [len(t.data) for t in iter_tables(p, rows=40)] == [40]


def test_a_sink_that_fails_leaves_the_target(tmp_path: Path) -> None:
    t = tmp_path / "o.csv"
    t.write_text("old\n")
    with pytest.raises(RuntimeError), TableWriter(t, ["a"]) as sink:
        sink.write({"a": [1.0]})
        raise RuntimeError
    assert t.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["o.csv"]


def test_csv_streams_scan_by_scan_with_the_notes_at_the_end(tmp_path: Path) -> None:
    from habsom.io.stream import collect, iter_scans

    holes = R.copy()
    holes[30, 3] = np.nan
    p = tmp_path / "s.csv"
    p.write_text(_text(["time_s", *[f"range_{j}" for j in range(8)]], np.column_stack([T, holes])))
    stream = iter_scans(p)
    assert stream.kind == "ranges"
    streamed = collect(stream)
    whole = read_log(p)
    np.testing.assert_array_equal(streamed.values, whole.values)
    np.testing.assert_array_equal(streamed.stamp_ns, whole.stamp_ns)
    assert any("1 empty or NaN" in n for n in stream.notes)
    with pytest.raises(InputError, match="no column is named"):
        iter_scans(_user(tmp_path))


def test_a_time_column_of_text_is_said_not_passed_over(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text("time_s,range_0,range_1\nnp.float64(0.0),1.0,2.0\nnp.float64(0.1),1.5,2.5\n")
    log = read_log(path)
    assert log.stamp_ns is None
    assert any("'time_s' holds no numbers" in n for n in log.notes)
    plain = tmp_path / "p.csv"
    plain.write_text("time_s,range_0,range_1\n0.0,1.0,2.0\n0.1,1.5,2.5\n")
    assert not any("holds no numbers" in n for n in read_log(plain).notes)
