"""The library's scoring pipeline: a picklable configuration, the same numbers as the CLI."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter, ranges_to_inputs
from habsom.cli.app import app
from habsom.io import ScanLog
from habsom.pipeline import ScoreConfig, score_log, write_outputs

ROOT = Path(__file__).resolve().parents[2]
UCI = ROOT / "data/uci-wall-following/sensor_readings_24.data"


def test_config_pickles_and_refuses_bad_options(tmp_path: Path) -> None:
    c = ScoreConfig(topics=("/a", "/b"), every_m=0.1, out=tmp_path / "x.csv", tau_recover=5.0)
    assert pickle.loads(pickle.dumps(c)) == c
    with pytest.raises(ValueError, match="time_base"):
        ScoreConfig(time_base="hour")
    with pytest.raises(ValueError, match=r"\.csv or a \.mcap"):
        ScoreConfig(out=tmp_path / "x.txt")


def test_score_log_equals_cli_and_library(tmp_path: Path) -> None:
    config = ScoreConfig(
        ring=16, time_base="second", rate=9.0, tau_recover=300.0, out=tmp_path / "lib.csv"
    )
    lines: list[str] = []
    result = score_log(UCI, config, report=lines.append)
    assert "tau_recover=2700" in " ".join(lines) and any("UCI" in ln for ln in lines)
    write_outputs(result, config)
    cli = tmp_path / "cli.csv"
    args = ["score", str(UCI), "--out", str(cli), "--ring", "16", "--time-base", "second"]
    res = CliRunner().invoke(app, [*args, "--rate", "9", "--tau-recover", "300"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "lib.csv").read_bytes() == cli.read_bytes()
    assert result.novelty.min() < 0.5 and len(result.novelty) == result.n_scans == 5456


def test_score_log_of_a_scanlog_is_the_filter_run() -> None:
    R = np.random.default_rng(3).uniform(0.2, 5.0, (50, 16))
    result = score_log(ScanLog(R, "ranges"), ScoreConfig(seed=4, forget=False))
    want = NoveltyFilter(16, seed=4).process(ranges_to_inputs(R), forget=False)
    np.testing.assert_array_equal(result.novelty, want)


def test_dimension_mismatch_names_the_file(tmp_path: Path) -> None:
    state = tmp_path / "f.npz"
    NoveltyFilter(8).save(state)
    with pytest.raises(ValueError, match=r"sensor_readings_24\.data: scans have 24 values"):
        score_log(UCI, ScoreConfig(state=state))
