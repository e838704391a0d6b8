"""``habsom uci``: the real-data study on the UCI robot (:mod:`habsom.studies.uci`)."""

from __future__ import annotations

import json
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


def uci(
    data: Annotated[
        Path | None,
        typer.Option(
            metavar="FILE",
            help="A UCI sensor_readings_24.data (or _4) file. [default: the copy shipped "
            "with habsom, see habsom datasets]",
            show_default=False,
        ),
    ] = None,
    out_dir: Annotated[
        Path,
        typer.Option(
            "--out", metavar="DIR", help="Folder for novelty.png, table.md, results.json."
        ),
    ] = DEFAULT_OUT,
    seeds: Annotated[
        int, typer.Option(min=1, metavar="N", help="Filters (seeds) per condition.")
    ] = DEFAULT_SEEDS,
    max_range_m: Annotated[
        float, typer.Option("--max-range-m", metavar="M", help="Sonar threshold (m).")
    ] = DEFAULT_MAX_RANGE_M,
    max_range_alias: Annotated[float | None, typer.Option("--max-range", hidden=True)] = None,
    tau_recover: Annotated[
        float | None,
        typer.Option(
            metavar="TAU",
            help="Forgetting time constant of condition 4, in --time-base units. "
            f"[default: {DEFAULT_TAU_RECOVER:g}]",
            show_default=False,
        ),
    ] = None,
    tau_recover_alias: Annotated[float | None, typer.Option("--tau-recover-s", hidden=True)] = None,
    time_base: Annotated[
        TimeBase,
        typer.Option(help="Unit of --tau-recover (the log records no odometry: not metre)."),
    ] = DEFAULT_TIME_BASE,
) -> None:
    """Four laps of a real room: novelty per lap, learning, non-learning and forgetting.

    The table goes to stdout; the figure, table and JSON to --out.
    """
    from habsom._atomic import atomic_path, check_outputs
    from habsom.datasets import dataset_path
    from habsom.io import read_log
    from habsom.io.prepare import to_inputs
    from habsom.io.uci import RATE_HZ
    from habsom.studies.uci import run_study
    from habsom.viz.figures import plot_lap_novelty

    with user_errors():
        tau = pick(tau_recover, tau_recover_alias, "--tau-recover", "--tau-recover-s")
        if tau_recover_alias is not None:
            time_base = "second"
        tau = DEFAULT_TAU_RECOVER if tau is None else tau
        if max_range_alias is not None:
            max_range_m = max_range_alias
        source = data if data is not None else dataset_path("uci-24")
        if out_dir.exists() and not out_dir.is_dir():
            raise NotADirectoryError(f"--out {out_dir}: a file, not a folder")
        out_dir.mkdir(parents=True, exist_ok=True)
        check_outputs(
            [out_dir / n for n in ("novelty.png", "table.md", "results.json")], inputs=[source]
        )
        log = read_log(source, "uci")
        rate = RATE_HZ  # the data set's documented rate: the file records no time
        X = to_inputs(log, max_range=max_range_m)
        study = run_study(
            X,
            rate_hz=rate,
            seeds=seeds,
            tau_recover=tau,
            time_base=time_base,
            max_range_m=max_range_m,
            source=str(data) if data is not None else "the shipped UCI file (uci-24)",
            command=_command(data, out_dir, seeds, max_range_m, tau, time_base),
        )
        out_dir.mkdir(parents=True, exist_ok=True)
        plot_lap_novelty(
            out_dir / "novelty.png",
            study.runs,
            study.labels,
            rate_hz=rate,
            title=f"habsom on the UCI wall-following robot: {study.sensors} real sonars, four laps",
        )
        with atomic_path(out_dir / "table.md") as tmp:
            tmp.write_text(study.table(), encoding="utf-8")
        with atomic_path(out_dir / "results.json") as tmp:
            tmp.write_text(json.dumps(study.to_json(), indent=2) + "\n", encoding="utf-8")
    out("\n".join(study.rows()))
    out(study.summary())
    console.print(
        f"wrote {out_dir / 'novelty.png'}, {out_dir / 'table.md'}, {out_dir / 'results.json'}",
        highlight=False,
        soft_wrap=True,
    )
