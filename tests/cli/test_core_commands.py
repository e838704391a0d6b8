"""The core commands as a user meets them: `habsom curves`, `habsom score` with state files."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from habsom import NoveltyFilter
from habsom.cli.app import app

runner = CliRunner()


def test_curves_writes_png(tmp_path: Path) -> None:
    out = tmp_path / "fig1.png"
    result = runner.invoke(app, ["curves", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_curves_refuses_bad_tau(tmp_path: Path) -> None:
    result = runner.invoke(app, ["curves", "--out", str(tmp_path / "f.png"), "--tau", "0.5"])
    assert result.exit_code == 2
    assert "--tau 0.5 is below --alpha 1.05" in result.output  # the library's tau=, alpha=
    assert "Traceback" not in result.output


def write_ranges(path: Path, R: np.ndarray) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"sonar_{i}" for i in range(R.shape[1])])
        w.writerows(R.tolist())


def read_novelty(path: Path) -> np.ndarray:
    with path.open() as fh:
        return np.array([float(r["novelty"]) for r in csv.DictReader(fh)])


def test_score_save_resume_equals_library(tmp_path: Path) -> None:
    R = np.random.default_rng(3).uniform(0.2, 6.0, (60, 16))
    write_ranges(tmp_path / "a.csv", R[:30])
    write_ranges(tmp_path / "b.csv", R[30:])
    s = tmp_path / "f.npz"
    args = ["--ranges", "--no-forget", "--seed", "4"]
    r1 = runner.invoke(
        app,
        [
            "score",
            str(tmp_path / "a.csv"),
            "--out",
            str(tmp_path / "o1.csv"),
            "--save",
            str(s),
            *args,
        ],
    )
    assert r1.exit_code == 0, r1.output
    r2 = runner.invoke(
        app,
        [
            "score",
            str(tmp_path / "b.csv"),
            "--out",
            str(tmp_path / "o2.csv"),
            "--state",
            str(s),
            "--save",
            str(s),
            *args,
        ],
    )
    assert r2.exit_code == 0, r2.output
    got = np.concatenate([read_novelty(tmp_path / "o1.csv"), read_novelty(tmp_path / "o2.csv")])
    from habsom import ranges_to_inputs

    f = NoveltyFilter(16, seed=4)
    want = f.process(ranges_to_inputs(R), forget=False)
    assert np.array_equal(got, want)
    assert np.array_equal(NoveltyFilter.load(s).weights, f.weights)


def test_score_refuses_corrupt_state_without_traceback(tmp_path: Path) -> None:
    write_ranges(tmp_path / "a.csv", np.ones((3, 16)))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    r = runner.invoke(
        app,
        ["score", str(tmp_path / "a.csv"), "--out", str(tmp_path / "o.csv"), "--state", str(bad)],
    )
    assert r.exit_code != 0
    assert "bad.npz" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o.csv").exists()


def test_score_checks_every_output_before_writing_any(tmp_path: Path) -> None:
    write_ranges(tmp_path / "a.csv", np.ones((3, 16)))
    out = tmp_path / "o.csv"
    r = runner.invoke(
        app,
        [
            "score",
            str(tmp_path / "a.csv"),
            "--out",
            str(out),
            "--save",
            str(tmp_path / "x" / "f.npz"),
        ],
    )
    assert r.exit_code == 2
    assert "cannot write" in r.output and "f.npz" in r.output and "Traceback" not in r.output
    assert not out.exists()
