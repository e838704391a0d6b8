"""score_many: each log's numbers equal scoring it alone; failures reported; reruns resume."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from habsom.fleet import FleetError, expand_paths, read_index, score_many
from habsom.fleet.index import result_name
from habsom.io.csv import read_csv
from habsom.pipeline import ScoreConfig, score_log
from tests.fleet.conftest import make_log


def _alone(log: Path, config: ScoreConfig) -> dict[str, np.ndarray]:
    r = score_log(log, config)
    return {"novelty": r.novelty, "winner": r.winners.astype(float)}


def _check_identical(out: Path, logs: list[Path], config: ScoreConfig) -> None:
    idx = read_index(out)
    by_log = {e.log: e for e in idx.logs}
    for log in logs:
        e = by_log[str(log)]
        assert e.status == "done", e.error
        t = read_csv(out / e.result)
        got = {n: t.data[:, i] for i, n in enumerate(t.names)}
        want = _alone(log, config)
        np.testing.assert_array_equal(got["novelty"], want["novelty"])  # value for value
        np.testing.assert_array_equal(got["winner"], want["winner"])


def _frozen_state(tmp_path: Path, logs: list[Path]) -> Path:
    state = tmp_path / "ref.npz"
    r = score_log(logs[0], ScoreConfig(seed=3))
    r.model.save(state)
    return state


def test_serial_per_log_learning_equals_alone(tmp_path: Path, logs: list[Path]) -> None:
    config = ScoreConfig(seed=1)
    run = score_many(logs[:6], config, out_dir=tmp_path / "out")
    assert run.index.mode == "per-log learning"
    assert run.index.n_done == 6
    _check_identical(tmp_path / "out", logs[:6], config)


def test_process_pool_frozen_and_corrupt_log(tmp_path: Path, logs: list[Path]) -> None:
    config = ScoreConfig(state=_frozen_state(tmp_path, logs), learn=False)
    bad = tmp_path / "logs" / "bad.csv"
    bad.write_text("time_s,range_0\n0.0,1.0\nnot,a number\n")
    paths = [*logs[:10], bad]
    with ProcessPoolExecutor(max_workers=2) as pool:
        run = score_many(paths, config, out_dir=tmp_path / "out", executor=pool)
        assert not pool._shutdown_thread  # passed in: left open
    assert run.index.mode == "frozen"
    assert run.index.n_done == 10 and run.index.n_failed == 1
    failed = next(e for e in run.index.logs if e.status == "failed")
    assert failed.log == str(bad)
    assert failed.error and "\n" not in failed.error and "not a number" in failed.error
    assert not (tmp_path / "out" / failed.result).exists()
    _check_identical(tmp_path / "out", logs[:10], config)


def test_rerun_skips_done_and_finishes_the_rest(tmp_path: Path, logs: list[Path]) -> None:
    config = ScoreConfig(seed=2)
    out = tmp_path / "out"
    first = score_many(logs[:5], config, out_dir=out)  # "killed" after five logs
    stamps = {e.result: os.stat(out / e.result).st_mtime_ns for e in first.index.logs}
    # a half-written temporary file, as a killed run leaves it, is no result
    (out / f".{result_name(str(logs[5]))}.999999-0badc0de.habsom-tmp.csv").write_text("time_s,no")
    calls: list[tuple[int, int]] = []
    again = score_many(logs, config, out_dir=out, progress=lambda d, t: calls.append((d, t)))
    assert set(again.scored) == {str(p) for p in logs[5:]}
    assert calls[0] == (5, len(logs)) and calls[-1] == (len(logs), len(logs))
    for e in first.index.logs:
        assert os.stat(out / e.result).st_mtime_ns == stamps[e.result]  # not redone
    assert again.index.n_done == len(logs)
    _check_identical(out, logs, config)
    # another configuration into the same folder redoes everything
    other = score_many(logs[:3], config.with_options(seed=5), out_dir=out)
    assert len(other.scored) == 3


def test_failed_logs_are_retried(tmp_path: Path, logs: list[Path]) -> None:
    bad = tmp_path / "late.csv"
    bad.write_text("garbage\x00\n")
    out = tmp_path / "out"
    first = score_many([logs[0], bad], ScoreConfig(), out_dir=out)
    assert first.index.n_failed == 1
    make_log(bad, seed=9)  # fixed
    again = score_many([logs[0], bad], ScoreConfig(), out_dir=out)
    assert again.scored == [str(bad)] and again.index.n_done == 2


def test_expand_paths(tmp_path: Path, logs: list[Path]) -> None:
    listing = tmp_path / "list.txt"
    listing.write_text("# the first robot\nlogs/robot0/run0.csv\n\nlogs/robot1/*.csv\n")
    got = expand_paths([f"@{listing}", str(logs[0])])
    assert got[0] == str(tmp_path / "logs" / "robot0" / "run0.csv")
    assert len(got) == 1 + 12
    assert len(expand_paths([str(tmp_path / "logs" / "**" / "*.csv")])) == len(logs)
    with pytest.raises(FleetError, match="no file matches"):
        expand_paths([str(tmp_path / "*.mcap")])
    with pytest.raises(FleetError, match="cannot read the list"):
        expand_paths([f"@{tmp_path / 'missing.txt'}"])


def test_executor_and_client_together_refused(tmp_path: Path, logs: list[Path]) -> None:
    with pytest.raises(FleetError, match="not both"), ProcessPoolExecutor(1) as pool:
        score_many(logs[:1], ScoreConfig(), out_dir=tmp_path, executor=pool, client=object())
