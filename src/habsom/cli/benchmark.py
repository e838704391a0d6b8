"""``habsom benchmark``: every detector side by side on labelled robot data.

A thin layer over :mod:`habsom.evaluation`: it parses the options, starts the worker
processes, draws the progress bar (stderr) and writes what the runner measured.
"""

from __future__ import annotations

import os
import shlex
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

from habsom.cli._common import OptionError, console, user_errors
from habsom.cli._progress import shown

if TYPE_CHECKING:
    from concurrent.futures import Executor

    from habsom.evaluation.runner import Config, Result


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


@dataclass(frozen=True)
class Options:
    """What ``habsom benchmark`` was asked for; ``None``: the default of a full or quick run.

    >>> Options(quick=True, detectors=("knn", "ecod"), memory=False).command_line(Path("b"))
    'habsom benchmark --out b --quick --detectors knn,ecod --no-memory'
    """

    seeds: int | None = None
    quick: bool = False
    detectors: tuple[str, ...] | None = None
    scenarios: tuple[str, ...] | None = None
    jobs: int = 2
    budget: float | None = None
    data: Path | None = None
    memory: bool | None = None

    def config(self) -> Config:
        """The run's configuration: what was given, the defaults of a full or quick run."""
        from habsom.evaluation.detectors import DETECTORS
        from habsom.evaluation.runner import Config
        from habsom.evaluation.scenarios import SCENARIOS

        quick = self.quick
        return Config(
            seeds=self.seeds if self.seeds is not None else (1 if quick else 3),
            quick=quick,
            detectors=self.detectors or tuple(DETECTORS),
            scenarios=self.scenarios or tuple(SCENARIOS),
            budget_s=self.budget if self.budget is not None else (3.0 if quick else 20.0),
            memory=self.memory if self.memory is not None else not quick,
            data=None if self.data is None else str(self.data),
        )

    @property
    def unrestricted(self) -> bool:
        """Whether this is a default run (full or quick), the one the time targets are for."""
        given = (self.seeds, self.detectors or None, self.scenarios or None, self.budget)
        return all(v is None for v in given) and self.memory is None and self.jobs == 2

    def command_line(self, out: Path) -> str:
        """The command line that repeats this run, options at their defaults left out."""
        words = ["habsom", "benchmark", "--out", str(out)]
        words += ["--seeds", str(self.seeds)] if self.seeds is not None else []
        words += ["--quick"] if self.quick else []
        words += ["--detectors", ",".join(self.detectors)] if self.detectors else []
        words += ["--scenarios", ",".join(self.scenarios)] if self.scenarios else []
        words += ["--jobs", str(self.jobs)] if self.jobs != 2 else []
        words += ["--budget", f"{self.budget:g}"] if self.budget is not None else []
        words += ["--data", str(self.data)] if self.data is not None else []
        words += [] if self.memory is None else ["--memory" if self.memory else "--no-memory"]
        return shlex.join(words)


