"""`habsom datasets`: the shipped files, by name, from any folder."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from habsom.cli.app import app

runner = CliRunner()


def test_datasets_lists_and_prints_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    listing = runner.invoke(app, ["datasets"])
    assert listing.exit_code == 0 and "uci-24" in listing.stdout and "CC BY 4.0" in listing.stdout
    one = runner.invoke(app, ["datasets", "uci-24"])
    path = Path(one.stdout.strip())
    assert one.exit_code == 0 and path.is_absolute() and path.is_file()
    assert runner.invoke(app, ["datasets", "nope"]).exit_code == 2
