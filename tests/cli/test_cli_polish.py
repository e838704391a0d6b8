"""The command line as a newcomer reads it: version, help, choices, names, stdout/stderr."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import FilterParams, NoveltyFilter, ranges_to_inputs
from habsom.cli._options import DEFAULTS
from habsom.cli.app import app

runner = CliRunner()
COMMANDS = [
    ["curves"],
    ["datasets"],
    ["live"],
    ["reproduce"],
    ["score"],
    ["sim"],
    ["sim", "trial"],
    ["sim", "show"],
    ["uci"],
]


def test_version() -> None:
    from importlib.metadata import version

    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and r.stdout.strip() == f"habsom {version('habsom')}"


@pytest.mark.parametrize("cmd", COMMANDS, ids=" ".join)
def test_help_has_no_type_tags_and_fits_80_columns(cmd: list[str]) -> None:
    r = runner.invoke(app, [*cmd, "--help"], terminal_width=80, env={"COLUMNS": "80"})
    assert r.exit_code == 0, r.output
    assert "<bool>" not in r.output and "<list" not in r.output
    assert max(len(line) for line in r.output.splitlines()) <= 80


def test_help_defaults_come_from_the_library() -> None:
    text = runner.invoke(app, ["score", "--help"], terminal_width=200).output
    flat = " ".join(text.split())
    p = FilterParams()
    for name, value in (("tau_winner", p.tau_winner), ("tau_recover", p.tau_recover)):
        assert f"fresh: {value:g} presentations" in flat, name
    assert f"Map rows of a fresh filter. [default: {DEFAULTS['rows']}]" in flat
    assert f"[default: {p.eta:g}]" in flat
    assert re.search(r"--time-base\s+<presentation\|second\|metre>", text)


def _ranges(path: Path, seed: int = 0, n: int = 50) -> np.ndarray:
    R = np.random.default_rng(seed).uniform(0.2, 6.0, (n, 16)).round(3)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["distance_m", *(f"sonar_{i}" for i in range(16))])
        w.writerows(np.column_stack([np.arange(n) * 0.05, R]).tolist())
    return R


def _novelty(path: Path) -> np.ndarray:
    with path.open() as fh:
        return np.array([float(r["novelty"]) for r in csv.DictReader(fh)])


def test_map_and_filter_options_make_that_filter(tmp_path: Path) -> None:
    R = _ranges(tmp_path / "log.csv")
    args = ["score", str(tmp_path / "log.csv"), "--out", str(tmp_path / "n.csv")]
    opts = ["--rows", "4", "--cols", "6", "--eta", "0.5", "--radius", "2", "--alpha", "1.2"]
    r = runner.invoke(app, [*args, *opts, "--seed", "7", "--save", str(tmp_path / "f.npz")])
    assert r.exit_code == 0, r.output
    saved = NoveltyFilter.load(tmp_path / "f.npz")
    assert (saved.rows, saved.cols) == (4, 6)
    want = NoveltyFilter(16, 4, 6, seed=7, eta=0.5, radius=2, alpha=1.2).process(
        ranges_to_inputs(R, 4.0)
    )
    np.testing.assert_allclose(_novelty(tmp_path / "n.csv"), want, atol=1e-12)
    # a saved filter keeps its size: --rows with --state is refused in one line
    r = runner.invoke(app, [*args, "--state", str(tmp_path / "f.npz"), "--rows", "3"])
    assert r.exit_code == 2 and "keeps its map size" in r.output


def test_choices_are_checked(tmp_path: Path) -> None:
    _ranges(tmp_path / "log.csv")
    base = ["score", str(tmp_path / "log.csv"), "--out", str(tmp_path / "n.csv")]
    for bad in (["--format", "xls"], ["--time-base", "hour"]):
        r = runner.invoke(app, [*base, *bad])
        assert r.exit_code == 2 and "is not one of" in r.output, r.output
    r = runner.invoke(app, ["reproduce", "--variant", "nope"])
    assert r.exit_code == 2 and "per-metre" in r.output


def test_old_names_still_work_and_agree(tmp_path: Path) -> None:
    _ranges(tmp_path / "log.csv")
    outs = []
    for k, flags in enumerate(
        (["--every-m", "0.1", "--rate-hz", "2"], ["--every", "0.1", "--rate", "2"])
    ):
        o = tmp_path / f"n{k}.csv"
        r = runner.invoke(
            app,
            ["score", str(tmp_path / "log.csv"), "--out", str(o), *flags, "--time-base",
             "second", "--tau-recover", "30"],
        )  # fmt: skip
        assert r.exit_code == 0, r.output
        outs.append(o.read_text())
    assert outs[0] == outs[1] and len(outs[0].splitlines()) < 50  # one scan per 10 cm
    both = ["--every-m", "0.1", "--every", "0.2"]
    r = runner.invoke(app, ["score", str(tmp_path / "log.csv"), "--out", str(o), *both])
    assert r.exit_code == 2 and "not both" in r.output


def test_sim_trial_every_m_and_its_alias(tmp_path: Path) -> None:
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert (
        runner.invoke(app, ["sim", "trial", "A", "--out", str(a), "--every-m", "0.2"]).exit_code
        == 0
    )
    assert (
        runner.invoke(app, ["sim", "trial", "A", "--out", str(b), "--spacing-m", "0.2"]).exit_code
        == 0
    )
    assert a.read_text() == b.read_text() and len(a.read_text().splitlines()) == 51


def test_results_on_stdout_notes_on_stderr(tmp_path: Path) -> None:
    _ranges(tmp_path / "log.csv")
    r = runner.invoke(app, ["score", str(tmp_path / "log.csv"), "--out", str(tmp_path / "n.csv")])
    assert r.exit_code == 0
    assert r.stdout == "" and "scored 50 of 50 scans" in r.stderr
