"""``habsom sim trial`` and ``habsom sim show``, called through typer's test runner."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.io.csv import read_csv

runner = CliRunner()


def test_sim_trial_writes_the_documented_columns(tmp_path: Path) -> None:
    out = tmp_path / "trial.csv"
    res = runner.invoke(app, ["sim", "trial", "A*", "--seed", "4", "--out", str(out)])
    assert res.exit_code == 0, res.output
    t = read_csv(out)
    sonars = [f"sonar_{i}" for i in range(16)]
    assert t.names == ["distance_m", "x_m", "y_m", "heading_rad", *sonars]
    assert list(t.labels) == ["features", "environment"]
    assert set(t.labels["environment"]) == {"A*"}
    assert len(t.data) == 100
    assert any("door_2" in cell.split(";") for cell in t.labels["features"])


def test_sim_show_writes_a_png(tmp_path: Path) -> None:
    csv = tmp_path / "t.csv"
    assert runner.invoke(app, ["sim", "trial", "B", "--out", str(csv)]).exit_code == 0
    png = tmp_path / "b.png"
    res = runner.invoke(app, ["sim", "show", "B", "--out", str(png), "--trial", str(csv)])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_input_gives_one_line_and_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    for args in (
        ["sim", "trial", "Z", "--out", str(tmp_path / "x.csv")],
        ["sim", "trial", str(bad), "--out", str(tmp_path / "x.csv")],
        ["sim", "trial", "A", "--length-m", "-1", "--out", str(tmp_path / "x.csv")],
        ["sim", "show", "A", "--out", str(tmp_path / "x.png"), "--scan", "500"],
    ):
        res = runner.invoke(app, args)
        assert res.exit_code == 2, (args, res.output)
        assert "Traceback" not in res.output
        assert res.output.strip().startswith("error:") and len(res.output.strip().splitlines()) <= 2


def test_sim_show_warns_when_the_trial_is_from_another_environment(tmp_path: Path) -> None:
    csv = tmp_path / "trial.csv"
    assert runner.invoke(app, ["sim", "trial", "A", "--out", str(csv)]).exit_code == 0
    same = runner.invoke(
        app, ["sim", "show", "A", "--out", str(tmp_path / "a.png"), "--trial", str(csv)]
    )
    assert same.exit_code == 0 and "warning" not in same.output
    other = runner.invoke(
        app, ["sim", "show", "A*", "--out", str(tmp_path / "s.png"), "--trial", str(csv)]
    )
    assert other.exit_code == 0
    assert (
        "warning" in other.stderr and "recorded in 'A'" in other.stderr and "'A*'" in other.stderr
    )
