"""A fleet scored against one frozen reference state: logs ranked against it, and the logs
that mostly saw nothing within the range threshold named."""

from __future__ import annotations

from pathlib import Path

import msgspec
import numpy as np
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.fleet import read_index, score_many
from habsom.fleet.report import FleetReport, write_report
from habsom.io import write_csv
from habsom.pipeline import ScoreConfig, score_log


def room(path: Path, base: np.ndarray, seed: int, n: int = 80, far: float = 0.0) -> Path:
    """A CSV log of ``n`` scans about the ranges ``base``; its first ``far`` share of scans
    see nothing within 4 m."""
    rng = np.random.default_rng(seed)
    r = np.clip(base + rng.normal(0, 0.05, (n, 16)), 0.05, 3.9)
    r[: int(far * n)] = 7.0
    write_csv(path, {"time_s": np.arange(n) * 0.1, **{f"range_{i}": r[:, i] for i in range(16)}})
    return path


def test_frozen_fleet_ranks_logs_against_the_reference(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    home, away = rng.uniform(0.5, 3.5, 16), rng.uniform(0.5, 3.5, 16)
    logs = tmp_path / "logs"
    logs.mkdir()
    learnt = room(logs / "learnt.csv", home, 0)
    again = room(logs / "home_again.csv", home, 1)
    other = room(logs / "other.csv", away, 2)
    outdoor = room(logs / "yard.csv", away, 3, far=0.6)
    ref = tmp_path / "ref.npz"
    score_log(learnt, ScoreConfig(novelty="mismatch")).model.save(ref)
    out = tmp_path / "fleet"
    config = ScoreConfig(state=ref, learn=False)
    run = score_many([other, learnt, outdoor, again], config, out_dir=out)
    assert run.index.mode == "frozen" and run.index.reference == str(ref)
    by_log = {Path(e.log).name: e for e in run.index.logs}
    assert by_log["yard.csv"].out_of_range == 0.6
    assert by_log["other.csv"].out_of_range == 0.0
    md = write_report(out)
    report = msgspec.json.decode((out / "fleet.json").read_bytes(), type=FleetReport)
    assert report.reference == str(ref) and report.mode == "frozen"
    text = md.read_text()
    table = text[text.index("## Novelty per log") :]
    order = [line.split("`")[1] for line in table.splitlines() if line.startswith("| `")]
    means = {Path(p.log).name: p.mean_novelty or 0.0 for p in report.per_log}
    far = {Path(p.log).name: p.mean_distance or 0.0 for p in report.per_log}
    ranked = sorted(means, key=lambda k: (-round(means[k], 3), -far[k]))
    assert [Path(log).name for log in order] == ranked
    assert means["learnt.csv"] < means["home_again.csv"] < means["other.csv"]
    assert Path(order[-1]).name == "learnt.csv"
    warned = [line for line in text.splitlines() if "every input 0" in line and "%" in line]
    assert len(warned) == 1 and "yard.csv: 60%" in warned[0]


def test_frozen_ties_ranked_by_distance(tmp_path: Path) -> None:
    """Logs whose mean novelty is the same to three decimals (a saturated mismatch) are
    ranked by their mean distance to the winners."""
    rng = np.random.default_rng(6)
    logs = tmp_path / "logs"
    logs.mkdir()
    learnt = room(logs / "learnt.csv", np.full(16, 3.8), 0)
    near = room(logs / "near.csv", rng.uniform(1.5, 2.0, 16), 1)
    nearer = room(logs / "nearer.csv", rng.uniform(0.1, 0.3, 16), 2)
    ref = tmp_path / "ref.npz"
    score_log(learnt, ScoreConfig(novelty="mismatch")).model.save(ref)
    out = tmp_path / "fleet"
    run = score_many([near, nearer], ScoreConfig(state=ref, learn=False), out_dir=out)
    e = {Path(x.log).name: x for x in run.index.logs}
    assert round(e["near.csv"].mean_novelty or 0, 3) == round(e["nearer.csv"].mean_novelty or 0, 3)
    assert (e["nearer.csv"].mean_distance or 0) > (e["near.csv"].mean_distance or 0)
    table = write_report(out).read_text().split("## Novelty per log")[1]
    assert table.index("nearer.csv") < table.index("near.csv")


def test_fleet_cli_warns_about_a_log_mostly_out_of_range(tmp_path: Path) -> None:
    base = np.random.default_rng(7).uniform(0.5, 3.5, 16)
    a = room(tmp_path / "a.csv", base, 0)
    yard = room(tmp_path / "yard.csv", base, 1, far=0.75)
    r = CliRunner().invoke(
        app, ["score", str(a), str(yard), "--out", str(tmp_path / "f"), "--workers", "1"]
    )
    assert r.exit_code == 0, r.output
    # the terminal folds long lines, inside a long path too: compare without any whitespace
    lines = ["".join(x.split()) for x in r.output.split("warning:")[1:]]
    expected = "".join(f"{yard}: 75% of its scans have every input 0".split())
    assert len(lines) == 1 and lines[0].startswith(expected), r.output
    idx = read_index(tmp_path / "f")
    assert idx.mode == "per-log learning" and idx.reference is None