def _with_progress(cfg: Config, executor: Executor | None, command: str) -> Result:
    """Run the benchmark with a progress bar on stderr."""
    from habsom.evaluation.runner import run_benchmark

    columns = (
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    what = f"{len(cfg.detectors)} detectors x {len(cfg.scenarios)} scenarios x {cfg.seeds} seeds"
    total = cfg.seeds * len(cfg.scenarios)
    with shown(*columns) as bar:
        return run_benchmark(
            cfg,
            executor=executor,
            command=command,
            progress=lambda done, _n, last: bar.update(what, done, total, f"done: {last}"),
        )


def _write(result: Result, out: Path) -> None:
    """Write the JSON, the report and the figures; print the verdicts and what was written."""
    from habsom._atomic import atomic_path
    from habsom.evaluation.report import summarise, verdicts, write_report
    from habsom.evaluation.runner import encode_benchmark

    with atomic_path(out / "benchmark.json") as tmp:
        tmp.write_bytes(encode_benchmark(result.benchmark))
    files = write_report(result, out)
    summaries, skipped = summarise(result.benchmark.rows)
    unavailable = "scenario unavailable: "
    gone = {r.scenario: r.reason for r in result.benchmark.rows if r.reason.startswith(unavailable)}
    for name, why in gone.items():  # said here, not only inside BENCHMARK.md
        console.print(f"note: scenario {name} skipped: {why.removeprefix(unavailable)}")
    for v in verdicts(summaries, result.benchmark):
        console.print(v.sentence().removeprefix("- ").replace("**", ""), highlight=False)
    console.print(
        f"{len(result.benchmark.rows)} rows ({len(skipped)} detector-scenario-protocol "
        f"skipped); wrote {out / 'benchmark.json'}, " + ", ".join(str(f) for f in files),
        highlight=False,
    )


def run(out: Path, options: Options, *, command: str | None = None) -> int:
    """Run the benchmark and write ``benchmark.json``, ``BENCHMARK.md`` and figures into ``out``.

    ``options.seeds``: 3 by default, 1 with ``quick``; ``budget`` (CPU s): 20, 3 with
    ``quick``; ``memory`` (the peak-memory runs): on by default, off with ``quick``.
    ``command``: the command line the report quotes (default: the one ``options`` make).

    Returns the exit code (0). Raises :class:`~habsom.cli._common.OptionError` for bad options and ``OSError`` when
    ``out`` cannot be written.
    """
    from concurrent.futures import ProcessPoolExecutor

    from habsom._atomic import check_outputs

    t0, c0, load = time.perf_counter(), _cpu_s(), os.getloadavg()
    cfg = options.config()
    jobs = options.jobs
    if jobs < 1:
        raise OptionError(f"--jobs {jobs} must be at least 1")
    if out.exists() and not out.is_dir():
        raise OptionError(f"--out {out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    check_outputs([out / "benchmark.json", out / "BENCHMARK.md"], inputs=[options.data])
    n_tasks = cfg.seeds * len(cfg.scenarios)
    executor: Executor | None = (
        ProcessPoolExecutor(max_workers=min(jobs, n_tasks)) if jobs > 1 and n_tasks > 1 else None
    )
    try:
        result = _with_progress(cfg, executor, command or options.command_line(out))
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    _write(result, out)
    wall, cpu = time.perf_counter() - t0, _cpu_s() - c0
    line = timing_line(wall, cpu, quick=options.quick, unrestricted=options.unrestricted, load=load)
    console.print(line, highlight=False)
    return 0


_Out = Annotated[
    Path, typer.Option(help="Folder for benchmark.json, BENCHMARK.md and the figures.")
]
_Seeds = Annotated[
    int | None,
    typer.Option(
        min=1,
        help="Seeds, each its own scenario data and detector seeds (default 3; 1 with --quick).",
    ),
]
_Quick = Annotated[
    bool,
    typer.Option(
        help="Small scenarios, one seed and a 3 s budget per run (default): a smoke test."
    ),
]
_Detectors = Annotated[
    list[str] | None,
    typer.Option(help="Detectors to run (comma-separated or repeated); default: all."),
]
_Scenarios = Annotated[
    list[str] | None,
    typer.Option(
        help="Scenarios: object, door, corridor, uci, laser (comma-separated or repeated)."
    ),
]
_Jobs = Annotated[int, typer.Option(min=1, help="Worker processes.")]
_Budget = Annotated[
    float | None,
    typer.Option(
        help="CPU seconds one run may be predicted to take; slower ones are skipped "
        "(default 20; 3 with --quick)."
    ),
]
_Data = Annotated[
    Path | None, typer.Option(help="Folder holding the real data sets (default: data/).")
]
_Memory = Annotated[
    bool | None,
    typer.Option(
        help="Measure peak memory (extra, untimed runs on the first seed of UCI); "
        "default: on, off with --quick."
    ),
]


def benchmark(
    out: _Out = Path("results/benchmark"),
    seeds: _Seeds = None,
    quick: _Quick = False,
    detectors: _Detectors = None,
    scenarios: _Scenarios = None,
    jobs: _Jobs = 2,
    budget: _Budget = None,
    data: _Data = None,
    memory: _Memory = None,
) -> None:
    """Every detector on labelled robot scenarios: AUROC, delay, false alarms, speed."""
    options = Options(
        seeds=seeds,
        quick=quick,
        detectors=_names(detectors),
        scenarios=_names(scenarios),
        jobs=jobs,
        budget=budget,
        data=data,
        memory=memory,
    )
    with user_errors():
        code = run(out, options)
    raise typer.Exit(code)
