"""The outputs say "novel": one set of columns for ``habsom score`` and ``habsom live``, the
plot's threshold and novel scans, and ``--out`` optional beside another output."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.io import read_csv
from habsom.models.registry import make_model
from habsom.pipeline.place import PLACE_COLUMNS
from habsom.preprocessing import ranges_to_inputs
from habsom.sinks.base import COLUMNS, Block, Schema
from habsom.sinks.csv import CsvSink

runner = CliRunner()
N = 60


def _log(path: Path, *, xy: bool = False, seed: int = 3) -> tuple[Path, np.ndarray]:
    """A CSV log of ``N`` scans of 16 ranges at 10 Hz (with a pose: odometry)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.3, 3.5, size=(N, 16))
    r[N // 2 :, :4] = 0.4  # something near in front, half way
    names = ["time_s", *(["x_m", "y_m"] if xy else []), *(f"range_{j}" for j in range(16))]
    cols = [0.1 * np.arange(N)]
    if xy:
        cols += [0.05 * np.arange(N), np.zeros(N)]
    table = np.column_stack([*cols, r])
    body = "\n".join(",".join(repr(float(v)) for v in row) for row in table)
    path.write_text(",".join(names) + "\n" + body + "\n")
    return path, r


def _ok(*args: str) -> str:
    res = runner.invoke(app, list(args))
    assert res.exit_code == 0, res.output
    return res.output


@pytest.mark.parametrize(
    ("model", "readout"), [("som", "efficacy"), ("som", "combined"), ("gwr", "mismatch")]
)
def test_score_and_live_write_the_same_columns_byte_for_byte(
    tmp_path: Path, model: str, readout: str
) -> None:
    log, _ = _log(tmp_path / "log.csv")
    opts = ["--model", model, "--novelty", readout, "--threshold", "0.4"]
    _ok("score", str(log), "--out", str(tmp_path / "s.csv"), *opts)
    _ok("live", str(log), "--fast", "--out", str(tmp_path / "l.csv"), *opts)
    table = (tmp_path / "s.csv").read_bytes()
    assert table == (tmp_path / "l.csv").read_bytes()
    names = table.splitlines()[0].decode().split(",")
    assert names == [c for c in COLUMNS if c not in ("distance_m", *PLACE_COLUMNS)]


@pytest.mark.parametrize("readout", ["efficacy", "mismatch", "combined"])
def test_the_columns_are_the_models_numbers_and_novel_is_at_or_above_the_threshold(
    tmp_path: Path, readout: str
) -> None:
    log, r = _log(tmp_path / "log.csv", xy=True)
    out = tmp_path / "s.csv"
    _ok("score", str(log), "--out", str(out), "--novelty", readout, "--threshold", "0.3")
    t = read_csv(out)
    assert t.names == [c for c in COLUMNS if c not in PLACE_COLUMNS]  # odometry, place off
    want = make_model("som", 16, seed=0, novelty=readout).trace(ranges_to_inputs(r, 4.0))
    np.testing.assert_array_equal(t.column("novelty"), want.novelty)
    np.testing.assert_array_equal(t.column("novel"), (want.novelty >= 0.3).astype(float))
    np.testing.assert_array_equal(t.column("winner"), want.winners)
    np.testing.assert_array_equal(t.column("winner_distance"), want.distance)
    np.testing.assert_array_equal(t.column("efficacy"), want.efficacy)
    if readout == "efficacy":  # the paper's readout: the novelty is the efficacy
        np.testing.assert_array_equal(t.column("novelty"), t.column("efficacy"))
        assert 0 < t.column("novel").sum() < N  # the threshold splits this log


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0, 1, allow_nan=False), min_size=1, max_size=30),
    st.floats(0, 1, allow_nan=False),
)
def test_novel_is_novelty_at_or_above_the_threshold(novelty: list[float], t: float) -> None:
    v = np.array(novelty)
    b = Block(v, np.zeros(len(v), np.int64), np.zeros((len(v), 1)))
    cols = b.columns(["novelty", "novel", "winner_distance", "efficacy"], t)
    np.testing.assert_array_equal(cols["novel"], (v >= t).astype(np.int64))
    assert np.isnan(cols["winner_distance"]).all() and np.isnan(cols["efficacy"]).all()


