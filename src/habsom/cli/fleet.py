"""The many-logs path of ``habsom score``: :func:`habsom.fleet.run.run_fleet` with a progress
bar and its one-line summary."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from habsom.cli._common import console
from habsom.cli._progress import shown
from habsom.fleet.run import is_fleet
from habsom.pipeline import ScoreConfig

__all__ = ["is_fleet", "run_fleet"]


def run_fleet(specs: Sequence[str], config: ScoreConfig, out_dir: Path, **options: Any) -> None:
    """Score many logs into ``out_dir`` and write the fleet report there (``options``: those
    of :func:`habsom.fleet.run.run_fleet`)."""
    from habsom.fleet.report import failure_lines, out_of_range_lines
    from habsom.fleet.run import run_fleet as run

    with shown() as bar:
        fleet, report, n_logs = run(specs, config, out_dir, progress=bar.step("logs"), **options)
    idx = fleet.index
    console.print(
        f"{idx.n_done} of {n_logs} logs done ({len(fleet.scored)} scored now), "
        f"{idx.n_failed} failed -> {fleet.index_path}; report {report}",
        highlight=False,
    )
    for line in failure_lines(idx):
        console.print(line, highlight=False)
    for line in out_of_range_lines(idx.logs, idx.max_range):
        console.print(f"warning: {line}", highlight=False)
