"""``habsom uci``: the real-data study on the UCI robot (:mod:`habsom.studies.uci`)."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated

import typer

from habsom import defaults
from habsom.cli._common import console, out, user_errors
from habsom.cli._options import pick
from habsom.timebase import TimeBase

DEFAULT_OUT = Path("results/uci")
DEFAULT_SEEDS = 20
DEFAULT_MAX_RANGE_M = defaults.MAX_RANGE
DEFAULT_TAU_RECOVER = 300.0
DEFAULT_TIME_BASE: TimeBase = "second"


def _command(
    data: Path | None,
    out_dir: Path,
    seeds: int,
    max_range_m: float,
    tau: float,
    base: TimeBase,
) -> str:
    """The command line that reproduces this run (options at their defaults left out)."""
    args = ["habsom", "uci"]
    if data is not None:
        args += ["--data", str(data)]
    args += ["--out", str(out_dir), "--seeds", str(seeds)]
    if max_range_m != DEFAULT_MAX_RANGE_M:
        args += ["--max-range-m", f"{max_range_m:g}"]
    if tau != DEFAULT_TAU_RECOVER:
        args += ["--tau-recover", f"{tau:g}"]
    if base != DEFAULT_TIME_BASE:
        args += ["--time-base", base]
    return shlex.join(args)


_Data = Annotated[
    Path | None,
    typer.Option(
        metavar="FILE",
        help="A UCI sensor_readings_24.data (or _4) file. [default: the copy shipped "
        "with habsom, see habsom datasets]",
        show_default=False,
    ),
]
_Out = Annotated[
    Path,
    typer.Option("--out", metavar="DIR", help="Folder for novelty.png, table.md, results.json."),
]
_Seeds = Annotated[int, typer.Option(min=1, metavar="N", help="Filters (seeds) per condition.")]
_MaxRange = Annotated[
    float, typer.Option("--max-range-m", metavar="M", help="Sonar threshold (m).")
]
_TauRecover = Annotated[
    float | None,
    typer.Option(
        metavar="TAU",
        help="Forgetting time constant of condition 4, in --time-base units. "
        f"[default: {DEFAULT_TAU_RECOVER:g}]",
        show_default=False,
    ),
]
_TimeBase = Annotated[
    TimeBase, typer.Option(help="Unit of --tau-recover (the log records no odometry: not metre).")
]


def uci(
    data: _Data = None,
    out_dir: _Out = DEFAULT_OUT,
    seeds: _Seeds = DEFAULT_SEEDS,
    max_range_m: _MaxRange = DEFAULT_MAX_RANGE_M,
    max_range_alias: Annotated[float | None, typer.Option("--max-range", hidden=True)] = None,
    tau_recover: _TauRecover = None,
    tau_recover_alias: Annotated[float | None, typer.Option("--tau-recover-s", hidden=True)] = None,
    time_base: _TimeBase = DEFAULT_TIME_BASE,
) -> None:
    """Four laps of a real room: novelty per lap, learning, non-learning and forgetting.

    The table goes to stdout; the figure, table and JSON to --out.
    """
    from habsom.datasets import dataset_path
    from habsom.studies.uci import study_files

    with user_errors():
        tau = pick(tau_recover, tau_recover_alias, "--tau-recover", "--tau-recover-s")
        if tau_recover_alias is not None:
            time_base = "second"
        tau = DEFAULT_TAU_RECOVER if tau is None else tau
        if max_range_alias is not None:
            max_range_m = max_range_alias
        study, files = study_files(
            data if data is not None else dataset_path("uci-24"),
            out_dir,
            seeds=seeds,
            tau_recover=tau,
            time_base=time_base,
            max_range_m=max_range_m,
            described_as=str(data) if data is not None else "the shipped UCI file (uci-24)",
            command=_command(data, out_dir, seeds, max_range_m, tau, time_base),
        )
    out("\n".join(study.rows()))
    out(study.summary())
    console.print(f"wrote {', '.join(map(str, files))}", highlight=False, soft_wrap=True)
