"""The real-data result on the UCI wall-following robot, as claimed in the README."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.cli.uci import lap_means, run_conditions
from habsom.io import read_log
from habsom.io.prepare import to_inputs

UCI = Path(__file__).resolve().parents[2] / "data/uci-wall-following/sensor_readings_24.data"


def test_uci_reader() -> None:
    log = read_log(UCI)
    assert log.values.shape == (5456, 24) and log.kind == "ranges"
    assert len(log.labels["label"]) == 5456 and log.stamp_ns is not None


def test_laps_habituate_over_20_seeds() -> None:
    X = to_inputs(read_log(UCI), max_range=4.0)
    runs = run_conditions(X, 20, rate=9.0, tau_recover_s=300.0)
    m = lap_means(runs["learn"])
    assert (m[:, 0] >= 1.5 * m[:, 1]).all()
    assert (m[:, 3] <= m[:, 1]).all()
    # forgetting at 100 presentations (11 s) forgets within a lap: lap 2 no lower than lap 1/1.2
    f = lap_means(runs["forget"]).mean(0)
    assert f[1] > f[0] / 1.2
    # the non-learning pass changes nothing, so it is the same on every lap
    t = lap_means(runs["test"]).mean(0)
    assert np.ptp(t) < 0.01


def test_uci_command_writes_results(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app, ["uci", "--data", str(UCI), "--out", str(tmp_path), "--seeds", "2"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["seeds"] == 2 and len(data["lap_means"]["learn"]) == 4
    assert (tmp_path / "novelty.png").stat().st_size > 10_000
