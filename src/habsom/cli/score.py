"""``habsom score``: novelty (and winner) of every presented scan of a log, any format."""

from __future__ import annotations

from collections.abc import Callable
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import Progress, TaskID

from habsom import defaults
from habsom.cli import _options as O
from habsom.cli._common import console, user_errors
from habsom.core.protocol import NOVELTY_READOUTS
from habsom.io.csvlog import META_COLUMNS, scan_columns
from habsom.io.formats import FORMATS
from habsom.io.log import Kind
from habsom.pipeline import apply_time_base
from habsom.timebase import TimeBase

__all__ = ["META_COLUMNS", "apply_time_base", "scan_columns", "score"]

FormatChoice = Enum("FormatChoice", {k: k for k in ("auto", *FORMATS)}, type=str)  # type: ignore[misc]
_AUTO = FormatChoice("auto")
_SOM = O.ModelChoice(defaults.MODEL)
NoveltyChoice = Enum("NoveltyChoice", {k: k for k in NOVELTY_READOUTS}, type=str)  # type: ignore[misc]


def score(
    infile: Annotated[
        Path,
        typer.Argument(
            help="Log: CSV, UCI .data, ROS 1 .bag, ROS 2 bag (folder or .db3), .mcap, "
            "CARMEN .log/.clf (plain or .gz). Many logs: several paths, globs "
            "('logs/**/*.mcap') or @list.txt, with --out DIR.",
            metavar="IN",
        ),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            metavar="FILE",
            help="Where to write: OUT.csv (a table) or OUT.mcap; many logs: a folder "
            "(one result per log, index.json, fleet.md).",
        ),
    ],
    more: Annotated[list[Path] | None, typer.Argument(hidden=True)] = None,
    threshold: Annotated[
        float, typer.Option(metavar="T", help="Novelty flagged novel from here up (MCAP).")
    ] = 0.5,
    copy_topics: Annotated[
        bool,
        typer.Option(
            "--copy-topics",
            help="Copy the input bag's own topics (its scans, odometry) into the .mcap --out, "
            "beside the novelty.",
        ),
    ] = False,
    fmt: Annotated[
        FormatChoice, typer.Option("--format", help="Input format (auto: recognise it).")
    ] = _AUTO,
    topic: Annotated[
        list[str] | None,
        typer.Option(
            metavar="TOPIC",
            help="Scan topic(s) of a bag (repeat for one topic per sonar); a CARMEN log's "
            "laser (FLASER, RLASER, ROBOTLASER1).",
        ),
    ] = None,
    odom_topic: Annotated[
        str | None,
        typer.Option(metavar="TOPIC", help="nav_msgs/Odometry topic (default: the only one)."),
    ] = None,
    sectors: Annotated[
        int, typer.Option(min=1, metavar="N", help="Sectors a LaserScan is reduced to.")
    ] = defaults.SECTORS,
    time_column: Annotated[
        str | None,
        typer.Option(
            metavar="COLUMN",
            help="CSV: the time column (seconds), by name or position from 0 "
            "(default: time_s, time or t).",
        ),
    ] = None,
    range_columns: Annotated[
        list[str] | None,
        typer.Option(
            metavar="COLUMNS",
            help="CSV: the scan columns, ranges in metres (--inputs: inputs in [0, 1]): "
            "names, globs ('front*') or positions from 0 ('1-16'), comma-separated or "
            "repeated (default: range_*, sonar_*, input_*).",
        ),
    ] = None,
    ring: Annotated[
        int | None,
        typer.Option(
            min=1, metavar="N", help="Resample a full sensor ring by angle onto this many."
        ),
    ] = None,
    every_m: Annotated[
        float | None,
        typer.Option(
            "--every-m",
            metavar="M",
            help="Present one scan per this many metres of travel (needs odometry).",
        ),
    ] = None,
    every_alias: Annotated[float | None, typer.Option("--every", hidden=True)] = None,
    every_k: Annotated[
        int, typer.Option(min=1, metavar="K", help="Else present every k-th scan.")
    ] = 1,
    plot: Annotated[
        Path | None,
        typer.Option(metavar="PNG", help="Also draw novelty over time or distance (PNG)."),
    ] = None,
    state: Annotated[
        Path | None,
        typer.Option(metavar="NPZ", help="Start from this saved filter (else a fresh one)."),
    ] = None,
    save: Annotated[
        Path | None, typer.Option(metavar="NPZ", help="Save the filter here afterwards.")
    ] = None,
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
    max_range_m: Annotated[
        float | None,
        typer.Option(
            "--max-range-m",
            metavar="M",
            help="Threshold for ranges (m). [default: 4]",
            show_default=False,
        ),
    ] = None,
    max_range_alias: Annotated[float | None, typer.Option("--max-range", hidden=True)] = None,
    seed: Annotated[int, typer.Option(metavar="N", help="Seed of a fresh filter's weights.")] = 0,
    time_base: Annotated[
        TimeBase,
        typer.Option(
            help="Unit of the --tau-* options (converted with --rate-hz, or --every-m / the "
            "odometry)."
        ),
    ] = "presentation",
    rate_hz: Annotated[
        float | None,
        typer.Option(
            "--rate-hz",
            metavar="HZ",
            help="Presentations per second (default: measured from the times).",
        ),
    ] = None,
    rate_alias: Annotated[float | None, typer.Option("--rate", hidden=True)] = None,
    tau_winner: Annotated[
        float | None,
        typer.Option(
            metavar="TAU",
            help=O.tau_help("tau_winner", "Winner's time constant"),
            show_default=False,
        ),
    ] = None,
    tau_neighbour: Annotated[
        float | None,
        typer.Option(
            metavar="TAU",
            help=O.tau_help("tau_neighbour", "Neighbours' time constant"),
            show_default=False,
        ),
    ] = None,
    tau_recover: Annotated[
        float | None,
        typer.Option(
            metavar="TAU",
            help=O.tau_help("tau_recover", "Forgetting (recovery) time constant"),
            show_default=False,
        ),
    ] = None,
    model: Annotated[
        O.ModelChoice,
        typer.Option(
            help="Model of a fresh run: som (the paper's map) or gwr (grows when required); "
            "a saved one (--state) keeps its own.",
            rich_help_panel=O.MAP_PANEL,
        ),
    ] = _SOM,
    novelty: Annotated[
        NoveltyChoice | None,
        typer.Option(
            help="Readout: efficacy (the paper's: the winner's habituation), mismatch (how "
            "badly the winner matches) or combined (novel when either says so). [default: "
            f"the model's own; fresh: {O.DEFAULTS['novelty']}]",
            show_default=False,
            rich_help_panel=O.MAP_PANEL,
        ),
    ] = None,
    rows: O.Rows = None,
    cols: O.Cols = None,
    eta: O.Eta = None,
    eta_neighbour: O.EtaNeighbour = None,
    radius: O.Radius = None,
    alpha: O.Alpha = None,
    y0: O.Y0 = None,
    param: O.ModelParams = None,
    dask: Annotated[
        bool,
        typer.Option(
            "--dask", help="Many logs: run on a local Dask cluster sized to this machine."
        ),
    ] = False,
    scheduler: Annotated[
        str | None,
        typer.Option(
            metavar="ADDRESS", help="Many logs: run on this Dask scheduler (tcp://host:8786)."
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            min=1, metavar="N", help="Many logs: worker processes (default: one per core)."
        ),
    ] = None,
    top: Annotated[
        int, typer.Option(min=1, metavar="N", help="Many logs: segments in the fleet report.")
    ] = 10,
    redo: Annotated[
        bool, typer.Option("--redo", help="Many logs: score again the logs already done.")
    ] = False,
) -> None:
    """Score a log: one output row (or message) per presented scan, with novelty, winner and
    the winner's distance.

    Time constants not given keep the model's values (a fresh one: the paper's, in
    presentations). Example, the shipped UCI robot log at 9 Hz with forgetting over 300 s:

    \b
        habsom score "$(habsom datasets uci-24)" --out n.csv \\
            --time-base second --rate-hz 9 --tau-recover 300
    """
    from habsom.pipeline import ScoreConfig, check_outputs
    from habsom.scoring import score_file

    def say(line: str) -> None:
        console.print(line, highlight=False)

    from habsom.cli.fleet import is_fleet, run_fleet

    infiles = [str(p) for p in (infile, *(more or ()))]
    many = is_fleet(infiles, out)
    with user_errors():
        kind: Kind | None = None if ranges is None else ("ranges" if ranges else "inputs")
        every = O.pick(every_m, every_alias, "--every-m", "--every")
        rate = O.pick(rate_hz, rate_alias, "--rate-hz", "--rate")
        max_range = O.pick(max_range_m, max_range_alias, "--max-range-m", "--max-range")
        config = ScoreConfig(
            fmt=fmt.value,
            topics=tuple(topic or ()),
            odom_topic=odom_topic,
            sectors=sectors,
            kind=kind,
            time_column=time_column,
            range_columns=tuple(range_columns or ()),
            max_range=max_range if max_range is not None else ScoreConfig.max_range,
            ring=ring,
            every_m=every,
            every_k=every_k,
            time_base=time_base,
            rate=rate,
            tau_winner=tau_winner,
            tau_neighbour=tau_neighbour,
            tau_recover=tau_recover,
            model=model.value,
            novelty=novelty.value if novelty is not None else None,
            rows=rows,
            cols=cols,
            filter_params=O.model_params(
                model.value,
                param,
                eta=eta,
                eta_neighbour=eta_neighbour,
                radius=radius,
                alpha=alpha,
                y0=y0,
            ),
            state=state,
            seed=seed,
            learn=learn,
            forget=forget,
            out=None if many else out,
            threshold=threshold,
            copy_topics=copy_topics,
            plot=plot,
            save=save,
        )
        if many:
            run_fleet(
                infiles,
                config,
                out,
                dask=dask,
                scheduler=scheduler,
                workers=workers,
                top=top,
                redo=redo,
            )
            return
        if dask or scheduler or workers is not None:
            raise ValueError("--dask, --scheduler and --workers are for many logs (--out DIR)")
        check_outputs(config, source=infile)  # every output, before any work
        bar = Progress(console=console, transient=True)  # started once work starts
        tasks: dict[str, TaskID] = {}

        def stepper(what: str) -> Callable[[int, int], None]:
            def step(done: int, total: int) -> None:
                if not bar.live.is_started:
                    bar.start()
                if what not in tasks:
                    tasks[what] = bar.add_task(what, total=total)
                bar.update(tasks[what], completed=done, total=total)

            return step

        try:
            result = score_file(
                infile,
                config,
                title=infile.name,
                report=say,
                progress=stepper("scoring"),
                read_progress=stepper(f"reading {infile.name}"),
            )
        finally:
            if bar.live.is_started:
                bar.stop()
    console.print(
        f"scored {result.n_presented} of {result.n_scans} scans -> {out}"
        + (f"; plot {config.plot}" if config.plot else "")
        + (f"; saved filter to {save}" if save else ""),
        highlight=False,
    )
