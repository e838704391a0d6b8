"""``habsom score``: novelty (and winner) of every presented scan of a log, any format."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated, Any

import typer

from habsom import defaults
from habsom.cli import _options as O
from habsom.cli._common import console, user_errors
from habsom.cli._progress import shown
from habsom.errors import ParameterError
from habsom.io.csvlog import META_COLUMNS, scan_columns
from habsom.io.formats import FORMATS
from habsom.pipeline import apply_time_base

__all__ = ["META_COLUMNS", "apply_time_base", "scan_columns", "score"]

FormatChoice = Enum("FormatChoice", {k: k for k in ("auto", *FORMATS)}, type=str)  # type: ignore[misc]
_AUTO = FormatChoice("auto")
_FLEET = "Many logs"

In = Annotated[
    Path,
    typer.Argument(
        help="Log: CSV, UCI .data, ROS 1 .bag, ROS 2 bag (folder or .db3), .mcap, "
        "CARMEN .log/.clf (plain or .gz). Many logs: several paths, globs "
        "('logs/**/*.mcap') or @list.txt, with --out DIR. '-': the standard input.",
        metavar="IN",
    ),
]
Out = Annotated[
    Path | None,
    typer.Option(
        "--out",
        metavar="FILE",
        help="Where to write: OUT.csv (a table: time_s, distance_m where the log has "
        "odometry, novelty, novel, winner, winner_distance, efficacy; docs/io.md) or "
        "OUT.mcap; many logs: a folder (one result per log, index.json, fleet.md). "
        "Optional with --plot or --save.",
        show_default=False,
    ),
]
More = Annotated[list[Path] | None, typer.Argument(hidden=True)]
Stream = Annotated[
    bool,
    typer.Option(
        "--stream",
        help="IN is a stream (a FIFO, a device): read it once, up to 256 MiB, then score it "
        "(without it only regular files and bag folders are read; '-' is the standard input).",
    ),
]
CopyTopics = Annotated[
    bool,
    typer.Option(
        "--copy-topics",
        help="Copy the input bag's own topics (its scans, odometry) into the .mcap --out, "
        "beside the novelty.",
    ),
]
Fmt = Annotated[FormatChoice, typer.Option("--format", help="Input format (auto: recognise it).")]
Topic = Annotated[
    list[str] | None,
    typer.Option(
        metavar="TOPIC",
        help="Scan topic(s) of a bag (repeat for one topic per sonar); a CARMEN log's "
        "laser (FLASER, RLASER, ROBOTLASER1).",
    ),
]
TimeColumn = Annotated[
    str | None,
    typer.Option(
        metavar="COLUMN",
        help="CSV: the time column (seconds), by name or position from 0 "
        "(default: time_s, time or t).",
    ),
]
RangeColumns = Annotated[
    list[str] | None,
    typer.Option(
        metavar="COLUMNS",
        help="CSV: the scan columns, ranges in metres (--inputs: inputs in [0, 1]): "
        "names, globs ('front*') or positions from 0 ('1-16'), comma-separated or "
        "repeated (default: range_*, sonar_*, input_*).",
    ),
]
Plot = Annotated[
    Path | None,
    typer.Option(
        metavar="PNG",
        help="Draw novelty over distance, time or presentation (PNG), with the threshold "
        "line, the novel scans marked, the model and its readout in the title.",
    ),
]
State = Annotated[
    Path | None,
    typer.Option(metavar="NPZ", help="Start from this saved filter (else a fresh one)."),
]
Save = Annotated[Path | None, typer.Option(metavar="NPZ", help="Save the filter here afterwards.")]
Ranges = Annotated[
    bool | None,
    typer.Option(
        "--ranges/--inputs",
        help="Values are ranges in metres (threshold, normalise, invert) or already "
        "inputs in [0, 1]. Default: bags and UCI files are ranges; CSV columns named "
        "range_*/sonar_* are ranges, others inputs.",
    ),
]
MaxRange = Annotated[
    float | None,
    typer.Option(
        "--max-range-m",
        metavar="M",
        help="Threshold for ranges (m). [default: 4]",
        show_default=False,
    ),
]
MaxRangeAlias = Annotated[float | None, typer.Option("--max-range", hidden=True)]
EveryAlias = Annotated[float | None, typer.Option("--every", hidden=True)]
RateAlias = Annotated[float | None, typer.Option("--rate", hidden=True)]
Dask = Annotated[
    bool,
    typer.Option(
        "--dask", help="Run on a local Dask cluster sized to this machine.", rich_help_panel=_FLEET
    ),
]
Scheduler = Annotated[
    str | None,
    typer.Option(
        metavar="ADDRESS",
        help="Run on this Dask scheduler (tcp://host:8786).",
        rich_help_panel=_FLEET,
    ),
]
Workers = Annotated[
    int | None,
    typer.Option(
        min=1, metavar="N", help="Worker processes (default: one per core).", rich_help_panel=_FLEET
    ),
]
Top = Annotated[
    int,
    typer.Option(min=1, metavar="N", help="Segments in the fleet report.", rich_help_panel=_FLEET),
]
Redo = Annotated[
    bool, typer.Option("--redo", help="Score again the logs already done.", rich_help_panel=_FLEET)
]


@O.place_options
def score(
    infile: In,
    out: Out = None,
    more: More = None,
    stream: Stream = False,
    threshold: O.Threshold = None,
    copy_topics: CopyTopics = False,
    fmt: Fmt = _AUTO,
    topic: Topic = None,
    odom_topic: O.OdomTopic = None,
    sectors: O.Sectors = defaults.SECTORS,
    time_column: TimeColumn = None,
    range_columns: RangeColumns = None,
    ring: O.Ring = None,
    every_m: O.EveryM = None,
    every_alias: EveryAlias = None,
    every_k: O.EveryK = 1,
    plot: Plot = None,
    state: State = None,
    save: Save = None,
    learn: O.Learn = True,
    forget: O.Forget = True,
    ranges: Ranges = None,
    max_range_m: MaxRange = None,
    max_range_alias: MaxRangeAlias = None,
    seed: O.Seed = 0,
    time_base: O.TimeBaseOpt = "presentation",
    rate_hz: O.RateHz = None,
    rate_alias: RateAlias = None,
    tau_winner: O.TauWinner = None,
    tau_neighbour: O.TauNeighbour = None,
    tau_recover: O.TauRecover = None,
    preset: O.Preset = O.PAPER,
    model: O.Model = None,
    param: O.ModelParams = None,
    novelty: O.Novelty = None,
    delay: O.Delay = None,
    delay_form: O.DelayFormOpt = None,
    rows: O.Rows = None,
    cols: O.Cols = None,
    eta: O.Eta = None,
    eta_neighbour: O.EtaNeighbour = None,
    radius: O.Radius = None,
    alpha: O.Alpha = None,
    y0: O.Y0 = None,
    dask: Dask = False,
    scheduler: Scheduler = None,
    workers: Workers = None,
    top: Top = 10,
    redo: Redo = False,
) -> None:
    """Score a log, one row per presented scan: a table or MCAP (--out), a plot, the model.

    \b
    The shipped UCI log at 9 Hz, forgetting in 300 s:
        habsom score "$(habsom datasets uci-24)" --out n.csv \\
            --time-base second --rate-hz 9 --tau-recover 300
    """
    with user_errors():
        _score(dict(locals()))


def _score(p: dict[str, Any]) -> None:
    """The command's work: one log scored into its outputs, or many into a folder."""
    from habsom.cli.fleet import is_fleet, run_fleet
    from habsom.fleet.run import check_one_out
    from habsom.pipeline import check_outputs, score_file

    infile, out = p["infile"], p["out"]
    infiles = [str(x) for x in (infile, *(p["more"] or ()))]
    many = is_fleet(infiles)
    _check_some_output(p, many)
    if out is not None and not many:
        check_one_out(out)
    config = O.run_config(p, out=None if many else out)
    fleet = {k: p[k] for k in ("dask", "scheduler", "workers", "top", "redo")}
    if many:
        if p["stream"]:
            raise ParameterError("--stream reads one log; many logs are files")
        run_fleet(infiles, config, out, **fleet)
        return
    if p["dask"] or p["scheduler"] or p["workers"] is not None:
        raise ParameterError("--dask, --scheduler and --workers are for many logs (--out DIR)")
    from habsom.io.files import STDIN, input_path

    named_stream = str(infile) == STDIN or bool(p["stream"])
    check_outputs(config, source=None if str(infile) == STDIN else infile, stream=named_stream)

    def say(line: str) -> None:
        console.print(line, highlight=False)

    with shown() as bar, input_path(infile, stream=p["stream"]) as path:  # a stream read once
        result = score_file(
            path,
            config,
            title=infile.name,
            report=say,
            progress=bar.step("scoring"),
            read_progress=bar.step(f"reading {infile.name}"),
        )
    console.print(
        f"scored {result.n_presented} of {result.n_scans} scans"
        + (f" -> {out}" if out is not None else "")
        + (f"; plot {config.output.plot}" if config.output.plot else "")
        + (f"; saved filter to {config.output.save}" if config.output.save else ""),
        highlight=False,
    )


def _check_some_output(p: dict[str, Any], many: bool) -> None:
    """Refuse a run that would write nothing (or many logs without their folder)."""
    if many and p["out"] is None:
        raise ParameterError("many logs are scored into a folder: give --out DIR")
    if p["out"] is None and p["plot"] is None and p["save"] is None:
        raise ParameterError(
            "nothing to write: give --out FILE (.csv or .mcap), --plot PNG or --save NPZ "
            "(any of them)"
        )
