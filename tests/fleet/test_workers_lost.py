"""Dask workers killed during a fleet run: Dask reschedules a killed worker's logs; a cluster
left with no worker at all stops the run with one line, keeping what is done, and a rerun
scores the rest. Every result written equals the log scored alone; no temporary is left."""

from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from habsom.fleet import FleetError, local_client, read_index, score_many
from habsom.fleet import run as fleet_run
from habsom.io.csv import read_csv
from habsom.pipeline import ScoreConfig, score_log
from tests.fleet.conftest import make_log


def _check_results(folder: Path, config: ScoreConfig) -> None:
    """Every done log's result equals the log scored alone; nothing half-written is left."""
    for e in read_index(folder).logs:
        assert e.status == "done", e.error
        t = read_csv(folder / e.result)
        got = t.data[:, t.names.index("novelty")]
        np.testing.assert_array_equal(got, score_log(e.log, config).novelty)
    left = [p.name for p in folder.rglob("*") if "habsom-tmp" in p.name]
    assert left == []


class _Client:
    """A Dask client's stand-in: a cluster whose workers are all gone."""

    def nthreads(self) -> dict[str, int]:
        return {}


class _LostCluster(Executor):
    """Runs the first ``n`` tasks at once; the others never finish (no worker to run them)."""

    def __init__(self, n: int) -> None:
        self._client = _Client()
        self._left = n
        self.cancelled = 0

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Future[Any]:
        fut: Future[Any] = Future()
        if self._left > 0:
            self._left -= 1
            fut.set_result(fn(*args, **kwargs))
        else:
            fut.add_done_callback(lambda f: setattr(self, "cancelled", self.cancelled + 1))
        return fut


def test_a_cluster_with_no_worker_left_stops_the_run_and_a_rerun_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fleet_run, "NO_WORKER_S", 0.3)
    monkeypatch.setattr(fleet_run, "_LOOK_S", 0.05)
    logs = [make_log(tmp_path / f"run{i}.csv", seed=i, n=40) for i in range(4)]
    out, config = tmp_path / "out", ScoreConfig()
    lost = _LostCluster(1)
    caught: list[BaseException] = []

    def go() -> None:
        try:
            score_many(logs, config, out_dir=out, executor=lost)
        except BaseException as exc:
            caught.append(exc)

    worker = threading.Thread(target=go, daemon=True)
    t0 = time.monotonic()
    worker.start()
    worker.join(10.0)
    assert not worker.is_alive(), "the run waited on a cluster with no worker"
    assert time.monotonic() - t0 < 5.0
    (exc,) = caught
    assert isinstance(exc, FleetError)
    assert "no worker for 0.3 s" in str(exc) and "3 of 4 logs not scored" in str(exc)
    assert "\n" not in str(exc) and lost.cancelled == 3
    assert read_index(out).n_done == 1  # what finished is in the index
    again = score_many(logs, config, out_dir=out)
    assert sorted(again.scored) == sorted(map(str, logs[1:]))
    _check_results(out, config)


@pytest.mark.slow
def test_a_worker_killed_mid_run_is_replaced_and_every_log_scored(tmp_path: Path) -> None:
    (tmp_path / "logs").mkdir()
    logs = [make_log(tmp_path / "logs" / f"run{i}.csv", seed=i, n=3000) for i in range(8)]
    out, config = tmp_path / "out", ScoreConfig()
    with local_client(2) as client:
        pids = client.run(os.getpid)  # worker address -> process id

        def kill_one() -> None:
            while not list((out / "entries").glob("*.json")):
                time.sleep(0.05)
            os.kill(next(iter(pids.values())), signal.SIGKILL)

        killer = threading.Thread(target=kill_one, daemon=True)
        killer.start()
        run = score_many(logs, config, out_dir=out, client=client)
        killer.join(5.0)
    assert run.index.n_done == 8 and run.index.n_failed == 0
    _check_results(out, config)
