"""score_many on a LocalCluster of two worker processes (loopback only, bounded in time)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from habsom.fleet import local_client, read_index, score_many
from habsom.io.csv import read_csv
from habsom.pipeline import ScoreConfig, score_log


@pytest.fixture(scope="module")
def client():  # type: ignore[no-untyped-def]
    with local_client(2) as c:
        yield c


def test_local_cluster_identical_corrupt_and_resume(
    tmp_path: Path, logs: list[Path], client: object
) -> None:
    state = tmp_path / "ref.npz"
    score_log(logs[0], ScoreConfig(seed=4)).model.save(state)
    bad = tmp_path / "logs" / "corrupt.csv"
    bad.write_bytes(b"time_s,range_0,range_1\n0.0,1.0\n\xff\xfe")
    paths = [*logs, bad]
    out = tmp_path / "out"
    for config in (ScoreConfig(state=state, learn=False), ScoreConfig(state=state)):
        folder = out / ("frozen" if not config.learn else "learning")
        first = score_many(paths[:10], config, out_dir=folder, client=client)
        stamps = {e.result: os.stat(folder / e.result).st_mtime_ns for e in first.index.logs}
        run = score_many(paths, config, out_dir=folder, client=client)  # the restart
        assert set(run.scored) == {str(p) for p in paths[10:]}
        for res, ns in stamps.items():
            assert os.stat(folder / res).st_mtime_ns == ns
        idx = read_index(folder)
        assert idx.n_done == len(logs) and idx.n_failed == 1
        (failed,) = [e for e in idx.logs if e.status == "failed"]
        assert failed.log == str(bad) and failed.error and "\n" not in failed.error
        for e in idx.logs:
            if e.status != "done":
                continue
            t = read_csv(folder / e.result)
            alone = score_log(e.log, config)
            np.testing.assert_array_equal(t.data[:, t.names.index("novelty")], alone.novelty)
            np.testing.assert_array_equal(t.data[:, t.names.index("winner")], alone.winners)
