"""``habsom score``: novelty (and winner) of every presented scan of a log, any format."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from numpy.typing import NDArray
from rich.progress import Progress

from habsom.cli._common import console, user_errors
from habsom.io.csvlog import META_COLUMNS, scan_columns
from habsom.io.log import Kind
from habsom.timebase import TimeBase

__all__ = ["META_COLUMNS", "apply_time_base", "scan_columns", "score"]

_CHUNK = 20_000


def apply_time_base(
    taus: dict[str, float | None],
    base: TimeBase,
    *,
    rate: float | None,
    spacing: float | None,
) -> dict[str, float]:
    """The time constants given (``None``: not given), converted to presentations."""
    from habsom.timebase import to_presentations

    return {
        k: to_presentations(v, base, rate=rate, spacing=spacing)
        for k, v in taus.items()
        if v is not None
    }


def _measured_rate(stamp_ns: NDArray[np.int64] | None) -> float | None:
    if stamp_ns is None or len(stamp_ns) < 2:
        return None
    dt = float(np.median(np.diff(stamp_ns))) / 1e9
    return 1.0 / dt if dt > 0 else None


def _measured_spacing(dist: NDArray[np.float64] | None) -> float | None:
    if dist is None or len(dist) < 2 or dist[-1] <= dist[0]:
        return None
    return float(dist[-1] - dist[0]) / (len(dist) - 1)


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
    from habsom import NoveltyFilter
    from habsom._atomic import check_target
    from habsom.io import ReadOptions, present, read_log
    from habsom.io.prepare import to_inputs
    from habsom.timebase import TIME_BASES

    with user_errors():
        suffix = out.suffix.lower()
        if suffix not in (".csv", ".mcap"):
            raise ValueError(f"--out {out}: write a .csv or a .mcap file")
        if time_base not in TIME_BASES:
            raise ValueError(f"--time-base {time_base!r}: one of {', '.join(TIME_BASES)}")
        for target in (out, plot, save):  # every output, before any work
            if target is not None:
                check_target(target)
        kind: Kind | None = None if ranges is None else ("ranges" if ranges else "inputs")
        opts = ReadOptions(tuple(topic or ()), odom_topic, sectors, kind)
        log = read_log(infile, fmt, opts)
        for note in log.notes:
            console.print(f"note: {note}", highlight=False)
        X = to_inputs(log, max_range=max_range, ring=ring)
        shown = present(X, log, every_m=every, every_k=every_k)
        taus = {
            "tau_winner": tau_winner,
            "tau_neighbour": tau_neighbour,
            "tau_recover": tau_recover,
        }
        changes = apply_time_base(
            taus,
            time_base,  # type: ignore[arg-type]
            rate=rate if rate is not None else _measured_rate(shown.stamp_ns),
            spacing=every if every is not None else _measured_spacing(shown.distance_m),
        )
        if changes:
            console.print(
                "time constants in presentations: "
                + ", ".join(f"{k}={v:.4g}" for k, v in changes.items()),
                highlight=False,
            )
        dim = shown.inputs.shape[1]
        filt = NoveltyFilter.load(state) if state else NoveltyFilter(dim, seed=seed)
        if changes:
            filt = filt.with_params(**changes)
        if filt.dim != dim:
            raise ValueError(f"{infile}: scans have {dim} values, the filter expects {filt.dim}")
        Xp = filt.check_batch(shown.inputs)  # refuses a bad log whole, before any update
        novelty = np.empty(len(Xp))
        winners = np.empty(len(Xp), dtype=np.int64)
        with Progress(console=console, transient=True) as progress:
            task = progress.add_task("scoring", total=len(Xp))
            for lo in range(0, len(Xp), _CHUNK):
                hi = min(lo + _CHUNK, len(Xp))
                novelty[lo:hi], winners[lo:hi] = filt.process(
                    Xp[lo:hi], learn=learn, forget=forget, return_winners=True
                )
                progress.update(task, completed=hi)
        _write(out, shown.stamp_ns, shown.distance_m, novelty, winners, Xp)
        if plot:
            _plot(plot, infile, shown.stamp_ns, shown.distance_m, novelty)
        if save:
            filt.save(save)
    console.print(
        f"scored {len(Xp)} of {len(X)} scans -> {out}"
        + (f"; plot {plot}" if plot else "")
        + (f"; saved filter to {save}" if save else ""),
        highlight=False,
    )


def _write(
    out: Path,
    stamp: NDArray[np.int64] | None,
    dist: NDArray[np.float64] | None,
    novelty: NDArray[np.float64],
    winners: NDArray[np.int64],
    inputs: NDArray[np.float64],
) -> None:
    from habsom.io import write_csv

    if out.suffix.lower() == ".mcap":
        from habsom.io.mcap_out import write_mcap

        if stamp is None:
            console.print("note: the input has no time; MCAP messages are 1 s apart from 0")
            stamp = np.arange(len(novelty), dtype=np.int64) * 10**9
        write_mcap(out, stamp, novelty, inputs)
        return
    columns: dict[str, NDArray[np.generic]] = {}
    if stamp is not None:
        columns["time_s"] = stamp.astype(np.float64) / 1e9
    if dist is not None:
        columns["distance_m"] = dist
    columns["novelty"] = novelty
    columns["winner"] = winners
    write_csv(out, columns)


def _plot(
    path: Path,
    infile: Path,
    stamp: NDArray[np.int64] | None,
    dist: NDArray[np.float64] | None,
    novelty: NDArray[np.float64],
) -> None:
    """Novelty over distance, else time, else presentation; written atomically."""
    from habsom._atomic import atomic_path
    from habsom.figures import plot_novelty

    if dist is not None:
        x, xlabel = dist, "distance travelled (m)"
    elif stamp is not None:
        x, xlabel = (stamp - stamp[0]).astype(np.float64) / 1e9, "time (s)"
    else:
        x, xlabel = np.arange(len(novelty), dtype=np.float64), "presentation"
    with atomic_path(path) as tmp:
        plot_novelty(tmp, [(f"novelty of {infile.name}", novelty)], x=x, xlabel=xlabel)
