"""``habsom score``: novelty (and winner) of every presented scan of a log, any format."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import Progress

from habsom.cli._common import console, user_errors
from habsom.io.csvlog import META_COLUMNS, scan_columns
from habsom.io.log import Kind
from habsom.pipeline import apply_time_base

__all__ = ["META_COLUMNS", "apply_time_base", "scan_columns", "score"]


def score(
    infile: Annotated[
        Path,
        typer.Argument(
            help="Log: CSV, UCI .data, ROS 1 .bag, ROS 2 bag (folder or .db3), .mcap.",
            metavar="IN",
        ),
    ],
    out: Annotated[
        Path, typer.Option("--out", help="Where to write: OUT.csv (a table) or OUT.mcap.")
    ],
    fmt: Annotated[
        str, typer.Option("--format", help="Input format: auto, csv, uci or ros.")
    ] = "auto",
    topic: Annotated[
        list[str] | None,
        typer.Option(help="Scan topic(s) of a bag (repeat for one topic per sonar)."),
    ] = None,
    odom_topic: Annotated[
        str | None, typer.Option(help="nav_msgs/Odometry topic (default: the only one).")
    ] = None,
    sectors: Annotated[int, typer.Option(min=1, help="Sectors a LaserScan is reduced to.")] = 16,
    time_column: Annotated[
        str | None,
        typer.Option(
            help="CSV: the time column (seconds), by name or position from 0 "
            "(default: time_s, time or t)."
        ),
    ] = None,
    range_columns: Annotated[
        list[str] | None,
        typer.Option(
            help="CSV: the scan columns, ranges in metres (--inputs: inputs in [0, 1]): "
            "names, globs ('front*') or positions from 0 ('1-16'), comma-separated or "
            "repeated (default: range_*, sonar_*, input_*)."
        ),
    ] = None,
    ring: Annotated[
        int | None,
        typer.Option(min=1, help="Resample a full sensor ring by angle onto this many."),
    ] = None,
    every: Annotated[
        float | None,
        typer.Option(help="Present one scan per this many metres of travel (needs odometry)."),
    ] = None,
    every_k: Annotated[int, typer.Option(min=1, help="Else present every k-th scan.")] = 1,
    plot: Annotated[
        Path | None, typer.Option(help="Also draw novelty over time or distance (PNG).")
    ] = None,
    state: Annotated[
        Path | None, typer.Option(help="Start from this saved filter (else a fresh one).")
    ] = None,
    save: Annotated[Path | None, typer.Option(help="Save the filter here afterwards.")] = None,
    learn: Annotated[bool, typer.Option("--learn/--no-learn", help="Learn while scoring.")] = True,
    forget: Annotated[
        bool, typer.Option("--forget/--no-forget", help="Let unused units recover.")
    ] = True,
    ranges: Annotated[
        bool | None,
        typer.Option(
            "--ranges/--inputs",
            help="Values are ranges in metres (threshold, normalise, invert) or already "
            "inputs in [0, 1]. Default: bags and UCI files are ranges; CSV columns named "
            "range_*/sonar_* are ranges, others inputs.",
        ),
    ] = None,
    max_range: Annotated[float, typer.Option(help="Threshold for ranges, metres.")] = 4.0,
    seed: Annotated[int, typer.Option(help="Seed of a fresh filter's weights.")] = 0,
    time_base: Annotated[
        str,
        typer.Option(
            help="Unit of the --tau-* options: presentation, second or metre (converted "
            "with --rate or --every / the odometry)."
        ),
    ] = "presentation",
    rate: Annotated[
        float | None,
        typer.Option(help="Presentations per second (default: measured from the times)."),
    ] = None,
    tau_winner: Annotated[float | None, typer.Option(help="Winner's time constant.")] = None,
    tau_neighbour: Annotated[float | None, typer.Option(help="Neighbours' time constant.")] = None,
    tau_recover: Annotated[
        float | None, typer.Option(help="Forgetting (recovery) time constant.")
    ] = None,
) -> None:
    """Score a log: one output row (or message) per presented scan, with novelty and winner.

    Time constants not given keep the paper's values in presentations (3.33, 14.33, 100).
    Example, the UCI robot at 9 Hz with forgetting over 300 s:

        habsom score sensor_readings_24.data --out n.csv --time-base second --rate 9
        --tau-recover 300
    """
    from habsom.pipeline import ScoreConfig, check_outputs, score_log, write_outputs

    def say(line: str) -> None:
        console.print(line, highlight=False)

    with user_errors():
        kind: Kind | None = None if ranges is None else ("ranges" if ranges else "inputs")
        config = ScoreConfig(
            fmt=fmt,
            topics=tuple(topic or ()),
            odom_topic=odom_topic,
            sectors=sectors,
            kind=kind,
            time_column=time_column,
            range_columns=tuple(range_columns or ()),
            max_range=max_range,
            ring=ring,
            every_m=every,
            every_k=every_k,
            time_base=time_base,  # type: ignore[arg-type]  # checked by ScoreConfig
            rate=rate,
            tau_winner=tau_winner,
            tau_neighbour=tau_neighbour,
            tau_recover=tau_recover,
            state=state,
            seed=seed,
            learn=learn,
            forget=forget,
            out=out,
            plot=plot,
            save=save,
        )
        check_outputs(config, source=infile)  # every output, before any work
        bar = Progress(console=console, transient=True)  # started once scoring starts
        task = bar.add_task("scoring", total=None)

        def step(done: int, total: int) -> None:
            if not bar.live.is_started:
                bar.start()
            bar.update(task, completed=done, total=total)

        try:
            result = score_log(infile, config, report=say, progress=step)
        finally:
            if bar.live.is_started:
                bar.stop()
        write_outputs(result, config, title=infile.name, report=say)
    console.print(
        f"scored {len(result.novelty)} of {result.n_scans} scans -> {out}"
        + (f"; plot {config.plot}" if config.plot else "")
        + (f"; saved filter to {save}" if save else ""),
        highlight=False,
    )
