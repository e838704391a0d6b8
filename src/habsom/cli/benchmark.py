"""``habsom benchmark``: every detector side by side on labelled robot data.

A thin layer over :mod:`habsom.evaluation`: it parses the options, starts the worker
processes, draws the progress bar (stderr) and writes what the runner measured.
"""

from __future__ import annotations

import os
import shlex
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from habsom.cli._common import OptionError, console, user_errors


def _names(values: list[str] | None) -> tuple[str, ...] | None:
    """Options given once with commas or several times: one flat tuple."""
    if not values:
        return None
    return tuple(n.strip() for v in values for n in v.split(",") if n.strip())


#: Wall-clock targets (s) of an unrestricted run on 2 cores: the full default run and --quick.
TARGET_S = {"full": 300.0, "quick": 60.0}


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished children (the workers), all threads."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timing_line(
    wall: float, cpu: float, *, quick: bool, unrestricted: bool, load: tuple[float, ...]
) -> str:
    """The run's elapsed wall and CPU time, the load, and whether its target holds.

    >>> timing_line(42.0, 70.5, quick=True, unrestricted=True, load=(1.0, 0.5, 0.2))
    'elapsed 42.0 s wall, 70.5 s CPU (this process and its workers), load average 1.00 at the start; --quick target: under 60 s wall: met'
    """
    text = (
        f"elapsed {wall:.1f} s wall, {cpu:.1f} s CPU (this process and its workers), "
        f"load average {load[0]:.2f} at the start"
    )
    if unrestricted:
        what = "--quick" if quick else "full default run"
        limit = TARGET_S["quick" if quick else "full"]
        verdict = "met" if wall < limit else "NOT met"
        text += f"; {what} target: under {limit:g} s wall: {verdict}"
    return text


