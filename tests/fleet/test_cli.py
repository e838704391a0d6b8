"""`habsom score` over many logs: globs, @lists, a folder of results, the index, the report."""

from __future__ import annotations

import json
from pathlib import Path

import msgspec
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.fleet import read_index
from habsom.fleet.report import FleetReport


def test_score_many_logs_cli(tmp_path: Path, logs: list[Path]) -> None:
    bad = tmp_path / "logs" / "broken.csv"
    bad.write_text("time_s,range_0\n0,1\n1\n")
    listing = tmp_path / "more.txt"
    listing.write_text("logs/broken.csv\n")
    out = tmp_path / "fleet"
    glob = str(tmp_path / "logs" / "robot0" / "*.csv")
    r = CliRunner().invoke(
        app,
        [
            "score",
            glob,
            str(logs[1]),
            f"@{listing}",
            "--out",
            str(out),
            "--workers",
            "2",
            "--top",
            "5",
        ],
    )
    assert r.exit_code == 0, r.output
    idx = read_index(out)
    assert idx.n_done == 13 and idx.n_failed == 1
    flat = r.output.replace("\n", "")
    assert "failed: " in flat and "broken.csv" in flat
    report = msgspec.json.decode((out / "fleet.json").read_bytes(), type=FleetReport)
    assert len(report.top) == 5 and report.logs_done == 13
    assert all(s.peak_novelty > report.threshold for s in report.top)
    excess = [s.excess for s in report.top]
    assert excess == sorted(excess, reverse=True)
    md = (out / "fleet.md").read_text()
    assert "Foxglove" in md and f"`{logs[0]}`" in md  # every log in the per-log table
    assert (out / "fleet.png").stat().st_size > 10_000
    # a rerun scores nothing again
    r2 = CliRunner().invoke(app, ["score", glob, str(logs[1]), "--out", str(out)])
    assert r2.exit_code == 0, r2.output
    assert "(0 scored now)" in r2.output.replace("\n", " ")
    assert json.loads((out / "index.json").read_text())["version"] == 1


def test_single_log_options_refused_for_many(tmp_path: Path, logs: list[Path]) -> None:
    r = CliRunner().invoke(
        app, ["score", str(logs[0]), str(logs[1]), "--out", str(tmp_path / "o"), "--save", "m.npz"]
    )
    assert r.exit_code != 0 and "--save" in r.output
    r = CliRunner().invoke(app, ["score", str(logs[0]), "--out", "o.csv", "--dask"])
    assert r.exit_code != 0 and "many logs" in r.output
