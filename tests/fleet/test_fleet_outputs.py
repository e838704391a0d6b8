"""A fleet's outputs are never its inputs, and one log's ``--out`` is a file: a folder or a
device is refused with a message that says what to pass."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.fleet import read_index
from habsom.fleet.index import FleetError
from habsom.fleet.run import expand_paths

runner = CliRunner()


@pytest.mark.slow  # two fleet runs, each drawing its report: about 8 s
def test_a_glob_that_matches_the_out_folder_never_scores_its_results(
    tmp_path: Path, logs: list[Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    for log in logs[2:]:
        log.unlink()
    for _ in range(2):  # the second run sees out/*.csv under the glob
        r = runner.invoke(app, ["score", "**/*.csv", "--out", "out", "--workers", "1"])
        assert r.exit_code == 0, r.output
        assert "0 failed" in r.output, r.output
    assert "(0 scored now)" in r.output
    idx = read_index(tmp_path / "out")
    assert sorted(e.log for e in idx.logs) == sorted(str(p.relative_to(tmp_path)) for p in logs[:2])


def test_expand_paths_leaves_out_the_excluded_folder(tmp_path: Path) -> None:
    (tmp_path / "out").mkdir()
    (tmp_path / "a.csv").write_text("x\n1\n")
    (tmp_path / "out" / "r.csv").write_text("x\n1\n")
    (tmp_path / "link").symlink_to(tmp_path / "out")
    spec = str(tmp_path / "**" / "*.csv")
    assert len(expand_paths([spec])) == 3
    assert expand_paths([spec], exclude=tmp_path / "out") == [str(tmp_path / "a.csv")]
    with pytest.raises(FleetError, match="outside the out folder"):
        expand_paths([str(tmp_path / "out" / "*.csv")], exclude=tmp_path / "link")
    listing = tmp_path / "list.txt"
    listing.write_text("**/*.csv\n")
    assert expand_paths([f"@{listing}"], exclude=tmp_path / "out") == [str(tmp_path / "a.csv")]


def test_one_log_and_a_folder_out_is_refused_saying_pass_a_file(
    tmp_path: Path, logs: list[Path]
) -> None:
    out = tmp_path / "results"
    out.mkdir()
    (out / "kept.txt").write_bytes(b"old")
    r = runner.invoke(app, ["score", str(logs[0]), "--out", str(out)])
    assert r.exit_code == 2, r.output
    text = " ".join(r.output.split())
    assert "is a folder: one log is scored into a file (OUT.csv or OUT.mcap)" in text
    assert os.listdir(out) == ["kept.txt"] and (out / "kept.txt").read_bytes() == b"old"


@pytest.mark.parametrize("out", ["/dev/null", "results"])
def test_one_log_and_an_out_without_suffix_is_not_a_fleet(
    tmp_path: Path, logs: list[Path], out: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["score", str(logs[0]), "--out", out])
    assert r.exit_code == 2, r.output
    text = " ".join(r.output.split())
    assert "many logs need a folder" not in text and "Traceback" not in text
    assert ("a device, not a regular file" if out == "/dev/null" else "write a .csv") in text
    assert not (tmp_path / "results").exists()
