"""`habsom benchmark --quick`: a small end-to-end run, its JSON validated by its schema."""

from __future__ import annotations

import json
from pathlib import Path

import msgspec
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.evaluation.detectors import DEFAULT_DETECTOR, DETECTORS, DetectorSpec, make_detector
from habsom.evaluation.errors import DetectorUnavailableError
from habsom.evaluation.runner import Config, read_benchmark

runner = CliRunner()
FEW = f"som-efficacy,som-combined,{DEFAULT_DETECTOR},IsolationForest,nearest-neighbour"


def test_quick_run_writes_json_report_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    res = runner.invoke(
        app,
        [
            "benchmark",
            "--quick",
            "--out",
            str(out),
            "--detectors",
            FEW,
            "--scenarios",
            "object,uci",
            "--memory",
        ],
    )
    assert res.exit_code == 0, res.output
    bench = read_benchmark((out / "benchmark.json").read_bytes())
    # One row per detector, scenario, protocol and seed, all run.
    assert len(bench.rows) == 5 * 2 * 2 * 1
    assert {r.status for r in bench.rows} == {"ok"}
    for r in bench.rows:
        assert r.auroc is not None and 0.0 <= r.auroc <= 1.0
        assert r.throughput_scans_s is not None and r.throughput_scans_s > 0
        assert r.n_novel > 0 and r.n_test > r.n_novel
    # Memory is measured on the first seed of the largest scenario.
    assert all(r.peak_memory_kib is not None for r in bench.rows if r.scenario == "uci")
    # The nearest-neighbour ceiling finds the box in the learned corridor.
    nn = [r for r in bench.rows if r.detector == "nearest-neighbour" and r.scenario == "object"]
    assert all(r.auroc is not None and r.auroc > 0.9 for r in nn)
    md = (out / "BENCHMARK.md").read_text()
    assert f"`habsom benchmark --out {out} --quick --detectors {FEW}" in md
    assert "| nearest-neighbour |" in md
    # habsom's best against the best peer: one row per scenario and protocol, the gap signed.
    for sc in ("object", "uci"):
        for pr in ("learn-then-score", "streaming"):
            assert f"| {sc} | {pr} | " in md
    assert "| AUROC gap |" in md
    # The event headline comes first, the default configuration's row marked in it.
    assert md.index("## Events found at one false alarm") < md.index("## Median AUROC")
    assert f"| **{DEFAULT_DETECTOR}** (habsom default) |" in md
    assert f"habsom default ({DEFAULT_DETECTOR})" in md
    for r in bench.rows:
        assert r.budget_threshold is not None and r.budget_found is not None
        assert 0 <= r.budget_found <= r.n_events
        # The budget holds on the learning phase, not necessarily in the test: a rate is shown.
        assert r.budget_false_alarms_per is not None and r.budget_false_alarms_per >= 0
        # Echo labels exist on the simulator only.
        assert (r.auroc_echo is not None) == (r.scenario == "object")
    # Observable against echo labels, with the ceiling under both.
    assert "## Labels: observable against echo" in md and "| object |" in md
    assert "scenario-protocol pairs" in md and "The target is met on" in md
    # The command says how long it took and that no target applies to a restricted run.
    assert "s wall" in res.output and "s CPU" in res.output
    assert "target: under" not in res.output
    for png in ("roc.png", "trace-object.png", "trace-uci.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_schema_refuses_a_malformed_file(tmp_path: Path) -> None:
    doc = {"schema_version": 1, "rows": [{"detector": 3}]}
    with pytest.raises(msgspec.ValidationError):
        read_benchmark(json.dumps(doc))


def test_bad_options_are_one_line_errors(tmp_path: Path) -> None:
    res = runner.invoke(
        app, ["benchmark", "--quick", "--out", str(tmp_path), "--detectors", "nope"]
    )
    assert res.exit_code == 2
    assert "unknown detector 'nope'" in res.output
    assert "Traceback" not in res.output
    f = tmp_path / "file"
    f.write_text("x")
    res = runner.invoke(app, ["benchmark", "--quick", "--out", str(f)])
    assert res.exit_code == 2 and "is a file" in res.output


def test_a_missing_peer_is_skipped_with_the_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = DETECTORS["IsolationForest"]
    fake = DetectorSpec("IsolationForest", spec.family, "no_such_module_xyz", False, spec.build)
    monkeypatch.setitem(DETECTORS, "IsolationForest", fake)
    with pytest.raises(DetectorUnavailableError, match="no_such_module_xyz"):
        make_detector("IsolationForest", 0)
    from habsom.evaluation.runner import run_task

    rows = run_task("object", 0, Config(quick=True, detectors=("IsolationForest",))).rows
    assert [r.status for r in rows] == ["skipped", "skipped"]
    assert "no_such_module_xyz" in rows[0].reason


def test_a_scenario_without_its_data_is_said_skipped_on_the_terminal(tmp_path: Path) -> None:
    empty = tmp_path / "no-data"
    empty.mkdir()
    out = tmp_path / "bench"
    argv = ["benchmark", "--quick", "--out", str(out), "--data", str(empty)]
    res = runner.invoke(app, [*argv, "--scenarios", "laser", "--detectors", "nearest-neighbour"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    assert "note: scenario laser skipped:" in text and "not found" in text
    rows = read_benchmark((out / "benchmark.json").read_bytes()).rows
    assert rows and {r.status for r in rows} == {"skipped"}
