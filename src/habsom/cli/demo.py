"""``habsom demo``: the filter on real robot data (UCI wall-following, 24 sonars)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from habsom.cli._common import console, user_errors
from habsom.cli.app import app

UCI_DEFAULT = Path("data/uci-wall-following/sensor_readings_24.data")


@app.command()
def demo(
    data: Annotated[
        Path, typer.Option(help="UCI wall-following file (24 ranges + label).")
    ] = UCI_DEFAULT,
    out: Annotated[Path, typer.Option(help="Folder for the figure and the table.")] = Path(
        "results"
    ),
    seeds: Annotated[int, typer.Option(min=1, help="Filters (seeds) to average over.")] = 5,
    max_range: Annotated[float, typer.Option(help="Sonar threshold, metres.")] = 4.0,
) -> None:
    """Learn four laps of a real room (forgetting off), then a non-learning pass; plot novelty."""
    from habsom import NoveltyFilter, ranges_to_inputs
    from habsom.figures import plot_novelty
    from habsom.io.csv import read_csv

    with user_errors():
        X = ranges_to_inputs(read_csv(data).data, max_range)
        laps = np.array_split(np.arange(len(X)), 4)  # laps are not marked: four equal quarters
        learn = np.empty((seeds, len(X)))
        test = np.empty((seeds, len(X)))
        for s in range(seeds):
            f = NoveltyFilter(X.shape[1], seed=s)
            learn[s] = f.process(X, forget=False)
            test[s] = f.process(X, learn=False)
        out.mkdir(parents=True, exist_ok=True)
        fig = out / "demo_novelty.png"
        plot_novelty(
            fig,
            [
                (f"learning pass, forgetting off (mean of {seeds} seeds)", learn.mean(0)),
                ("non-learning pass after the four laps", test.mean(0)),
            ],
            xlabel="scan (9 Hz)",
            title="habsom on the UCI wall-following robot (24 real sonars)",
        )
        rows = ["| pass | lap 1 | lap 2 | lap 3 | lap 4 |", "|---|---|---|---|---|"]
        for name, arr in (("learning", learn), ("non-learning", test)):
            means = [float(arr[:, lap].mean()) for lap in laps]
            rows.append(f"| {name} | " + " | ".join(f"{m:.3f}" for m in means) + " |")
        table = out / "demo_table.md"
        table.write_text(
            f"Mean novelty per quarter of `{data}` ({len(X)} scans, {seeds} seeds).\n\n"
            + "\n".join(rows)
            + "\n\nCommand: `habsom demo`\n"
        )
    console.print("\n".join(rows))
    console.print(f"wrote {fig} and {table}")
