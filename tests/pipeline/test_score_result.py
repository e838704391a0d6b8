"""A whole log's result is one block of results: the sinks write it as it is, unchanged."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from habsom.io import ScanLog
from habsom.pipeline import ScoreConfig, score_log, write_outputs
from habsom.sinks.base import Block


def test_the_result_is_the_logs_block_and_writing_leaves_it_as_it_was(tmp_path: Path) -> None:
    R = np.random.default_rng(5).uniform(0.2, 5.0, (40, 8))
    config = ScoreConfig(seed=1, threshold=0.7, out=tmp_path / "n.csv")
    result = score_log(ScanLog(R, "ranges"), config)
    assert isinstance(result, Block) and len(result) == result.n_scans == 40
    assert result.novel is None and result.records is None
    assert result.winner_distance is not None and result.efficacy is not None
    before = result.novelty.copy()
    write_outputs(result, config)
    assert result.novel is None
    np.testing.assert_array_equal(result.novelty, before)
    rows = (tmp_path / "n.csv").read_text().splitlines()
    assert rows[0].split(",") == ["novelty", "novel", "winner", "winner_distance", "efficacy"]
    flags = [int(r.split(",")[1]) for r in rows[1:]]
    assert flags == (result.novelty >= 0.7).astype(int).tolist()
