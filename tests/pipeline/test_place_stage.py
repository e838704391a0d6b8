"""Novelty at this place in ``habsom score`` and ``habsom live``: the place stage of a run."""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.core.place_novelty import PlaceFallbackWarning, PlaceNovelty
from habsom.io.csv import read_csv
from habsom.io.stream import Scan
from habsom.models.registry import make_model
from habsom.pipeline import ScoreConfig, StreamScorer, score_log
from habsom.pipeline.place import PLACE_COLUMNS, PlaceOptions
from habsom.preprocessing import ranges_to_inputs
from habsom.sinks.base import COLUMNS
from habsom.state import load_place, load_state

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
N = 120


def _route(n: int = N, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Ranges of two passes of a 6 m corridor with a door half way (rows in order), and the
    pose of each scan (x, y, distance_m)."""
    rng = np.random.default_rng(seed)
    along = np.tile(np.linspace(0.1, 6.0, n // 2), 2)
    r = 1.0 + 0.02 * rng.standard_normal((n, 16))
    r[np.abs(along - 3.0) < 0.4, 4:8] = 2.5  # the door, open on both passes
    r[n // 2 :][np.abs(along[n // 2 :] - 4.5) < 0.3, 12:14] = 0.4  # a box on the second
    return r, np.column_stack([along, np.zeros(n), along])


def _log(path: Path, *, odometry: str = "distance", rows: slice = slice(None)) -> np.ndarray:
    r, pose = _route()
    r, pose = r[rows], pose[rows]
    head = [f"sonar_{i}" for i in range(16)]
    extra = {"distance": ["distance_m"], "pose": ["x_m", "y_m"], "none": []}[odometry]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", *extra, *head])
        for i in range(len(r)):
            cells = {"distance": [pose[i, 2]], "pose": [pose[i, 0], pose[i, 1]], "none": []}
            w.writerow([0.1 * i, *cells[odometry], *r[i].tolist()])
    return r


def _ok(*args: str) -> str:
    res = runner.invoke(app, list(args))
    assert res.exit_code == 0, res.output
    return res.output


def test_place_off_writes_todays_bytes_and_columns(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    _log(log)
    _ok("score", str(log), "--out", str(tmp_path / "a.csv"), "--save", str(tmp_path / "a.npz"))
    _ok("score", str(log), "--out", str(tmp_path / "b.csv"), "--place", "off")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert read_csv(tmp_path / "a.csv").names == [c for c in COLUMNS if c not in PLACE_COLUMNS]
    assert load_place(tmp_path / "a.npz") is None  # a plain state file
    assert ScoreConfig().places == PlaceOptions()


def test_score_with_place_is_the_library_readout_and_saves_the_memory(tmp_path: Path) -> None:
    log, out, saved = tmp_path / "log.csv", tmp_path / "p.csv", tmp_path / "p.npz"
    r = _log(log)
    _ok("score", str(log), "--out", str(out), "--place", "distance", "--save", str(saved))
    t = read_csv(out)
    assert t.names == list(COLUMNS)
    pn = PlaceNovelty(make_model("som", 16, seed=0), kind="distance")
    want = pn.trace(ranges_to_inputs(r, 4.0), _route()[1][:, 2])
    assert want.place is not None
    np.testing.assert_array_equal(t.column("novelty"), want.novelty)
    np.testing.assert_array_equal(t.column("scan_novelty"), want.scan)
    np.testing.assert_array_equal(t.column("place_novelty"), want.place.smoothed)
    np.testing.assert_array_equal(t.column("novel"), (want.novelty >= 0.5).astype(float))
    assert not np.array_equal(want.novelty, want.scan)  # the place changed the readout
    memory = load_place(saved)
    assert memory is not None and memory.n_places == pn.memory.n_places > 0
    assert load_state(saved).n_learned == N  # the model beside it, as a plain state


def test_resuming_from_the_state_equals_one_run(tmp_path: Path) -> None:
    whole, first, second = (tmp_path / f"{n}.csv" for n in ("whole", "first", "second"))
    _log(whole)
    _log(first, rows=slice(0, N // 2 + 7))  # the calibration and the first pass
    _log(second, rows=slice(N // 2 + 7, None))
    flags = ["--place", "distance", "--model", "gwr", "--novelty", "range"]
    _ok("score", str(whole), "--out", str(tmp_path / "w.csv"), *flags)
    state = tmp_path / "s.npz"
    _ok("score", str(first), "--out", str(tmp_path / "1.csv"), "--save", str(state), *flags)
    resumed = ["--state", str(state), "--place", "distance"]
    _ok("score", str(second), "--out", str(tmp_path / "2.csv"), *resumed)
    w = read_csv(tmp_path / "w.csv")
    parts = [read_csv(tmp_path / f"{k}.csv") for k in ("1", "2")]
    for name in ("novelty", "place_novelty", "winner"):
        np.testing.assert_array_equal(
            w.column(name), np.concatenate([p.column(name) for p in parts])
        )


def test_a_log_without_odometry_warns_and_keeps_the_scan_readout(tmp_path: Path) -> None:
    _ok("score", str(BAG), "--out", str(tmp_path / "off.csv"))
    said = _ok("score", str(BAG), "--out", str(tmp_path / "on.csv"), "--place", "distance")
    assert "warning: place=distance: the log has no odometry" in " ".join(said.split())
    off, on = read_csv(tmp_path / "off.csv"), read_csv(tmp_path / "on.csv")
    np.testing.assert_array_equal(on.column("novelty"), off.column("novelty"))
    np.testing.assert_array_equal(on.column("scan_novelty"), off.column("novelty"))
    assert np.isnan(on.column("place_novelty")).all()


def test_pose_needs_positions_and_says_so(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    _log(log, odometry="distance")
    said = _ok("score", str(log), "--out", str(tmp_path / "p.csv"), "--place", "pose")
    assert "no odometry positions" in " ".join(said.split())


@pytest.mark.parametrize("kind", ["distance", "pose"])
def test_live_writes_the_rows_score_writes(tmp_path: Path, kind: str) -> None:
    log = tmp_path / "log.csv"
    _log(log, odometry="pose")
    opts = ["--place", kind, "--every-m", "0.15", "--threshold", "0.4"]
    _ok("score", str(log), "--out", str(tmp_path / "s.csv"), *opts)
    _ok("live", str(log), "--fast", "--out", str(tmp_path / "l.csv"), *opts)
    s, live = read_csv(tmp_path / "s.csv"), read_csv(tmp_path / "l.csv")
    for name in ("novelty", "novel", "winner", "scan_novelty", "place_novelty"):
        np.testing.assert_array_equal(live.column(name), s.column(name))
    assert (s.column("place_novelty") < 1).any()  # the second pass knows the places


def test_a_stream_equals_the_whole_log_and_warns_once_without_odometry() -> None:
    r, pose = _route()
    from habsom.io.log import ScanLog

    config = ScoreConfig(place="pose", place_tolerance=0.3)
    whole = score_log(ScanLog(r, "ranges", xy=pose[:, :2]), config)
    scorer = StreamScorer(make_model("som", 16, seed=0), config)
    got = [scorer.feed(Scan(r[i], xy=(pose[i, 0], pose[i, 1]))) for i in range(N)]
    np.testing.assert_array_equal([g.novelty for g in got if g], whole.novelty)
    np.testing.assert_array_equal([g.place_novelty for g in got if g], whole.place_novelty)
    bare = StreamScorer(make_model("som", 16, seed=0), config)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        out = [bare.feed(Scan(r[i])) for i in range(3)]
    assert [type(w.message) for w in seen] == [PlaceFallbackWarning]
    assert all(o is not None and math.isnan(o.place_novelty or 0.0) for o in out)


@pytest.mark.parametrize(
    ("flags", "names"),
    [
        (["--place-tolerance", "wide"], "--place-tolerance"),
        (["--place-param", "kind=pose"], "--place-param"),
        (["--place-param", "budget=0"], "--place-param"),
        (["--place-combine", "sum"], "--place-combine"),
    ],
)
def test_bad_place_options_are_refused_by_name(
    tmp_path: Path, flags: list[str], names: str
) -> None:
    log = tmp_path / "log.csv"
    _log(log)
    res = runner.invoke(
        app, ["score", str(log), "--out", str(tmp_path / "x.csv"), "--place", "distance", *flags]
    )
    assert res.exit_code == 2, res.output
    assert names in res.output
    assert not (tmp_path / "x.csv").exists()


def test_a_run_without_place_says_it_leaves_a_saved_place_memory_out(tmp_path: Path) -> None:
    log, state = tmp_path / "log.csv", tmp_path / "s.npz"
    _log(log)
    _ok("score", str(log), "--save", str(state), "--place", "distance")
    said = _ok("score", str(log), "--state", str(state), "--out", str(tmp_path / "x.csv"))
    assert "holds a place memory; without place it is not read" in " ".join(said.split())
    assert read_csv(tmp_path / "x.csv").names == [c for c in COLUMNS if c not in PLACE_COLUMNS]


def test_a_state_of_other_keys_is_refused(tmp_path: Path) -> None:
    log, state = tmp_path / "log.csv", tmp_path / "s.npz"
    _log(log, odometry="pose")
    _ok("score", str(log), "--save", str(state), "--place", "distance")
    res = runner.invoke(
        app, ["score", str(log), "--save", str(state), "--state", str(state), "--place", "pose"]
    )
    assert res.exit_code != 0
    assert "holds a place memory of distance keys" in res.output


def test_place_with_delayed_learning_resumes_as_one_run(tmp_path: Path) -> None:
    """A delayed model's place memory is sized by the model it wraps, and a run cut in two
    (the second from the first's state) writes the rows of one run."""
    _log(tmp_path / "all.csv")
    _log(tmp_path / "a.csv", rows=slice(0, N // 2))
    _log(tmp_path / "b.csv", rows=slice(N // 2, None))
    opts = ["--place", "distance", "--delay", "5"]
    _ok("score", str(tmp_path / "all.csv"), "--out", str(tmp_path / "one.csv"), *opts)
    _ok("score", str(tmp_path / "a.csv"), "--out", str(tmp_path / "p1.csv"), *opts,
        "--save", str(tmp_path / "s.npz"))  # fmt: skip
    _ok("score", str(tmp_path / "b.csv"), "--out", str(tmp_path / "p2.csv"), *opts,
        "--state", str(tmp_path / "s.npz"))  # fmt: skip

    def rows(name: str) -> list[str]:  # each log's clock starts at 0: time_s left out
        return [line.split(",", 1)[1] for line in (tmp_path / name).read_text().splitlines()]

    one, parts = rows("one.csv"), rows("p1.csv") + rows("p2.csv")[1:]
    assert "place_novelty" in one[0]
    assert parts == one
