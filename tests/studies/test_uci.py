"""The real-data result on the UCI wall-following robot, as claimed in the README."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.datasets import DATASETS, dataset_path
from habsom.io import read_log
from habsom.io.prepare import to_inputs
from habsom.studies.uci import lap_means, run_conditions

UCI = dataset_path("uci-24")


def test_uci_reader() -> None:
    log = read_log(UCI)
    assert log.values.shape == (5456, 24) and log.kind == "ranges"
    assert len(log.labels["label"]) == 5456 and log.stamp_ns is not None


def test_laps_habituate_over_20_seeds() -> None:
    X = to_inputs(read_log(UCI), max_range=4.0)
    runs = run_conditions(X, 20, rate=9.0, tau_recover=300.0, time_base="second")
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
    assert data["command"] == f"habsom uci --data {UCI} --out {tmp_path} --seeds 2"
    assert "24 sensors, 9 Hz" in (tmp_path / "table.md").read_text()


def test_uci_runs_anywhere_on_the_shipped_data(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, ["uci", "--seeds", "1", "--out", "u"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "u/results.json").read_text())
    assert data["scans"] == 5456 and data["command"] == "habsom uci --out u --seeds 1"
    # the result table is the command's stdout, whole lines, Markdown intact at any width
    table = [ln for ln in res.stdout.splitlines() if ln.startswith("|")]
    assert len(table) == 6 and all(ln.endswith("|") and ln.count("|") == 6 for ln in table)


def test_uci_4_sensor_file_reports_4_sensors(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app, ["uci", "--data", str(dataset_path("uci-4")), "--out", str(tmp_path), "--seeds", "1"]
    )
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "results.json").read_text())["sensors"] == 4
    assert "4 sensors" in (tmp_path / "table.md").read_text()


def test_shipped_data_carries_its_licence() -> None:
    for d in DATASETS.values():
        assert d.path.is_file() and d.path.stat().st_size > 100_000
        assert "CC BY 4.0" in d.licence_path.read_text() or "Attribution 4.0" in (
            d.licence_path.read_text()
        )
