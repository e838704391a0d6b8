"""``habsom show-map``: a picture of a saved model (U-matrix, efficacy, hits; a GWR's graph)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from habsom import defaults
from habsom.cli._common import console, user_errors


def show_map(
    state: Annotated[
        Path, typer.Argument(help="A saved model (habsom score --save).", metavar="STATE")
    ],
    out: Annotated[
        Path, typer.Option("--out", metavar="FILE", help="Picture to write (.png, .svg, .pdf).")
    ] = Path("map.png"),
    log: Annotated[
        Path | None,
        typer.Option(
            "--log",
            metavar="LOG",
            help="Count each unit's hits over this log, scored without learning.",
        ),
    ] = None,
    topic: Annotated[
        list[str] | None,
        typer.Option(metavar="TOPIC", help="Scan topic(s) of a bag given with --log."),
    ] = None,
    sectors: Annotated[
        int, typer.Option(min=1, metavar="N", help="Sectors a LaserScan is reduced to.")
    ] = defaults.SECTORS,
    title: Annotated[str | None, typer.Option(metavar="TEXT", help="Title.")] = None,
) -> None:
    """Draw a saved model: for a SOM its U-matrix, each unit's efficacy and hit count;
    for a GWR its graph (nodes projected to 2-D by PCA, edges, efficacy as colour)."""
    from habsom._atomic import check_outputs, figure_path
    from habsom.pipeline.delayed import load_model
    from habsom.viz.mapview import show_map as draw

    with user_errors():
        out = figure_path(out)
        inputs = [state] if log is None else [state, log]
        check_outputs([out], inputs=inputs)
        model = load_model(state)  # a delayed model's file: the model it wraps is drawn
        winners = None
        if log is not None:
            from habsom.pipeline import ScoreConfig, score_log

            cfg = ScoreConfig(state=state, learn=False, topics=tuple(topic or ()), sectors=sectors)
            winners = score_log(log, cfg).winners
        layout = draw(model, out, winners=winners, title=title)
    if layout.hits is None:
        console.print("hit counts are not in a state file: give --log LOG to count them")
    console.print(f"wrote {out}")
