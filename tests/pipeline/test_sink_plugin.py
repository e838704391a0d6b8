"""A new output is one file: a sink in a package of its own, registered with one line, is
written by ``habsom score`` and ``habsom live`` with no edit anywhere else."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import sinks
from habsom.cli.app import app
from habsom.pipeline import ScoreConfig, score_log

ROOT = Path(__file__).resolve().parents[2]
UCI = ROOT / "data/uci-wall-following/sensor_readings_4.data"

TOY = '''
"""A toy sink: one JSON line per result (novelty and winner), written at the end."""

import json

from habsom.sinks import SinkBase, register


class JsonLines(SinkBase):
    def __init__(self, path):
        self.path, self.rows, self.closed = path, [], 0

    def write(self, block):
        for r in block.rows():
            self.rows.append({"novelty": r.novelty, "winner": r.winner, "novel": bool(r.novel)})

    def close(self, model=None):
        self.closed += 1
        self.path.write_text("".join(json.dumps(r) + "\\n" for r in self.rows))


def make(context):
    out = context.config.output.out
    return JsonLines(out) if out is not None and out.suffix == ".jsonl" else None


register("jsonl", make, suffix=".jsonl")
'''


@pytest.fixture
def toy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The toy package on the path and imported (registering itself); the registry is
    restored afterwards."""
    monkeypatch.setattr(sinks, "SINKS", dict(sinks.SINKS))
    monkeypatch.setattr(sinks, "SUFFIXES", dict(sinks.SUFFIXES))
    pkg = tmp_path / "toysink_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "toysink_pkg", raising=False)
    importlib.import_module("toysink_pkg")


def _rows(path: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_unregistered_suffix_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.csv or a \.mcap"):
        ScoreConfig(out=tmp_path / "x.jsonl")


@pytest.mark.usefixtures("toy")
def test_score_writes_a_registered_sink(tmp_path: Path) -> None:
    out = tmp_path / "n.jsonl"
    res = CliRunner().invoke(app, ["score", str(UCI), "--out", str(out)])
    assert res.exit_code == 0, res.output
    got = _rows(out)
    ref = score_log(UCI, ScoreConfig())
    assert [r["novelty"] for r in got] == ref.novelty.tolist()
    assert [r["winner"] for r in got] == ref.winners.tolist()
    assert [r["novel"] for r in got] == (ref.novelty >= 0.5).tolist()


@pytest.mark.usefixtures("toy")
def test_streamed_csv_log_writes_a_registered_sink_in_blocks(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    rng = np.random.default_rng(0)
    r = rng.uniform(0.2, 3.0, (50, 4))
    log.write_text(
        "time_s,range_0,range_1,range_2,range_3\n"
        + "".join(f"{i / 10},{','.join(map(str, row))}\n" for i, row in enumerate(r))
    )
    out = tmp_path / "n.jsonl"
    res = CliRunner().invoke(app, ["score", str(log), "--out", str(out), "--every-k", "3"])
    assert res.exit_code == 0, res.output
    ref = score_log(log, ScoreConfig(every_k=3))
    assert [x["novelty"] for x in _rows(out)] == ref.novelty.tolist()


@pytest.mark.usefixtures("toy")
def test_live_writes_a_registered_sink(tmp_path: Path) -> None:
    out = tmp_path / "live.jsonl"
    res = CliRunner().invoke(app, ["live", str(UCI), "--fast", "--out", str(out)])
    assert res.exit_code == 0, res.output
    ref = score_log(UCI, ScoreConfig())
    assert [x["novelty"] for x in _rows(out)] == pytest.approx(ref.novelty.tolist(), abs=1e-12)


def test_an_installed_package_registers_its_sink_by_entry_point(tmp_path: Path) -> None:
    """From the command line, in a fresh interpreter: the package is on the path with an
    entry point in ``habsom.sinks``, and nothing else names it."""
    site = tmp_path / "site"
    (site / "toysink_pkg").mkdir(parents=True)
    (site / "toysink_pkg" / "__init__.py").write_text(TOY)
    info = site / "toysink-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toysink\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[habsom.sinks]\njsonl = toysink_pkg\n")
    out = tmp_path / "n.jsonl"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT / "src")]))
    cli = [sys.executable, "-c", "from habsom.cli import main; main()"]
    run = subprocess.run(
        [*cli, "score", str(UCI), "--out", str(out)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    ref = score_log(UCI, ScoreConfig())
    assert [r["novelty"] for r in _rows(out)] == ref.novelty.tolist()
