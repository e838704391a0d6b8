"""Logs that mostly saw nothing within the range threshold, and what a frozen run says."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.io import ScanLog, write_csv
from habsom.pipeline import ScoreConfig, score_log
from habsom.pipeline.coverage import (
    OUT_OF_RANGE_WARN,
    ZeroCount,
    frozen_notes,
    out_of_range_line,
    out_of_range_share,
)

values = arrays(
    np.float64,
    st.tuples(st.integers(0, 30), st.integers(1, 5)),
    elements=st.sampled_from([0.0, 0.25, 1.0]),
)


@settings(max_examples=50, deadline=None)
@given(values, st.integers(1, 7))
def test_zero_count_over_blocks_equals_the_share_of_the_whole(X: np.ndarray, k: int) -> None:
    count = ZeroCount()
    for lo in range(0, len(X), k):
        count.add(X[lo : lo + k])
    expected = sum(not row.any() for row in X) / len(X) if len(X) else 0.0
    assert count.scans == len(X)
    assert count.share == out_of_range_share(X) == expected


def test_out_of_range_line_above_the_limit_only() -> None:
    assert out_of_range_line("a.log", OUT_OF_RANGE_WARN, 4.0) is None
    line = out_of_range_line("a.log", 0.58, 4.0)
    assert line is not None and "a.log: 58%" in line and "4 m" in line
    inputs = out_of_range_line("b.csv", 0.9, None)
    assert inputs is not None and "b.csv: 90%" in inputs and " m)" not in inputs


def yard(path: Path, share: float, n: int = 60) -> Path:
    """A CSV log of 16 ranges whose first ``share`` of scans see nothing within 4 m."""
    r = np.random.default_rng(0).uniform(0.5, 3.0, (n, 16))
    r[: int(share * n)] = 6.5
    write_csv(path, {f"range_{i}": r[:, i] for i in range(16)})
    return path


def test_score_warns_once_for_a_log_mostly_out_of_range(tmp_path: Path) -> None:
    far = yard(tmp_path / "yard.csv", 0.6)
    r = CliRunner().invoke(app, ["score", str(far), "--out", str(tmp_path / "n.csv")])
    assert r.exit_code == 0, r.output
    flat = " ".join(r.output.split())
    assert flat.count("warning:") == 1
    # the terminal folds long lines, inside a long path too: compare without any whitespace
    bare = "".join(r.output.split())
    assert (
        "".join(
            [
                "yard.csv:",
                "60%",
                "of",
                "its",
                "scans",
                "have",
                "every",
                "input",
                "0",
                "(nothing",
                "within",
                "4",
                "m)",
            ]
        )
        in bare
    )
    near = yard(tmp_path / "hall.csv", 0.4)
    r = CliRunner().invoke(app, ["score", str(near), "--out", str(tmp_path / "m.csv")])
    assert r.exit_code == 0 and "warning" not in r.output, r.output


def test_frozen_run_says_what_it_reads(tmp_path: Path) -> None:
    X = np.random.default_rng(1).uniform(0.5, 3.0, (40, 16))
    learnt = score_log(ScanLog(X, "ranges"), ScoreConfig())
    learnt.model.save(tmp_path / "ref.npz")
    lines: list[str] = []
    config = ScoreConfig(state=tmp_path / "ref.npz", learn=False, forget=False)
    frozen = score_log(ScanLog(X, "ranges"), config, report=lines.append)
    assert lines == [f"note: {n}" for n in frozen_notes(forget=False, readout="efficacy")]
    assert any("--no-forget changes nothing" in n for n in lines)
    assert any("--novelty mismatch" in n for n in lines)
    assert np.array_equal(frozen.novelty, learnt.model.score(frozen.inputs))
    lines.clear()
    score_log(
        ScanLog(X, "ranges"),
        config.with_options(novelty="mismatch", forget=True),
        report=lines.append,
    )
    assert lines == []
    score_log(ScanLog(X, "ranges"), ScoreConfig(), report=lines.append)  # learning: nothing said
    assert lines == []