def test_a_live_file_writes_nan_for_parts_a_model_does_not_report(tmp_path: Path) -> None:
    from habsom.pipeline.record import Scored

    sink = CsvSink(tmp_path / "l.csv", live=True)
    sink.open(Schema())
    sink.write(Block.of(Scored(0.75, 2, np.zeros(3), 0, None, None, novel=True)))
    sink.close()
    lines = (tmp_path / "l.csv").read_text().splitlines()
    assert lines == [",".join(Schema().columns()), "0.0,0.75,1,2,nan,nan"]


def test_with_no_output_at_all_the_error_names_the_options(tmp_path: Path) -> None:
    log, _ = _log(tmp_path / "log.csv")
    res = runner.invoke(app, ["score", str(log)])
    assert res.exit_code == 2
    line = " ".join(res.output.split())
    assert "nothing to write" in line
    assert all(flag in line for flag in ("--out", "--plot", "--save"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]
    res = runner.invoke(app, ["score", str(log), str(log)])  # many logs: a folder to name
    assert res.exit_code == 2 and "--out DIR" in res.output


def _fake_png(monkeypatch: pytest.MonkeyPatch, seen: dict[str, Any] | None = None) -> None:
    """Figures are drawn but not rendered (fast); ``seen`` gets what the plot shows."""
    import habsom.viz.figures as figures

    def keep(fig: Any, path: Path, **_: Any) -> None:
        if seen is not None:
            ax = fig.axes[0]
            seen.update(
                title=fig._suptitle.get_text(),
                xlabel=ax.get_xlabel(),
                ylabel=ax.get_ylabel(),
                lines={ln.get_label(): (ln.get_xdata(), ln.get_ydata()) for ln in ax.lines},
            )
        Path(path).write_bytes(b"png")
        figures.pyplot().close(fig)

    monkeypatch.setattr(figures, "save_figure", keep)


def test_out_is_optional_beside_a_plot_or_a_saved_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fake_png(monkeypatch)
    log, _ = _log(tmp_path / "log.csv")
    said = _ok("score", str(log), "--plot", str(tmp_path / "p.png"))
    assert (tmp_path / "p.png").read_bytes() == b"png"
    assert f"scored {N} of {N} scans; plot" in " ".join(said.split())
    _ok("score", str(log), "--save", str(tmp_path / "m.npz"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "m.npz", "p.png"]


def test_the_plot_draws_the_threshold_marks_novel_scans_and_names_model_and_readout(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: dict[str, Any] = {}
    _fake_png(monkeypatch, seen)
    log, _ = _log(tmp_path / "log.csv")
    out = tmp_path / "s.csv"
    args = ["--out", str(out), "--plot", str(tmp_path / "p.png"), "--threshold", "0.45"]
    _ok("score", str(log), *args, "--model", "gwr", "--novelty", "combined")
    t = read_csv(out)
    novel = t.column("novel").astype(bool)
    assert "gwr model" in seen["title"] and "combined readout" in seen["title"]
    assert "log.csv" in seen["title"]
    assert seen["xlabel"] == "time (s)" and seen["ylabel"] == "novelty"
    lines = seen["lines"]
    threshold = next(v for k, v in lines.items() if k.startswith("threshold"))
    assert np.all(np.asarray(threshold[1]) == 0.45)
    marked = next(v for k, v in lines.items() if k.startswith("novel:"))
    np.testing.assert_array_equal(marked[1], t.column("novelty")[novel])
    np.testing.assert_allclose(marked[0], t.column("time_s")[novel] - t.column("time_s")[0])
    assert f"novel: {novel.sum()} of {N}" in next(k for k in lines if k.startswith("novel:"))


@pytest.mark.parametrize(
    "old",
    [
        "time_s,distance_m,novelty,winner,winner_distance\n0.0,0.0,1.0,3,0.5\n0.1,0.1,0.2,3,0.1\n",
        "time_s,novelty,winner,novel\n0.0,1.0,3,1\n0.1,0.2,3,0\n",
    ],
)
def test_tables_written_before_the_new_columns_are_still_read(tmp_path: Path, old: str) -> None:
    from habsom.fleet.report import _read
    from habsom.live.view.frames import output_frames

    path = tmp_path / "old.csv"
    path.write_text(old)
    assert _read(path)["novelty"].tolist() == [1.0, 0.2]
    assert [f["novelty"] for f in output_frames(path)] == [1.0, 0.2]
