"""Many tiny logs in one fleet run: linear time, a bounded report, each failure with its reason.

The fast tests check the mechanisms (a folder is not scanned at every write; the report and
the terminal list a bounded number of logs); the slow one runs 10,000 logs of three scans
through ``habsom score`` with at most 256 open files.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from habsom import _atomic
from habsom._atomic import atomic_path
from habsom.fleet import read_index
from habsom.fleet import report as fleet_report
from habsom.fleet.report import failure_lines
from habsom.fleet.run import run_fleet
from habsom.pipeline import ScoreConfig

HEADER = "time_s,distance_m," + ",".join(f"range_{i}" for i in range(16)) + "\n"
#: What some of the tiny logs hold instead of three scans, and the reason a run gives.
BAD = {
    "": "the file holds no rows",
    HEADER: "the file has a header but no data rows",
    "garbage\n": "the file has a header but no data rows",
}


def tiny_logs(folder: Path, n: int, bad_every: int) -> list[Path]:
    """``n`` CSV logs of three scans each; one in ``bad_every`` empty, a header or one line."""
    folder.mkdir(parents=True, exist_ok=True)
    bad = list(BAD)
    paths = []
    for k in range(n):
        rows = [
            f"{t * 0.1:.1f},{t * 0.05:.2f},"
            + ",".join(f"{1.0 + ((k + i + t) % 7) * 0.3:.2f}" for i in range(16))
            for t in range(3)
        ]
        text = HEADER + "\n".join(rows) + "\n"
        if k % bad_every == bad_every - 1:
            text = bad[(k // bad_every) % len(bad)]
        path = folder / f"log{k:05d}.csv"
        path.write_text(text)
        paths.append(path)
    return paths


def test_many_writes_into_one_folder_do_not_each_scan_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scans: list[Path] = []
    real = _atomic.clean_stale

    def counting(folder: object) -> list[Path]:
        scans.append(Path(str(folder)))
        return real(folder)  # type: ignore[arg-type]

    monkeypatch.setattr(_atomic, "clean_stale", counting)
    t0 = time.monotonic()
    for i in range(40):
        with atomic_path(tmp_path / f"r{i}.json") as tmp:
            tmp.write_text("{}")
    elapsed = time.monotonic() - t0
    assert len(list(tmp_path.iterdir())) == 40
    assert 1 <= len(scans) <= 1 + elapsed / _atomic._CLEAN_EVERY_S  # not one a write


def test_a_fleet_of_tiny_logs_reports_a_bounded_list_and_every_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fleet_report, "MAX_ROWS", 2)
    tiny_logs(tmp_path / "logs", 15, bad_every=3)  # 10 done, 5 failed
    out = tmp_path / "out"
    run, md, n = run_fleet([str(tmp_path / "logs" / "*.csv")], ScoreConfig(), out, workers=1)
    assert n == 15 and run.index.n_done == 10 and run.index.n_failed == 5
    for e in read_index(out).logs:
        if e.status == "failed":
            k = int(Path(e.log).stem.removeprefix("log"))
            assert e.error is not None and "\n" not in e.error
            assert BAD[list(BAD)[(k // 3) % 3]] in e.error, e.error
        else:
            assert (out / e.result).is_file() and e.n_scans == 3
    text = md.read_text()
    table = [ln for ln in text.splitlines() if ln.startswith("| `")]
    assert len(table) == 2  # the two most novel logs, not fifteen
    assert "all 15 in fleet.json" in text
    reasons = [ln for ln in text.splitlines() if ln.startswith("- ") and "logs: " in ln]
    assert sorted(int(ln[2:].split()[0]) for ln in reasons) == [2, 3]  # empty; no data rows
    assert all(str(tmp_path) not in ln.split(" (the first")[0] for ln in reasons)
    lines = failure_lines(run.index, limit=3)
    assert len(lines) == 4 and lines[-1].startswith("... and 2 more failed logs")
    assert all(ln.startswith("failed: ") for ln in lines[:3])


def test_a_small_fleet_lists_every_log_and_every_failure(tmp_path: Path) -> None:
    tiny_logs(tmp_path / "logs", 6, bad_every=3)
    out = tmp_path / "out"
    run, md, _ = run_fleet([str(tmp_path / "logs" / "*.csv")], ScoreConfig(), out, workers=1)
    text = md.read_text()
    assert len([ln for ln in text.splitlines() if ln.startswith("| `")]) == 6
    assert "## Failed logs" not in text  # the per-log table already names them
    assert len(failure_lines(run.index)) == 2


def _limit_files() -> None:
    resource.setrlimit(resource.RLIMIT_NOFILE, (256, 256))


@pytest.mark.slow
def test_ten_thousand_tiny_logs_in_one_run(tmp_path: Path) -> None:
    tiny_logs(tmp_path / "logs", 10_000, bad_every=500)  # 20 of them failing
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "from habsom.cli.app import app; app()", "score"]
    t0 = time.monotonic()
    r = subprocess.run(
        [*cmd, str(tmp_path / "logs" / "*.csv"), "--out", str(out), "--workers", "2"],
        capture_output=True,
        text=True,
        preexec_fn=_limit_files,
        timeout=900,
        env={**os.environ, "COLUMNS": "200"},
    )
    elapsed = time.monotonic() - t0
    assert r.returncode == 0, r.stderr[-2000:]
    idx = read_index(out)
    assert idx.n_done == 9980 and idx.n_failed == 20
    assert "Too many open files" not in r.stdout + r.stderr
    assert len(r.stdout.splitlines()) <= 15  # a summary and ten failures, not 10,000 lines
    assert len((out / "fleet.md").read_text().splitlines()) < 200
    assert len(list(out.glob("*.csv"))) == 9980
    assert elapsed < 600, elapsed
