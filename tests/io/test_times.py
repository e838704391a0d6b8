"""Broken time in every reader: wrapped, constant, backwards, non-finite, one warning line each."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from rosbags.typesys import Stores, get_typestore
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import TimeWarning
from habsom.io import read_log
from habsom.io.stream import iter_scans
from habsom.io.times import REPEAT_RUN, TimeCheck, check_times, fill_non_finite
from tests.io.bags import T0, _open, laser_scan

runner = CliRunner()
S = 10**9
#: Each kind's times (s), as text, for a log of 40 scans at 10 Hz.
N = 40
CLEAN = [f"{1000 + 0.1 * i:.3f}" for i in range(N)]
BROKEN = {
    # 32-bit seconds read once signed, once unsigned (as a real CARMEN log's)
    "wrapped": [f"{-0.45 + 0.1 * i:.3f}" for i in range(10)]
    + [f"{4294967295.55 + 0.1 * i:.3f}" for i in range(N - 10)],
    "constant": ["1000.000"] * N,
    "backwards": CLEAN[:20] + [f"{990 + 0.1 * i:.3f}" for i in range(N - 20)],
    "non-finite": [*CLEAN[:5], "nan", "inf", *CLEAN[7:]],
}
#: The kinds that leave no usable time axis.
DISORDERED = ("backwards", "constant", "wrapped")
WORDS = {
    "wrapped": "wrapped time",
    "constant": "constant time",
    "backwards": "backwards",
    "non-finite": "not finite",
}


def _counts(t: NDArray[np.int64]) -> dict[str, int]:
    c = TimeCheck()
    c.extend(t)
    return c.counts()


def _warned(work: object) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        work()  # type: ignore[operator]
    return [str(w.message) for w in caught if issubclass(w.category, TimeWarning)]


def _carmen(path: Path, times: list[str]) -> Path:
    lines = []
    for i, t in enumerate(times):
        ranges = " ".join(f"{1 + 0.01 * ((7 * i + j) % 50):.2f}" for j in range(180))
        lines.append(f"FLASER 180 {ranges} {0.05 * i} 0 0 {0.05 * i} 0 0 {t} host {0.1 * i:.6f}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _csv(path: Path, times: list[str]) -> Path:
    rng = np.random.default_rng(1)
    # 16 ranges: the input length the other tests compile
    rows = [",".join([t, *(f"{v:.3f}" for v in rng.uniform(0.3, 3.5, 16))]) for t in times]
    path.write_text("time_s," + ",".join(f"range_{j}" for j in range(16)) + "\n" + "\n".join(rows))
    return path


def _bag(path: Path, stamps_ns: list[int]) -> Path:
    """A ROS 1 bag of LaserScans received 0.1 s apart, stamped ``stamps_ns``."""
    writer, ts = _open(path, "1")
    ts = ts or get_typestore(Stores.ROS1_NOETIC)
    msgtype = ts.types["sensor_msgs/msg/LaserScan"].__msgtype__
    rng = np.random.default_rng(2)
    with writer:
        conn = writer.add_connection("/scan", msgtype, typestore=ts)
        for i, s in enumerate(stamps_ns):
            msg = laser_scan(ts, s, rng.uniform(0.2, 4.0, 90))
            writer.write(conn, T0 + i * S // 10, ts.serialize_ros1(msg, msgtype))
    return path


def _bag_stamps(kind: str) -> list[int]:
    good = [T0 + i * S // 10 for i in range(N)]
    if kind == "wrapped":  # a 32-bit microsecond clock wrapping (4295 s back)
        return [g + 2**32 * 1000 for g in good[:10]] + good[10:]
    if kind == "constant":
        return [T0] * N
    if kind == "backwards":
        return good[:20] + [g - 5 * S for g in good[20:]]
    return good


# -- the check itself ---------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    # steps from 1 ns to 2000 s: shorter than the shortest wrap recognised (2**31 us, 2147 s)
    st.lists(st.integers(1, 2 * 10**12), min_size=0, max_size=60),
    st.integers(-(10**18), 10**18),
)
def test_strictly_increasing_times_never_warn(steps: list[int], start: int) -> None:
    t = start + np.cumsum(np.array([0, *steps], dtype=np.int64))
    assert _warned(lambda: check_times(t, "x")) == []
    assert check_times(t, "x").clean


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.sampled_from([0, 1, 5, -3, 2**32 * S, -(2**32) * S, 10**7]), min_size=0, max_size=80
    ),
    st.lists(st.integers(1, 30), min_size=1, max_size=6),
)
def test_counts_do_not_depend_on_how_the_log_is_cut(steps: list[int], cuts: list[int]) -> None:
    t = np.cumsum(np.array([0, *steps], dtype=np.int64))
    whole = _counts(t)
    blocks, k = TimeCheck(), 0
    for c in cuts * 20:
        blocks.extend(t[k : k + c])
        k += c
    blocks.extend(t[k:])
    single = TimeCheck()
    for v in t.tolist():
        single.add(v)
    assert blocks.counts() == whole == single.counts()
    assert blocks.longest_run == single.longest_run


def test_each_kind_is_counted() -> None:
    t = np.array([0, 10, 10, 20, 15, 30], dtype=np.int64)
    assert _counts(t) == {"wrapped": 0, "backwards": 1, "constant": 0, "non-finite": 0}
    runs = np.array([0, *[10] * REPEAT_RUN, 20, 20, 30], dtype=np.int64)  # one long run
    assert _counts(runs)["constant"] == REPEAT_RUN - 1
    wrap = np.array([2**32 * S - S, 2**32 * S, 5 * S, 6 * S], dtype=np.int64)
    assert _counts(wrap) == {"wrapped": 1, "backwards": 0, "constant": 0, "non-finite": 0}


def test_non_finite_times_take_the_time_before_them() -> None:
    t, k = fill_non_finite(np.array([np.nan, 2.0, np.inf, -np.inf, 5.0]))
    assert k == 3 and t.tolist() == [2.0, 2.0, 2.0, 2.0, 5.0]
    t, k = fill_non_finite(np.array([np.nan, 7.0]), previous=1.5)
    assert k == 1 and t.tolist() == [1.5, 7.0]


# -- every reader, through the command line -----------------------------------------------


def _score(path: Path, out: Path, *extra: str) -> str:
    r = runner.invoke(app, ["score", str(path), "--out", str(out), *extra])
    assert r.exit_code == 0, r.output
    return r.stderr


WRITERS = {
    "carmen": lambda p, times: _carmen(p.with_suffix(".log"), times),
    "csv": lambda p, times: _csv(p.with_suffix(".csv"), times),
}


@pytest.mark.parametrize("fmt", sorted(WRITERS))
@pytest.mark.parametrize("kind", sorted(BROKEN))
def test_a_text_log_with_broken_times_says_so_in_one_line(
    tmp_path: Path, fmt: str, kind: str
) -> None:
    log = WRITERS[fmt](tmp_path / kind, BROKEN[kind])
    err = _score(log, tmp_path / "o.csv")
    lines = [x for x in err.splitlines() if x.startswith("warning:")]
    assert len(lines) == 1, err
    assert WORDS[kind] in lines[0] and log.name in lines[0]


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_a_clean_text_log_gives_no_warning(tmp_path: Path, fmt: str) -> None:
    log = WRITERS[fmt](tmp_path / "clean", CLEAN)
    assert "warning" not in _score(log, tmp_path / "o.csv")


@pytest.mark.parametrize("kind", [*DISORDERED, "clean"])
def test_a_bag_with_broken_stamps_says_so_in_one_line(tmp_path: Path, kind: str) -> None:
    bag = _bag(tmp_path / f"{kind}.bag", _bag_stamps(kind))
    lines = [x for x in _score(bag, tmp_path / "o.csv").splitlines() if "warning" in x]
    if kind == "clean":
        assert lines == []
    else:
        assert len(lines) == 1 and lines[0].startswith("warning:") and WORDS[kind] in lines[0]
    streamed = _warned(lambda: list(iter_scans(bag)))  # the stream warns once it is read
    assert len(streamed) == len(lines)


def test_a_log_broken_every_way_gives_one_line_per_kind(tmp_path: Path) -> None:
    times = [*BROKEN["wrapped"][:20], "nan", "", *BROKEN["wrapped"][22:]]
    times[25:25] = ["4294967298.000"] * REPEAT_RUN  # a run of one time
    times[35:35] = ["4294967200.000"]  # a step back
    log = _csv(tmp_path / "all.csv", times)
    for extra in ((), ("--plot", str(tmp_path / "p.png"))):  # streamed, and read whole
        lines = [x for x in _score(log, tmp_path / "o.csv", *extra).splitlines() if "warn" in x]
        assert len(lines) == 4, lines
        for words in ("wrapped", "backwards", "constant", "not finite"):
            assert sum(words in x for x in lines) == 1


def test_the_shipped_logs_give_no_time_warning() -> None:
    from habsom.datasets import dataset_path

    bag = Path(__file__).parents[2] / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
    for path in (dataset_path("uci-24"), dataset_path("uci-4"), bag):
        assert _warned(lambda p=path: read_log(p)) == []


def test_a_streamed_csv_warns_once(tmp_path: Path) -> None:
    log = _csv(tmp_path / "c.csv", BROKEN["constant"])
    assert len(_warned(lambda: list(iter_scans(log)))) == 1
    assert len(_warned(lambda: read_log(log))) == 1


# -- what the times feed ------------------------------------------------------------------


@pytest.mark.parametrize("kind", DISORDERED)
def test_broken_times_make_a_readable_plot_and_finite_novelty(
    tmp_path: Path, kind: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    import habsom.viz.figures as figures

    drawn: dict[str, object] = {}

    def record(path: Path, panels: object, *, x: object, xlabel: str, **_: object) -> None:
        drawn.update(x=np.asarray(x), xlabel=xlabel)
        Path(path).write_bytes(b"png")

    monkeypatch.setattr(figures, "plot_novelty", record)
    log = _csv(tmp_path / f"{kind}.csv", BROKEN[kind])
    out = tmp_path / "o.csv"
    _score(log, out, "--plot", str(tmp_path / "p.png"), "--time-base", "second", "--rate-hz", "10")
    x = drawn["x"]
    assert isinstance(x, np.ndarray) and len(x) == N
    assert np.all(np.diff(x) > 0) and "presentation" in str(drawn["xlabel"])
    novelty = np.loadtxt(out, delimiter=",", skiprows=1, usecols=1)
    assert len(novelty) == N and np.isfinite(novelty).all()


def test_ordered_times_keep_the_time_axis(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import habsom.viz.figures as figures

    drawn: dict[str, object] = {}

    def record(path: Path, panels: object, *, x: object, xlabel: str, **_: object) -> None:
        drawn.update(x=np.asarray(x), xlabel=xlabel)
        Path(path).write_bytes(b"png")

    monkeypatch.setattr(figures, "plot_novelty", record)
    _score(_csv(tmp_path / "c.csv", CLEAN), tmp_path / "o.csv", "--plot", str(tmp_path / "p.png"))
    assert drawn["xlabel"] == "time (s)"
    assert np.allclose(drawn["x"], 0.1 * np.arange(N))  # type: ignore[arg-type]
    log = _csv(tmp_path / "n.csv", BROKEN["non-finite"])  # filled: the axis stays
    _score(log, tmp_path / "o.csv", "--plot", str(tmp_path / "p.png"))
    x = drawn["x"]
    assert drawn["xlabel"] == "time (s)" and isinstance(x, np.ndarray)
    assert np.isfinite(x).all() and x[5] == x[6] == x[4]
