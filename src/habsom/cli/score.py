"""``habsom score``: novelty (and winner) of every scan in a log."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.progress import Progress

from habsom.cli._common import console, user_errors
from habsom.cli.app import app

# Columns of a log that describe the scan rather than being part of it.
META_COLUMNS = {"time_s", "time", "t", "distance_m", "x_m", "y_m", "heading_rad", "x", "y"}
_CHUNK = 20_000


def scan_columns(names: list[str]) -> list[str]:
    """The columns that make up a scan: ``sonar_*`` / ``range_*`` / ``input_*`` if any, else all
    numeric columns that are not time or pose."""
    for prefix in ("sonar_", "range_", "input_"):
        chosen = [n for n in names if n.startswith(prefix)]
        if chosen:
            return chosen
    return [n for n in names if n not in META_COLUMNS]


@app.command()
def score(
    infile: Annotated[Path, typer.Argument(help="CSV log, one scan per row.", metavar="IN")],
    out: Annotated[Path, typer.Option("--out", help="CSV to write: novelty and winner per row.")],
    state: Annotated[
        Path | None, typer.Option(help="Start from this saved filter (else a fresh one).")
    ] = None,
    save: Annotated[Path | None, typer.Option(help="Save the filter here afterwards.")] = None,
    learn: Annotated[bool, typer.Option("--learn/--no-learn", help="Learn while scoring.")] = True,
    forget: Annotated[
        bool, typer.Option("--forget/--no-forget", help="Let unused units recover.")
    ] = True,
    ranges: Annotated[
        bool,
        typer.Option("--ranges", help="Inputs are ranges in metres: threshold, normalise, invert."),
    ] = False,
    max_range: Annotated[float, typer.Option(help="Threshold for --ranges, metres.")] = 4.0,
    seed: Annotated[int, typer.Option(help="Seed of a fresh filter's weights.")] = 0,
) -> None:
    """Score a CSV log: one output row per input row, with ``novelty`` and ``winner``."""
    from habsom import NoveltyFilter, ranges_to_inputs
    from habsom.io.csv import read_csv, write_csv

    with user_errors():
        table = read_csv(infile)
        cols = scan_columns(table.names)
        if not cols:
            raise ValueError(f"{infile}: no scan columns found among {table.names}")
        X = np.column_stack([table.column(c) for c in cols])
        X = ranges_to_inputs(X, max_range) if ranges else X
        filt = NoveltyFilter.load(state) if state else NoveltyFilter(X.shape[1], seed=seed)
        if filt.dim != X.shape[1]:
            raise ValueError(
                f"{infile}: scans have {X.shape[1]} values, the filter expects {filt.dim}"
            )
        novelty = np.empty(len(X))
        winners = np.empty(len(X), dtype=np.int64)
        X = filt.check_batch(X)  # refuses a bad log whole, before any update
        with Progress(console=console, transient=True) as progress:
            task = progress.add_task("scoring", total=len(X))
            for lo in range(0, len(X), _CHUNK):
                hi = min(lo + _CHUNK, len(X))
                novelty[lo:hi], winners[lo:hi] = filt.process(
                    X[lo:hi], learn=learn, forget=forget, return_winners=True
                )
                progress.update(task, completed=hi)
        columns: dict[str, object] = {}
        for tname in ("time_s", "time", "t"):
            if tname in table.names:
                columns["time_s"] = table.column(tname)
                break
        columns["novelty"] = novelty
        columns["winner"] = winners
        write_csv(out, columns)  # type: ignore[arg-type]
        if save:
            filt.save(save)
    console.print(f"scored {len(X)} scans -> {out}" + (f"; saved filter to {save}" if save else ""))
