"""Scoring a CSV in blocks gives the whole-log numbers and files, byte for byte."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.models.registry import MODELS, make_model
from habsom.pipeline import (
    ScoreConfig,
    check_outputs,
    exact_median,
    score_file,
    score_log,
    streams,
    write_outputs,
)

ROWS = 37  # scans per block: the logs below span many blocks


def _log(path: Path, n: int = 400, *, xy: bool = True, seed: int = 1) -> Path:
    """A CSV of ``n`` scans: irregular times, 16 ranges (some empty), and a wandering pose."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.choice([0.1, 0.1, 0.1, 0.2, 0.15], size=n))
    r = rng.uniform(0.2, 4.5, size=(n, 16))
    cols = [t]
    names = ["time_s"]
    if xy:
        step = rng.choice([0.0, 0.03, 0.07, 0.2], size=n)
        heading = np.cumsum(rng.normal(0, 0.3, size=n))
        cols += [np.cumsum(step * np.cos(heading)), np.cumsum(step * np.sin(heading))]
        names += ["x_m", "y_m"]
    table = np.column_stack([*cols, r])
    lines = [",".join(names + [f"range_{j}" for j in range(16)])]
    for row in table:
        cells = [repr(float(v)) for v in row]
        lines.append(",".join(cells))
    lines[5] = ",".join([*lines[5].split(",")[:-1], ""])  # an empty cell: no echo
    path.write_text("\n".join(lines) + "\n")
    return path


def _both(tmp_path: Path, src: Path, **options: object) -> tuple[bytes, bytes, object, object]:
    whole_cfg = ScoreConfig(out=tmp_path / "whole.csv", save=tmp_path / "whole.npz", **options)  # type: ignore[arg-type]
    block_cfg = ScoreConfig(out=tmp_path / "block.csv", save=tmp_path / "block.npz", **options)  # type: ignore[arg-type]
    whole_lines: list[str] = []
    result = score_log(src, whole_cfg, report=whole_lines.append)
    write_outputs(result, whole_cfg)
    assert streams(src, block_cfg)
    check_outputs(block_cfg, source=src)
    block_lines: list[str] = []
    summary = score_file(src, block_cfg, report=block_lines.append, rows=ROWS)
    assert summary.streamed
    assert summary.n_presented == len(result.novelty) and summary.n_scans == result.n_scans
    assert summary.changes == result.changes and summary.notes == result.notes
    assert sorted(block_lines) == sorted(whole_lines)
    return (
        (tmp_path / "whole.csv").read_bytes(),
        (tmp_path / "block.csv").read_bytes(),
        result.model,
        summary.model,
    )


def _same_state(a: object, b: object) -> None:
    for name in ("weights", "efficacy"):
        if hasattr(a, name):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("model", list(MODELS))
def test_blocks_with_every_m_and_learning_equal_the_whole_log(tmp_path: Path, model: str) -> None:
    src = _log(tmp_path / "log.csv")
    whole, block, m1, m2 = _both(tmp_path, src, every_m=0.1, model=model, seed=3)
    assert whole.count(b"\n") > 3 * 2  # several presentations, from many blocks
    assert block == whole
    assert (tmp_path / "block.npz").read_bytes() == (tmp_path / "whole.npz").read_bytes()
    _same_state(m1, m2)


def test_blocks_with_every_k_and_measured_rate_equal_the_whole_log(tmp_path: Path) -> None:
    src = _log(tmp_path / "log.csv", n=500)
    whole, block, _, _ = _both(
        tmp_path, src, every_k=3, time_base="second", tau_recover=20.0, tau_winner=2.0
    )
    assert block == whole
    assert b"distance_m" in whole.splitlines()[0]


def test_blocks_in_metres_without_every_m_measure_the_whole_logs_spacing(tmp_path: Path) -> None:
    src = _log(tmp_path / "log.csv", n=300)
    whole, block, _, _ = _both(tmp_path, src, time_base="metre", tau_recover=5.0)
    assert block == whole


def test_blocks_without_odometry_and_without_learning(tmp_path: Path) -> None:
    src = _log(tmp_path / "log.csv", xy=False, n=200)
    whole, block, _, _ = _both(tmp_path, src, learn=False)
    assert block == whole
    assert whole.splitlines()[0] == b"time_s,novelty,novel,winner,winner_distance,efficacy"


def test_a_bad_cell_in_a_late_block_leaves_no_output(tmp_path: Path) -> None:
    src = _log(tmp_path / "log.csv", n=300)
    lines = src.read_text().splitlines()
    lines[250] = lines[250].replace(",", ",oops", 1)
    src.write_text("\n".join(lines) + "\n")
    out = tmp_path / "n.csv"
    out.write_text("kept\n")
    from habsom.errors import InputError

    with pytest.raises(InputError, match="line 251"):
        score_file(src, ScoreConfig(out=out, save=tmp_path / "s.npz"), rows=ROWS)
    assert out.read_text() == "kept\n"
    assert not (tmp_path / "s.npz").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "n.csv"]


def test_plot_and_mcap_read_the_whole_log(tmp_path: Path) -> None:
    src = _log(tmp_path / "log.csv", n=50)
    assert not streams(src, ScoreConfig(out=tmp_path / "n.mcap"))
    assert not streams(src, ScoreConfig(out=tmp_path / "n.csv", plot=tmp_path / "p.png"))
    assert streams(src, ScoreConfig(out=tmp_path / "n.csv"))


@pytest.mark.parametrize("model", list(MODELS))
def test_trace_in_blocks_is_one_trace(model: str) -> None:
    X = np.random.default_rng(5).uniform(size=(300, 16))
    a, b = make_model(model, 16, seed=1), make_model(model, 16, seed=1)
    whole = a.trace(X)
    parts = [b.trace(X[lo : lo + ROWS]) for lo in range(0, len(X), ROWS)]
    np.testing.assert_array_equal(np.concatenate([p.novelty for p in parts]), whole.novelty)
    np.testing.assert_array_equal(np.concatenate([p.winners for p in parts]), whole.winners)
    np.testing.assert_array_equal(np.concatenate([p.distance for p in parts]), whole.distance)
    np.testing.assert_array_equal(a.score(X), b.score(X))


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.lists(st.integers(-(2**40), 2**40), max_size=20),
        min_size=1,
        max_size=6,
    ).filter(lambda cs: any(cs))
)
def test_exact_median_is_numpys(chunks: list[list[int]]) -> None:
    arrays = [np.array(c, dtype=np.int64) for c in chunks]
    assert exact_median(arrays) == float(np.median(np.concatenate(arrays)))