def run(
    out: Path,
    *,
    seeds: int | None = None,
    quick: bool = False,
    detectors: tuple[str, ...] | None = None,
    scenarios: tuple[str, ...] | None = None,
    jobs: int = 2,
    budget: float | None = None,
    data: Path | None = None,
    memory: bool | None = None,
    command: str = "habsom benchmark",
) -> int:
    """Run the benchmark and write ``benchmark.json``, ``BENCHMARK.md`` and figures into ``out``.

    ``seeds``: 3 by default, 1 with ``quick``; ``budget`` (CPU s): 20, 3 with ``quick``;
    ``memory`` (the peak-memory runs): on by default, off with ``quick``.

    Returns the exit code (0). Raises ``ValueError`` for bad options and ``OSError`` when
    ``out`` cannot be written.
    """
    from concurrent.futures import Executor, ProcessPoolExecutor

    from habsom._atomic import atomic_path
    from habsom.evaluation.detectors import DETECTORS
    from habsom.evaluation.report import summarise, verdicts, write_report
    from habsom.evaluation.runner import Config, encode_benchmark, run_benchmark
    from habsom.evaluation.scenarios import SCENARIOS

    t0, c0, load = time.perf_counter(), _cpu_s(), os.getloadavg()
    cfg = Config(
        seeds=seeds if seeds is not None else (1 if quick else 3),
        quick=quick,
        detectors=detectors or tuple(DETECTORS),
        scenarios=scenarios or tuple(SCENARIOS),
        budget_s=budget if budget is not None else (3.0 if quick else 20.0),
        memory=memory if memory is not None else not quick,
        data=None if data is None else str(data),
    )
    if jobs < 1:
        raise OptionError(f"--jobs {jobs} must be at least 1")
    if out.exists() and not out.is_dir():
        raise OptionError(f"--out {out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    from habsom._atomic import check_outputs

    check_outputs([out / "benchmark.json", out / "BENCHMARK.md"], inputs=[data])
    n_tasks = cfg.seeds * len(cfg.scenarios)
    executor: Executor | None = (
        ProcessPoolExecutor(max_workers=min(jobs, n_tasks)) if jobs > 1 and n_tasks > 1 else None
    )
    columns = (
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    try:
        with Progress(*columns, console=console, transient=True) as bar:
            task = bar.add_task(
                f"{len(cfg.detectors)} detectors x {len(cfg.scenarios)} scenarios x "
                f"{cfg.seeds} seeds",
                total=n_tasks,
            )
            result = run_benchmark(
                cfg,
                executor=executor,
                command=command,
                progress=lambda done, _n, what: bar.update(
                    task, completed=done, description=f"done: {what}"
                ),
            )
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    with atomic_path(out / "benchmark.json") as tmp:
        tmp.write_bytes(encode_benchmark(result.benchmark))
    files = write_report(result, out)
    summaries, skipped = summarise(result.benchmark.rows)
    for v in verdicts(summaries, result.benchmark):
        console.print(v.sentence().removeprefix("- ").replace("**", ""), highlight=False)
    console.print(
        f"{len(result.benchmark.rows)} rows ({len(skipped)} detector-scenario-protocol "
        f"skipped); wrote {out / 'benchmark.json'}, " + ", ".join(str(f) for f in files),
        highlight=False,
    )
    unrestricted = (
        seeds is None
        and not detectors
        and not scenarios
        and budget is None
        and jobs == 2
        and memory is None
    )
    console.print(
        timing_line(
            time.perf_counter() - t0,
            _cpu_s() - c0,
            quick=quick,
            unrestricted=unrestricted,
            load=load,
        ),
        highlight=False,
    )
    return 0


def benchmark(
    out: Annotated[
        Path, typer.Option(help="Folder for benchmark.json, BENCHMARK.md and the figures.")
    ] = Path("results/benchmark"),
    seeds: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Seeds, each its own scenario data and detector seeds (default 3; 1 with --quick).",
        ),
    ] = None,
    quick: Annotated[
        bool,
        typer.Option(
            help="Small scenarios, one seed and a 3 s budget per run (default): a smoke test."
        ),
    ] = False,
    detectors: Annotated[
        list[str] | None,
        typer.Option(help="Detectors to run (comma-separated or repeated); default: all."),
    ] = None,
    scenarios: Annotated[
        list[str] | None,
        typer.Option(
            help="Scenarios: object, door, corridor, uci, laser (comma-separated or repeated)."
        ),
    ] = None,
    jobs: Annotated[int, typer.Option(min=1, help="Worker processes.")] = 2,
    budget: Annotated[
        float | None,
        typer.Option(
            help="CPU seconds one run may be predicted to take; slower ones are skipped "
            "(default 20; 3 with --quick)."
        ),
    ] = None,
    data: Annotated[
        Path | None, typer.Option(help="Folder holding the real data sets (default: data/).")
    ] = None,
    memory: Annotated[
        bool | None,
        typer.Option(
            help="Measure peak memory (extra, untimed runs on the first seed of UCI); "
            "default: on, off with --quick."
        ),
    ] = None,
) -> None:
    """Every detector on labelled robot scenarios: AUROC, delay, false alarms, speed."""
    words = ["habsom", "benchmark", "--out", str(out)]
    words += ["--seeds", str(seeds)] if seeds is not None else []
    words += ["--quick"] if quick else []
    words += ["--detectors", ",".join(_names(detectors) or ())] if detectors else []
    words += ["--scenarios", ",".join(_names(scenarios) or ())] if scenarios else []
    words += ["--jobs", str(jobs)] if jobs != 2 else []
    words += ["--budget", f"{budget:g}"] if budget is not None else []
    words += ["--data", str(data)] if data is not None else []
    words += [] if memory is None else ["--memory" if memory else "--no-memory"]
    command = shlex.join(words)
    with user_errors():
        code = run(
            out,
            seeds=seeds,
            quick=quick,
            detectors=_names(detectors),
            scenarios=_names(scenarios),
            jobs=jobs,
            budget=budget,
            data=data,
            memory=memory,
            command=command,
        )
    raise typer.Exit(code)
